# Model mismatch: a snake of link length 0.7 m (plant.link_length) driven by a controller that
# believes the paper's 1 m, on the paper's Section V scenario up to its reversing turns
# (t < 44 s), digital at 1 kHz on the exact kinematic plant. With the controller agreeing
# (delete the block) the same run gives max ||z|| = 0.094 and a position error of 0.533 m.
name: robust_mismatch
description: >
  Paper's reference (t < 44 s), 0.7 m snake, TF law believing 1 m, 1 kHz, kinematic plant.
duration: 44.0
control_rate_hz: 1000.0
control_mode: zoh           # perturbations act between the plant and a digital controller
seed: 0
plant:
  type: kinematic
  link_length: 0.7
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
  model_mismatch: {link_length: 1.0}
outputs:
  record_rate_hz: 100.0
  figures: true
# Regression bounds: measured, about 10 % of margin. Against the controller agreeing (0.7 m):
# max ||z|| 0.094 -> 0.413, position error 0.533 -> 0.966 m.
# The bounded figures' spread (scripts/measure_spread.py): none over seeds 0 to 7 (the scenario
# draws nothing from its seed); numba, numpy and libm compiled for a generic x86-64 (no FMA, no
# AVX2) within 1.3e-9 relative of znver3: one run stands for every machine.
expect:
  - {metric: completed, equals: true}
  - {metric: z_norm_max, max: 0.46, note: "measured 0.413"}
  - {metric: position_error_max_m, max: 1.07, note: "measured 0.966"}
  - {metric: phi_gap_min_rad, min: 0.2, note: "measured 1.001"}
