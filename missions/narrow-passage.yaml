# Maneuverability: pass a 1.1 m narrow passage,
# reshaping first (max_width_m 1.05) as in the paper's successful attempt.
name: narrow-passage
seed: 1
world:
  boundary: {kind: pool, size_x_m: 6.0, size_y_m: 6.0}
  obstacles:
    - {kind: narrow_passage, centre_m: [3.0, 3.0], yaw_deg: 0, width_m: 1.1, length_m: 0.6}
start:
  position_m: [1.2, 3.0]
  yaw_deg: 0
steps:
  - name: reshape
    posture:
      constraints: {max_width_m: 1.05}
    timeout_s: 60
  - name: through
    approach:
      point_m: [4.8, 3.0]
      yaw_deg: 0
      speed_mps: 0.1
    timeout_s: 90
