# Maneuverability: pass a 0.2 m high low floating obstacle,
# reshaping first (min_underside_m 0.25) as in the paper's successful attempt.
name: low-obstacle
seed: 1
world:
  boundary: {kind: pool, size_x_m: 6.0, size_y_m: 6.0}
  obstacles:
    - {kind: low, centre_m: [3.0, 3.0], size_m: [0.15, 0.15], height_m: 0.20}
start:
  position_m: [1.2, 3.0]
  yaw_deg: 0
steps:
  - name: reshape
    posture:
      constraints: {min_underside_m: 0.25}
    timeout_s: 60
  - name: through
    approach:
      point_m: [4.8, 3.0]
      yaw_deg: 0
      speed_mps: 0.1
    timeout_s: 90
