# Section V of the paper on the MuJoCo plant, friction coefficient 1, with one slow-down per row
# instead of one for the whole run. Each row of the paper's table is cut into its first second
# (where the step of v_r at the breakpoint is) and the rest, and each piece runs at the smallest
# slow-down of the ladder 1, 2, 4, 6, 8, 12, 16, 24, 32 at which the run up to its end keeps the
# worst wheel's lateral slip RMS under 0.5 % and no wheel leaves the ground: found by
#   snakectl fastest scenarios/paper_section5_mujoco_slow.yaml --head 1
# 667 s simulated against the 1920 s of the uniform s = 32 (paper_section5_mujoco_slow.yaml).
# The path is the paper's, unchanged; the turn in place (rows at 28-37, 224 s) and the lateral
# shift (37-45, 124 s) take half of the time. README: "A slow-down per row".
name: paper_section5_mujoco_fast
description: >
  The paper's scenario on MuJoCo contact physics with a per-row slow-down (667 s): the
  non-slip regime of paper_section5_mujoco_slow at 2.9 times its speed.
duration: 60.0        # paper time, s; the run lasts sum over rows of (t1 - t0) x s = 667 s
time_scale: [1, 12, 6, 4, 6, 8, 6, 32, 24, 12, 16, 24, 12, 16, 16, 6, 4]
control_rate_hz: 250.0
control_mode: zoh
plant:
  type: mujoco
  friction: 1.0
  slip_rate_hz: 100.0   # slip statistics from 100 Hz samples; lift-off counted at every step
controller:
  gamma: 1.0471975511965976   # pi/3
  k_g: 1.0
  k_eta: 3.0
  variant: section5
  tf: {eps: 1.0, eps31: 0.4, eps32: 0.8, eps54: 0.4, d2: 2.0, d3: 1.0}
reference:
  beta: 0.01
  table:   # the paper's nine rows, each after the first cut at t0 + 1 s (the same v_r(t))
    - {t0: 0.0,  t1: 5.0,  v: [0.0, 0.0, 0.0]}                             # s = 1
    - {t0: 5.0,  t1: 6.0,  v: [0.6, 0.0, 0.0],  dv_dt: [0.0, 0.0, 0.05]}   # s = 12
    - {t0: 6.0,  t1: 13.0, v: [0.6, 0.0, 0.05], dv_dt: [0.0, 0.0, 0.05]}   # s = 6
    - {t0: 13.0, t1: 14.0, v: [0.6, 0.0, 0.4],  dv_dt: [0.0, 0.0, -0.05]}  # s = 4
    - {t0: 14.0, t1: 21.0, v: [0.6, 0.0, 0.35], dv_dt: [0.0, 0.0, -0.05]}  # s = 6
    - {t0: 21.0, t1: 22.0, v: [0.8, 0.0, 0.0]}                             # s = 8
    - {t0: 22.0, t1: 28.0, v: [0.8, 0.0, 0.0]}                             # s = 6
    - {t0: 28.0, t1: 29.0, v: [0.0, 0.0, 0.4]}                             # s = 32
    - {t0: 29.0, t1: 37.0, v: [0.0, 0.0, 0.4]}                             # s = 24
    - {t0: 37.0, t1: 38.0, v: [0.0, -0.5, 0.0]}                            # s = 12
    - {t0: 38.0, t1: 45.0, v: [0.0, -0.5, 0.0]}                            # s = 16
    - {t0: 45.0, t1: 46.0, v: [-1.5, 0.0, 0.6]}                            # s = 24
    - {t0: 46.0, t1: 51.0, v: [-1.5, 0.0, 0.6]}                            # s = 12
    - {t0: 51.0, t1: 52.0, v: [-1.5, 0.0, -0.6]}                           # s = 16
    - {t0: 52.0, t1: 55.0, v: [-1.5, 0.0, -0.6]}                           # s = 16
    - {t0: 55.0, t1: 56.0, v: [0.0, 0.0, 0.0]}                             # s = 6
    - {t0: 56.0, t1: 60.0, v: [0.0, 0.0, 0.0]}                             # s = 4
initial:
  phi: nominal
outputs:
  record_rate_hz: 10.0
# Regression bounds: the criteria of the search, and the tracking measured on this run.
expect:
  - {metric: completed, equals: true}
  - {metric: duration_s, max: 667.0, note: "simulated time; 1920 s at the uniform s = 32"}
  - {metric: slip.worst_wheel_lateral_rms_pct, max: 0.5, note: "the criterion; measured 0.112"}
  - {metric: slip.liftoff_fraction_max, max: 0.0, note: "no wheel lifts off at any physics step"}
  - {metric: slip.replay_drift.position_max_pct_of_path, max: 0.1, note: "measured 0.042"}
  - {metric: position_error_max_m, max: 1.7, note: "measured 1.538 at t = 45-46 paper s (kinematic plant, same schedule: 1.031)"}
