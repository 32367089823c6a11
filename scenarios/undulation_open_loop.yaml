# Open-loop validation of the MuJoCo snake: a slow phase-shifted undulation of 0.4 rad at
# 0.1 Hz around the nominal stance, friction coefficient 1. The wheels should roll without
# side slip: the run measures how far they do not.
name: undulation_open_loop
description: >
  Open-loop undulation on the MuJoCo plant (no reference tracking): slip, loads and the drift
  of the kinematic model replayed on the measured joint motion.
duration: 60.0
control_rate_hz: 1000.0
control_mode: zoh
plant:
  type: mujoco
  friction: 1.0
controller:
  type: undulation
  amplitude: 0.4
  frequency_hz: 0.1
  phase_lag: 1.5707963267948966
  centre: nominal
  ramp_s: 2.0
reference:   # the reference is not tracked; it only gives the position-error columns a frame
  table:
    - {t0: 0.0, t1: 60.0, v: [0.0, 0.0, 0.0]}
outputs:
  record_rate_hz: 50.0
