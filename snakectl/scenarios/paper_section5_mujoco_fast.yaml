# Section V of the paper on the MuJoCo plant, friction coefficient 1, with one slow-down per row
# instead of one for the whole run, the steps of v_r and jumps of eta_r conditioned by 1 s blends,
# and the slow-down passing from one row's s to the next's along 1 s ramps of the clock (the gains
# follow it at every control instant), so that neither the reference nor the joint-rate command
# steps anywhere. Each row runs at the smallest slow-down of the ladder 1, 2, 4, 6, 8, 12, 16, 24,
# 32 at which the run up to its end keeps the worst wheel's lateral slip RMS under 0.5 % and no
# wheel leaves the ground: found by
#   snakectl fastest paper_section5_mujoco_slow \
#     --set reference.blend_s=1 --set time_scale_ramp_s=1
# row    paper time, s      s  run time, s   share  slip %*  friction
#   0       0 - 5           4         20.0    2.9%    0.014      0.37
#   1       5 - 13          4         33.8    5.0%    0.141      0.74
#   2      13 - 21          6         48.0    7.1%    0.127      1.00
#   3      21 - 28          6         54.6    8.0%    0.144      1.00
#   4      28 - 37         24        216.0   31.8%    0.044      1.00
#   5      37 - 45         16        135.2   19.9%    0.159      0.88
#   6      45 - 51         12         79.4   11.7%    0.115      1.00
#   7      51 - 55         16         64.0    9.4%    0.089      0.71
#   8      55 - 60          4         28.4    4.2%    0.044      0.48
# 679 s simulated against the 1920 s of the uniform s = 32 (paper_section5_mujoco_slow.yaml); the
# turn in place and the lateral shift take half of it. docs/physics.md: "A slow-down per row".
name: paper_section5_mujoco_fast
description: >
  The paper's scenario on MuJoCo contact physics with a per-row slow-down, blends and ramps of the
  clock (679 s): the non-slip regime of paper_section5_mujoco_slow at 2.8 times its speed, tracking
  as on the kinematic plant under the same schedule.
duration: 60.0        # paper time, s; the run lasts 679.4 s
time_scale: [4, 4, 6, 6, 24, 16, 12, 16, 4]
time_scale_ramp_s: 1.0   # paper s; each ramp inside the faster row, beside the blend window
control_rate_hz: 250.0
control_mode: zoh
plant: {type: mujoco, friction: 1.0, slip_rate_hz: 100.0}
controller:
  gamma: 1.0471975511965976
  k_g: 1.0
  k_eta: 3.0
  variant: section5
  tf: {eps: 1.0, eps31: 0.4, eps32: 0.8, eps54: 0.4, d2: 2.0, d3: 1.0}
reference:
  beta: 0.01
  table:
  - t0: 0.0
    t1: 5.0
    v: [0.0, 0.0, 0.0]
    dv_dt: [0.0, 0.0, 0.0]
  - t0: 5.0
    t1: 13.0
    v: [0.6, 0.0, 0.0]
    dv_dt: [0.0, 0.0, 0.05]
  - t0: 13.0
    t1: 21.0
    v: [0.6, 0.0, 0.4]
    dv_dt: [0.0, 0.0, -0.05]
  - t0: 21.0
    t1: 28.0
    v: [0.8, 0.0, 0.0]
    dv_dt: [0.0, 0.0, 0.0]
  - t0: 28.0
    t1: 37.0
    v: [0.0, 0.0, 0.4]
    dv_dt: [0.0, 0.0, 0.0]
  - t0: 37.0
    t1: 45.0
    v: [0.0, -0.5, 0.0]
    dv_dt: [0.0, 0.0, 0.0]
  - t0: 45.0
    t1: 51.0
    v: [-1.5, 0.0, 0.6]
    dv_dt: [0.0, 0.0, 0.0]
  - t0: 51.0
    t1: 55.0
    v: [-1.5, 0.0, -0.6]
    dv_dt: [0.0, 0.0, 0.0]
  - t0: 55.0
    t1: 60.0
    v: [0.0, 0.0, 0.0]
    dv_dt: [0.0, 0.0, 0.0]
  blend_s: 1.0
initial: {phi: nominal}
outputs:
  record_rate_hz: 10.0
# Regression bounds: the criteria of the search; the path of g_r against the paper's; the tracking
# window by window within 25 % of the kinematic plant under the same schedule
# (snakectl run paper_section5_mujoco_fast --plant kinematic).
# The bounded figures' spread (scripts/measure_spread.py): none over seeds 0 to 7 (the scenario
# draws nothing from its seed); MuJoCo 4.1.0 and 4.2.0 bit-identical; numba, numpy and libm
# compiled for a generic x86-64 (no FMA, no AVX2) within 1.4e-7 relative of znver3: one run stands
# for every machine.
expect:
  - {metric: completed, equals: true}
  - {metric: duration_s, max: 679.428572, note: "simulated time; 1920 s at the uniform s = 32"}
  - {metric: slip.worst_wheel_lateral_rms_pct, max: 0.5, note: "the criterion; measured 0.103"}
  - {metric: slip.liftoff_fraction_max, max: 0.0, note: "no wheel lifts off at any physics step"}
  - {metric: slip.replay_drift.position_max_pct_of_path, max: 0.1, note: "measured 0.049"}
  - {metric: reference_conditioning.g_r_position_deviation_max_m, max: 0.3, note: "the blends move g_r by 0.127 m at most"}
  - {window: 0, metric: position_error_max_m, min: 0.279, max: 0.465, note: "rest: measured 0.372; kinematic plant 0.372"}
  - {window: 1, metric: position_error_max_m, min: 0.501, max: 0.834, note: "forward, turning: measured 0.665; kinematic plant 0.667"}
  - {window: 2, metric: position_error_max_m, min: 0.552, max: 0.920, note: "forward, turning: measured 0.733; kinematic plant 0.736"}
  - {window: 3, metric: position_error_max_m, min: 0.575, max: 0.958, note: "straight: measured 0.750; kinematic plant 0.766"}
  - {window: 4, metric: position_error_max_m, min: 0.472, max: 0.786, note: "turn in place: measured 0.657; kinematic plant 0.629"}
  - {window: 5, metric: position_error_max_m, min: 0.490, max: 0.817, note: "lateral: measured 0.674; kinematic plant 0.654"}
  - {window: 6, metric: position_error_max_m, min: 0.632, max: 1.053, note: "reversing turn: measured 0.858; kinematic plant 0.842"}
  - {window: 7, metric: position_error_max_m, min: 0.791, max: 1.319, note: "reversing turn: measured 1.043; kinematic plant 1.055"}
  - {window: 8, metric: position_error_max_m, min: 0.446, max: 0.744, note: "rest: measured 0.574; kinematic plant 0.595"}
