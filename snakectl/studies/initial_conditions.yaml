# How initial conditions spread the transient: 100 random initial poses and shapes of the snake,
# the paper's scenario on the kinematic plant. The reference starts at rest for 5 s (row 0), so
# row 0 holds the transient and the last rows the error the snake keeps.
name: initial_conditions
description: >
  100 random initial poses (x, y within 1 m, any heading) and shapes (phi1 in [0.5, 2.6] rad, phi2 in
  [-2.6, -0.5] rad) on the kinematic plant: distributions of the transient and of the final error.
base: paper_section5
set:
  outputs.figures: false
  initial.phi: [2.0943951023931953, -2.0943951023931953]   # a list, so that its items can be drawn
random:
  count: 100
  seed: 2026
  keys:
    initial.g[0]: {dist: uniform, low: -1.0, high: 1.0}
    initial.g[1]: {dist: uniform, low: -1.0, high: 1.0}
    initial.g[2]: {dist: uniform, low: -3.141592653589793, high: 3.141592653589793}
    initial.phi[0]: {dist: uniform, low: 0.5, high: 2.6}
    initial.phi[1]: {dist: uniform, low: -2.6, high: -0.5}
timeout_s: 300
outputs:
  recordings: failed
  figures:
    - name: transient
      kind: histogram
      metrics:
        - initial.z_norm0
        - metrics.windows[0].z_norm_max
        - metrics.windows[0].position_error_max_m
        - metrics.windows[0].z_decay_rate
      bins: 25
    - name: final_error
      kind: ecdf
      metrics:
        - metrics.z_norm_final
        - metrics.position_error_final_m
        - metrics.position_error_max_m
        - metrics.phi_dot_abs_max_rad_s
