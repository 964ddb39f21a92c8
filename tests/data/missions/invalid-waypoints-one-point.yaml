# expect: track.path.waypoints.points_m @ 8
name: waypoints-one-point
steps:
  - name: line
    track:
      path:
        waypoints:
          points_m: [[1.0, 1.0]]
      speed_mps: 0.1
