# Maneuverability: pass a 0.2 m high low floating obstacle in the fully-actuated posture: fails, as in
# the paper's failing attempt (the body underside is 0.185 m high).
name: low-obstacle-fail
seed: 1
world:
  boundary: {kind: pool, size_x_m: 6.0, size_y_m: 6.0}
  obstacles:
    - {kind: low, centre_m: [3.0, 3.0], size_m: [0.15, 0.15], height_m: 0.20}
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
