# Trajectory tracking in the paper's 6 m x 6 m pool: a circle of 2.4 m diameter at about
# 0.06 m/s for three laps (6.3 min), heading held, with motion-capture feedback (paper: distance MAE 12.5-12.8 mm).
name: pool-circle
seed: 1
world:
  boundary: {kind: pool, size_x_m: 6.0, size_y_m: 6.0}
start:
  position_m: [4.2, 3.0]
  yaw_deg: 0
steps:
  - name: circle
    track:
      path: {circle: {centre_m: [3.0, 3.0], diameter_m: 2.4}}
      speed_mps: 0.06
      heading: {fixed_deg: 0}
      laps: 3
