# The paper's Section V scenario up to its reversing turns (t < 44 s: eta_r is continuous, so
# ||z|| stays small and measures the perturbation, not the reference's jumps), as a digital
# controller at 1 kHz on the exact kinematic plant, reading noisy sensors: white Gaussian noise
# of 2 cm on the position of R_c, 0.02 rad on its heading, 0.01 rad on the joint angles (and
# 0.05 rad/s on their rates, which the TF law does not read), a heading bias of 5 mrad, and
# 12-bit joint encoders. The same run without the block: max ||z|| = 0.234 (see
# docs/studies.md, "Robustness", for the noise level at which the loop breaks).
name: robust_noise
description: >
  Paper's reference (t < 44 s), 1 kHz digital TF law, noisy and biased sensors, 12-bit encoders.
duration: 44.0
replicates: 8               # check holds every bound over the noise of seeds 0 to 7
control_rate_hz: 1000.0
control_mode: zoh           # perturbations act between the plant and a digital controller
seed: 0
plant:
  type: kinematic
controller:
  gamma: 1.0471975511965976   # pi/3
  k_g: 1.0
  k_eta: 3.0
  variant: section5
  tf: {eps: 1.0, eps31: 0.4, eps32: 0.8, eps54: 0.4, d2: 2.0, d3: 1.0}
reference:
  beta: 0.01
  g0: [0.0, 0.0, 0.0]
  table:   # v_r(t) = v + dv_dt (t - t0) on [t0, t1): (m/s, m/s, rad/s)
    - {t0: 0.0,  t1: 5.0,  v: [0.0, 0.0, 0.0]}
    - {t0: 5.0,  t1: 13.0, v: [0.6, 0.0, 0.0],  dv_dt: [0.0, 0.0, 0.05]}
    - {t0: 13.0, t1: 21.0, v: [0.6, 0.0, 0.4],  dv_dt: [0.0, 0.0, -0.05]}
    - {t0: 21.0, t1: 28.0, v: [0.8, 0.0, 0.0]}
    - {t0: 28.0, t1: 37.0, v: [0.0, 0.0, 0.4]}
    - {t0: 37.0, t1: 44.0, v: [0.0, -0.5, 0.0]}
initial:
  g: [0.0, 0.0, 0.0]
  phi: nominal
perturbations:
  sensor_noise:
    std: {x: 0.02, y: 0.02, theta: 0.02, phi: 0.01, phi_dot: 0.05}
    bias: {theta: 0.005}
    phi_resolution: 0.0015339807878856412   # 2 pi / 4096
outputs:
  record_rate_hz: 100.0
  figures: true
# Regression bounds, held by every replicate (stat: each): the noise draws move the figures by a
# few % from seed to seed (measured over seeds 0 to 7), the builds by 3e-4 at most (numba, numpy
# and libm compiled for a generic x86-64 against znver3, same seeds), so each bound keeps about
# 10 % of margin over the worst seed.
expect:
  - {metric: completed, equals: true, note: "every seed of 0 to 7"}
  - {metric: z_norm_max, max: 0.26, note: "seeds 0 to 7: 0.197 to 0.234, seed 0 0.226 (0.234 unperturbed)"}
  - {metric: position_error_max_m, max: 0.84, note: "seeds 0 to 7: 0.750 to 0.764 (0.766 unperturbed)"}
  - {metric: phi_gap_min_rad, min: 0.2, note: "no singular shape; seeds 0 to 7: 0.369 to 0.390"}
