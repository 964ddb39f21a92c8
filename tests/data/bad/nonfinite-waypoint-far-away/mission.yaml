name: far-waypoint
start: {position_m: [1.2, 1.5]}
steps:
  - name: go
    track: {path: {waypoints: {points_m: [[1, 1], [1e300, 2]]}}, speed_mps: 0.1}
