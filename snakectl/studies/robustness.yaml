# How much sensor noise and loop delay the digital TF law takes before ||z|| leaves twice its
# nominal bound: robust_noise.yaml's scenario (the paper's reference up to its reversing turns,
# 1 kHz, exact kinematic plant) over a white-noise level sigma (the same sigma in m on x and y and
# in rad on theta and both joint angles; no bias, ideal encoders) x an actuation delay of whole
# control periods. The point (0, 0) is the unperturbed run; sigma and the delay act alone on the
# first row and column.
name: robustness
description: >
  Sensor noise level x actuation delay -> max ||z|| and position error, digital TF law at 1 kHz on
  the paper's reference (t < 44 s), kinematic plant.
base: robust_noise
set:
  outputs.figures: false
  perturbations.sensor_noise.bias.theta: 0.0
  perturbations.sensor_noise.phi_resolution: null
  perturbations.sensor_noise.std.phi_dot: 0.0
zip:
  - perturbations.sensor_noise.std.x: [0.0, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3]
    perturbations.sensor_noise.std.y: [0.0, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3]
    perturbations.sensor_noise.std.theta: [0.0, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3]
    perturbations.sensor_noise.std.phi: [0.0, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3]
grid:
  perturbations.delay.actuation_s: [0.0, 0.001, 0.002, 0.003, 0.005, 0.007, 0.01, 0.02]
timeout_s: 300
outputs:
  recordings: failed
  figures:
    - name: z_norm_map
      kind: map
      x: perturbations.sensor_noise.std.x
      y: perturbations.delay.actuation_s
      metric: metrics.z_norm_max
      log: true
      criterion: 0.468
    - name: position_error_map
      kind: map
      x: perturbations.sensor_noise.std.x
      y: perturbations.delay.actuation_s
      metric: metrics.position_error_max_m
      log: true
