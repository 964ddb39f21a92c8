# Maneuverability: pass a crossbar 0.40 m above the water in the fully-actuated posture: fails, as in
# the paper's failing attempt (the body top stands 0.475 m high).
name: crossbar-fail
seed: 1
world:
  boundary: {kind: pool, size_x_m: 6.0, size_y_m: 6.0}
  obstacles:
    - {kind: crossbar, centre_m: [3.0, 3.0], yaw_deg: 0, span_m: 2.0, height_m: 0.40}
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
