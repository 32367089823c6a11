# The straight line of straight_line.yaml (time-scaled by 16, 250 Hz, TF law of Section V) on
# rough ground: a seeded height field of 0.5 mm RMS with bumps of about 0.5 m, each wheel's
# friction coefficient drawn from [0.6, 1.0], and a 1 kg payload riding 5 cm above the head axle.
# The floor is level: on a rough floor tilted by even 1 degree the rigid snake does not come to
# rest on its wheels (docs/studies.md, "Robustness"), and validate refuses it. On the flat floor the same
# run gives max ||z|| = 0.049 and a position error of 0.719 m (straight_line.yaml).
name: robust_terrain
description: >
  Straight line on MuJoCo over rough ground (0.5 mm RMS), uneven wheel friction, a payload on the head.
duration: 50.0
time_scale: 16.0
control_rate_hz: 250.0
control_mode: zoh
plant:
  type: mujoco
  friction: 1.0
  slip_rate_hz: 100.0
controller:
  gamma: 1.0471975511965976   # pi/3
  k_g: 1.0
  k_eta: 3.0
  variant: section5
  tf: {eps: 1.0, eps31: 0.4, eps32: 0.8, eps54: 0.4, d2: 2.0, d3: 1.0}
reference:
  beta: 0.01
  table:
    - {t0: 0.0,  t1: 5.0,  v: [0.0, 0.0, 0.0]}
    - {t0: 5.0,  t1: 10.0, v: [0.0, 0.0, 0.0], dv_dt: [0.08, 0.0, 0.0]}
    - {t0: 10.0, t1: 40.0, v: [0.4, 0.0, 0.0]}
    - {t0: 40.0, t1: 45.0, v: [0.4, 0.0, 0.0], dv_dt: [-0.08, 0.0, 0.0]}
    - {t0: 45.0, t1: 50.0, v: [0.0, 0.0, 0.0]}
perturbations:
  wheel_friction: [0.6, 1.0]
  payload:
    - {segment: head, mass_kg: 1.0}   # 5 cm above the head axle
  floor:
    roughness: {amplitude_m: 0.0005, wavelength_m: 0.5}
outputs:
  record_rate_hz: 10.0
# Regression bounds: measured, about 10 % of margin. The rigid snake (vertical hinges only: no
# roll or pitch between segments) cannot keep six wheels on uneven ground: it rests on three,
# the others lift off (61 % of the time for the worst wheel) and the wheels skid, so the
# kinematic model's replay drifts far from the physics. The bounds hold both the tracking and
# the fact that the terrain acts (lift-off at least 0.3).
expect:
  - {metric: completed, equals: true}
  - {metric: z_norm_max, max: 0.75, note: "measured 0.683 (0.049 on the flat floor)"}
  # on a floor where the snake rests on three of six wheels the run is chaotic: the last bits of a
  # MuJoCo build move this figure as much as a new terrain draw does, so its bound covers the draws
  - {metric: position_error_max_m, max: 1.7, note: "seed 0: 0.963 (MuJoCo 4.1, znver3), 1.008 (4.1, Xeon), 1.196 (4.2, Xeon); seeds 0, 2, 3, 5, 6 on 4.2: 0.87 to 1.55 (seeds 1, 4, 7 roll away while settling)"}
  - {metric: slip.liftoff_fraction_max, min: 0.3, note: "measured 0.608 (0 on the flat floor)"}
  - {metric: slip.worst_wheel_lateral_rms_pct, min: 5.0, note: "measured 32.4 (0.014 flat)"}
