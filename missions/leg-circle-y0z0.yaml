# Leg action tracking: leg 1's end point along a circle of 0.14 m diameter in the y0z0
# plane of its base frame, one lap in 2 min, the body holding station (paper: MAE 2.27 mm).
name: leg-circle-y0z0
seed: 1
start:
  position_m: [3.0, 3.0]
steps:
  - name: circle
    leg_track:
      leg: 1
      plane: y0z0
      diameter_m: 0.14
      period_s: 120
