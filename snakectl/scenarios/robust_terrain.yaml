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
replicates: 8            # check holds the bounds over the terrains and frictions of seeds 0 to 7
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
# Regression bounds, over the 8 replicates. The rigid snake (vertical hinges only: no roll or
# pitch between segments) cannot keep six wheels on uneven ground: it rests on three, the others
# lift off (54 to 65 % of the time for the worst wheel) and the wheels skid, and the run is
# chaotic. Measured over seeds 0 to 23 on MuJoCo 4.2.0 (znver3), seeds 0 to 7 on MuJoCo 4.1.0, and
# seeds 0 to 7 with numba, numpy and libm compiled for a generic x86-64:
#  * a third of the draws (seeds 1, 4, 7, 12, 15, 17, 19, 23, on every build) are a terrain on
#    which the snake does not come to rest: refused, a replicate that did not complete; every
#    draw that starts completes;
#  * the others are bimodal: the snake either tracks (max position error 0.85 to 1.7 m, max ||z||
#    0.3 to 1.4, lateral slip 31 to 60 % of speed) or skids (1.8 to 3.5 m, ||z|| 3.2 to 4.6, slip
#    130 to 170 %), and which one a draw takes moves with the build (seed 0: 2.49 m on MuJoCo
#    4.2, 0.96 m on 4.1, 0.98 m with generic code);
#  * the median over 8 seeds is 0.98 m (4.2), 0.99 m (4.1), 1.01 m (generic) for seeds 0 to 7,
#    1.02 m and 1.76 m for seeds 8 to 15 and 16 to 23 (4.2).
# So the bounds hold what is robust (the share of draws that run, how much the terrain acts) and
# bound the tracking only above the skidding mode: a median past 3.5 m needs three draws that
# lose the path further than any of the 32 measured.
expect:
  - {metric: completed, stat: fraction, min: 0.5, note: "5 of 8 on every build: 3 draws refused, the others complete"}
  - {metric: position_error_max_m, stat: median, max: 3.5, note: "medians 0.98 to 1.76 m over four seed sets and three builds; one run 0.85 to 3.50 m (0.719 on the flat floor)"}
  - {metric: z_norm_max, stat: median, max: 5.0, note: "medians 0.64 to 3.2; one run 0.33 to 4.63 (0.049 on the flat floor)"}
  - {metric: slip.liftoff_fraction_max, stat: min, min: 0.5, note: "the terrain acts on every draw: 0.544 to 0.652 (0 on the flat floor)"}
  - {metric: slip.worst_wheel_lateral_rms_pct, stat: min, min: 20.0, note: "30.8 to 170 % of speed (0.014 on the flat floor)"}
