# expect: track.path.circle.diameter_m @ 10
name: circle-zero-diameter
steps:
  - name: circle
    track:
      speed_mps: 0.1
      path:
        circle:
          centre_m: [3.0, 3.0]
          diameter_m: 0
