name: nan-target
world:
  targets:
    - name: buoy
      position_m: [.nan, 3.0]
      tags: [{family: tag36h11, id: 0, size_m: 0.12}]
start: {position_m: [3.0, 3.0]}
steps:
  - name: go
    approach: {target: buoy}
