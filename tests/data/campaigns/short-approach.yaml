# A short mission for campaign tests: drive 0.3-1.2 m to a point in the pool with a 6 s
# timeout, so that the near starts arrive and the far ones time out.
name: short-approach
seed: 1
world:
  boundary: {kind: pool, size_x_m: 6.0, size_y_m: 6.0}
  environment:
    current: {speed_mps: 0.0, direction_deg: 0}
localization: {kind: motion_capture, rate_hz: 100, position_noise_m: 0.001, heading_noise_deg: 0.1}
perception: {mode: model}
start:
  position_m: [2.0, 3.0]
  yaw_deg: 0
limits:
  max_duration_s: 20
steps:
  - name: approach
    approach: {point_m: [3.0, 3.0], speed_mps: 0.2, yaw_deg: 0}
    timeout_s: 6
