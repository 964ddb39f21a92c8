# Leg action tracking: leg 1's end point along a circle in the x0y0 plane of its base frame,
# one lap in 2 min, the body holding station (paper: 0.14 m diameter, MAE 2.96 mm). The leg
# built from the paper's D-H table cannot draw a 0.14 m horizontal circle anywhere in its
# workspace (its horizontal stroke at a fixed depth is too short); 0.12 m is the largest
# we found, so this mission uses that.
name: leg-circle-x0y0
seed: 1
start:
  position_m: [3.0, 3.0]
steps:
  - name: circle
    leg_track:
      leg: 1
      plane: x0y0
      diameter_m: 0.12
      period_s: 120
