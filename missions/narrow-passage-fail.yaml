# Maneuverability: pass a 1.1 m narrow passage in the fully-actuated posture: fails, as in
# the paper's failing attempt (the fully-actuated posture is 1.29 m wide).
name: narrow-passage-fail
seed: 1
world:
  boundary: {kind: pool, size_x_m: 6.0, size_y_m: 6.0}
  obstacles:
    - {kind: narrow_passage, centre_m: [3.0, 3.0], yaw_deg: 0, width_m: 1.1, length_m: 0.6}
start:
  position_m: [1.2, 3.0]
  yaw_deg: 0
steps:
  - name: through
    approach:
      point_m: [4.8, 3.0]
      yaw_deg: 0
      speed_mps: 0.1
    timeout_s: 90
