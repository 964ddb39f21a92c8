# Trajectory tracking in the 6 m x 6 m pool: a figure-eight 2 m (x) by 2.12 m (y) at about
# 0.06 m/s, 2.25 laps (about 6 min), heading held (paper: distance MAE 12.5-16.5 mm).
name: pool-figure-eight
seed: 1
world:
  boundary: {kind: pool, size_x_m: 6.0, size_y_m: 6.0}
start:
  position_m: [3.0, 3.0]
  yaw_deg: 0
steps:
  - name: eight
    track:
      path: {figure_eight: {centre_m: [3.0, 3.0], extent_x_m: 2.0, extent_y_m: 2.12}}
      speed_mps: 0.06
      heading: {fixed_deg: 0}
      laps: 2.25
