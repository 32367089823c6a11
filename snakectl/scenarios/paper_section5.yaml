# The simulation of Section V of Morin & Samson: the TF law (24) without pre-compensation of
# eta_r_dot, gamma* = pi/3, k_g = 1, k_eta = 3, the Section V transverse function, and the
# paper's table of reference velocities (row 3 read as 0.4 - 0.05 (t - 13): see docs/mathematics.md).
name: paper_section5
description: >
  Section V of the paper on the exact kinematic model: forward motion with a ramped turn,
  straight line, turn in place, lateral motion, reversing turns, rest.
duration: 60.0
control_rate_hz: 2000.0      # RK4 step 0.5 ms (1 kHz agrees to 0.1 %: docs/running.md)
control_mode: continuous    # the paper's continuous-time feedback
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
    - {t0: 37.0, t1: 45.0, v: [0.0, -0.5, 0.0]}
    - {t0: 45.0, t1: 51.0, v: [-1.5, 0.0, 0.6]}
    - {t0: 51.0, t1: 55.0, v: [-1.5, 0.0, -0.6]}
    - {t0: 55.0, t1: 60.0, v: [0.0, 0.0, 0.0]}
initial:
  g: [0.0, 0.0, 0.0]
  phi: nominal
outputs:
  record_rate_hz: 100.0
  figures: true
# Regression bounds: what the paper claims (no singular shape; exponential convergence at k_g
# where eta_r is constant; ||z|| bounded but not vanishing while eta_r varies; z continuous
# except where eta_r jumps) and what was measured (docs/paper.md), with about 10 % of margin.
# The bounded figures' spread (scripts/measure_spread.py): none over seeds 0 to 7 (the scenario
# draws nothing from its seed); numba, numpy and libm compiled for a generic x86-64 (no FMA, no
# AVX2) within 2.3e-5 relative of znver3: one run stands for every machine.
expect:
  - {metric: completed, equals: true}
  - {metric: phi_abs_max_rad, max: 2.9416, note: "pi - 0.2; measured 2.745"}
  - {metric: phi_gap_min_rad, min: 0.2, note: "measured 0.352"}
  - {metric: z_norm_max, max: 2.75, note: "measured 2.499, after t = 51"}
  - {metric: position_error_max_m, max: 1.2, note: "measured 1.098"}
  - {metric: z_decay_rate, window: 3, min: 0.95, max: 1.05, note: "k_g = 1; measured 0.992"}
  - {metric: z_decay_rate, window: 4, min: 0.98, max: 1.02, note: "k_g = 1; measured 1.000"}
  - {metric: z_norm_max, window: 1, max: 0.3, note: "bounded on [5, 13); measured 0.234"}
  - {metric: z_norm_final, window: 1, min: 0.1, note: "not vanishing: eta_r_dot is not compensated"}
  - {metric: jump_ratio, breakpoint: 0, max: 2.0, note: "continuous at t = 5 (ratio 1 = a typical step)"}
  - {metric: jump_ratio, breakpoint: 1, max: 2.0, note: "continuous at t = 13"}
  - {metric: jump_ratio, breakpoint: 2, max: 2.0, note: "continuous at t = 21"}
  - {metric: jump_ratio, breakpoint: 3, max: 2.0, note: "continuous at t = 28"}
  - {metric: jump_ratio, breakpoint: 4, max: 2.0, note: "continuous at t = 37"}
  - {metric: jump, breakpoint: 5, min: 0.5, note: "eta_r jumps at t = 45; measured 1.15"}
  - {metric: jump, breakpoint: 6, min: 0.5, note: "eta_r jumps at t = 51; measured 2.50"}
  - {metric: jump, breakpoint: 7, min: 0.5, note: "eta_r jumps at t = 55; measured 1.44"}
