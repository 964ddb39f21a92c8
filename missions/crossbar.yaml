# Maneuverability: pass a crossbar 0.40 m above the water,
# reshaping first (max_body_top_m 0.37) as in the paper's successful attempt.
name: crossbar
seed: 1
world:
  boundary: {kind: pool, size_x_m: 6.0, size_y_m: 6.0}
  obstacles:
    - {kind: crossbar, centre_m: [3.0, 3.0], yaw_deg: 0, span_m: 2.0, height_m: 0.40}
start:
  position_m: [1.2, 3.0]
  yaw_deg: 0
steps:
  - name: reshape
    posture:
      constraints: {max_body_top_m: 0.37}
    timeout_s: 60
  - name: through
    approach:
      point_m: [4.8, 3.0]
      yaw_deg: 0
      speed_mps: 0.1
    timeout_s: 90
