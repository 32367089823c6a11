# The paper's Section V scenario up to its reversing turns (t < 44 s), as a digital controller
# at 1 kHz on the exact kinematic plant with a loop delay of 4 ms (2 ms from the sensors, 2 ms
# to the actuators, exact FIFOs) and joint servos that saturate at 25 rad/s and slew at most
# 1000 rad/s^2. The same run without the block: max ||z|| = 0.234; the loop keeps within twice
# that up to about 5 ms of delay (docs/studies.md, "Robustness").
name: robust_delay
description: >
  Paper's reference (t < 44 s), 1 kHz digital TF law, 2 + 2 ms delay, rate and slew limited servos.
duration: 44.0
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
  delay: {measurement_s: 0.002, actuation_s: 0.002}
  actuator: {rate_limit_rad_s: 25.0, slew_limit_rad_s2: 1000.0}
outputs:
  record_rate_hz: 100.0
  figures: true
# Regression bounds: measured, about 10 % of margin; the applied rates are held to the limits.
# The bounded figures' spread (scripts/measure_spread.py): none over seeds 0 to 7 (the scenario
# draws nothing from its seed); numba, numpy and libm compiled for a generic x86-64 (no FMA, no
# AVX2) within 2.3e-10 relative of znver3: one run stands for every machine.
expect:
  - {metric: completed, equals: true}
  - {metric: z_norm_max, max: 0.34, note: "measured 0.308 (0.234 unperturbed)"}
  - {metric: position_error_max_m, max: 0.83, note: "measured 0.750"}
  - {metric: phi_gap_min_rad, min: 0.2, note: "measured 1.331"}
  - {metric: phi_dot_applied_abs_max_rad_s, max: 25.0, note: "the rate limit; the law asks up to 31.7"}
  - {metric: phi_dot_applied_slew_max_rad_s2, max: 1000.0, note: "the slew limit"}
