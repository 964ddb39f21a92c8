# expect: settle.exit_ratio @ 15
name: settle-exit-ratio-below-one
world:
  targets:
    - name: buoy
      position_m: [2.0, 2.0]
      mass_kg: 2.0
      diameter_m: 0.14
      tags: [{family: tag36h11, id: 0, size_m: 0.12}]
steps:
  - name: settle
    settle:
      target: buoy
      smoothing_s: 2.0
      exit_ratio: 0.5
