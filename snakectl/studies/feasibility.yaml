# Where does the non-slip assumption hold? The paper's scenario on MuJoCo contact physics over the
# time scale s (the whole reference slowed down s times along the same path) and the wheels'
# friction coefficient mu, with the slip measured per row of the reference table: the map says
# which row sets the slow-down the whole scenario pays.
name: feasibility
description: >
  The paper's scenario on MuJoCo over time_scale x friction: worst-wheel lateral slip (in % of the
  run's speed), friction use and lift-off per reference row; the non-slip criterion is 0.5 %.
base: paper_section5_mujoco_slow
set:
  outputs.figures: false
grid:
  time_scale: [4.0, 8.0, 16.0, 24.0, 32.0]
  plant.friction: [0.5, 1.0, 2.0]
timeout_s: 1800
outputs:
  recordings: none
  figures:
    - name: slip_per_row
      kind: map
      x: time_scale
      y: plant.friction
      metric: "metrics.windows[*].slip.worst_wheel_lateral_rms_pct"
      criterion: 0.5
      log: true
    - name: liftoff_per_row
      kind: map
      x: time_scale
      y: plant.friction
      metric: "metrics.windows[*].slip.liftoff_fraction_max"
    - name: friction_use_per_row
      kind: map
      x: time_scale
      y: plant.friction
      metric: "metrics.windows[*].slip.friction_use_max"
    - name: slip_whole_run
      kind: line
      x: time_scale
      y: metrics.slip.worst_wheel_lateral_rms_pct
      by: [plant.friction]
      criterion: 0.5
      log: true
