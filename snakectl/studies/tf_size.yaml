# The paper's trade-off, measured: a smaller transverse function (eps) tracks more precisely and
# asks for faster joints; a larger gain k_g pulls the error in faster. The paper's scenario on the
# exact kinematic plant, over eps x k_g.
name: tf_size
description: >
  Tracking precision against peak joint rate over the transverse function's size eps (its Section V
  shaping kept) and the gain k_g, on the kinematic plant.
base: paper_section5
set:
  outputs.figures: false
grid:
  controller.tf.eps: [0.25, 0.5, 0.75, 1.0, 1.5]
  controller.k_g: [0.5, 1.0, 2.0, 4.0]
timeout_s: 300
outputs:
  recordings: failed
  figures:
    - name: precision_vs_rate
      kind: line
      x: metrics.phi_dot_abs_max_rad_s
      y: metrics.position_error_max_m
      by: [controller.k_g]
      log: true
      logx: true
    - name: z_vs_eps
      kind: line
      x: controller.tf.eps
      y: metrics.z_norm_max
      log: true
    - name: position_error_map
      kind: map
      x: controller.tf.eps
      y: controller.k_g
      metric: metrics.position_error_max_m
      log: true
    - name: peak_rate_map
      kind: map
      x: controller.tf.eps
      y: controller.k_g
      metric: metrics.phi_dot_abs_max_rad_s
      log: true
