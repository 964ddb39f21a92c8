# expect: track.speed_mps @ 7
name: track-speed-out-of-range
steps:
  - name: circle
    track:
      path: {circle: {centre_m: [3.0, 3.0], diameter_m: 2.0}}
      speed_mps: 5.0
