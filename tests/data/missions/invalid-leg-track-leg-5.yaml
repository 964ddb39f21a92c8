# expect: leg_track.leg @ 6
name: leg-track-leg-5
steps:
  - name: circle
    leg_track:
      leg: 5
      plane: x0z0
      diameter_m: 0.04
      period_s: 120
