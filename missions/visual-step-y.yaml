# Visual feedback tracking: start 0.125 m in y from the tag (camera l_cb = 0.42 m ahead of the body
# centre, looking down) and servo on the camera errors alone until they stay within 2 cm and
# 3 deg for 16 s (paper: MAE 16.1 mm x, 17.9 mm y, 0.0849 rad; settling 10.8 / 15.07 /
# 15.70 s).
name: visual-step-y
seed: 1
world:
  boundary: {kind: pool, size_x_m: 6.0, size_y_m: 6.0}
  targets:
    - name: tag
      position_m: [3.0, 3.0]
      mass_kg: 1.0
      diameter_m: 0.14
      leeway_fraction: 0.0
      tags: [{family: tag36h11, id: 0, size_m: 0.12}]
start:
  position_m: [2.58, 2.875]
  yaw_deg: 0
perception: {mode: rendered}
steps:
  - name: servo
    settle: {target: tag, tolerance_m: 0.02, tolerance_deg: 3, dwell_s: 16}
    timeout_s: 120
