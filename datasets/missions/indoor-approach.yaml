# Recording for datasets/indoor-approach: a calm pool, the vehicle starts 0.25 m behind and
# 0.1 m beside the tag's settle point and servoes over it on the camera alone.
name: indoor-approach
seed: 7
world:
  boundary: {kind: pool, size_x_m: 6.0, size_y_m: 6.0}
  targets:
    - name: tag
      position_m: [3.0, 3.0]
      yaw_deg: 10
      mass_kg: 1.0
      diameter_m: 0.14
      leeway_fraction: 0.0
      tags: [{family: tag36h11, id: 0, size_m: 0.12}]
start:
  position_m: [2.45, 3.05]
  yaw_deg: 0
perception: {mode: rendered}
limits:
  max_duration_s: 12
steps:
  - name: servo
    settle: {target: tag, tolerance_m: 0.02, tolerance_deg: 3, dwell_s: 16}
    timeout_s: 12
