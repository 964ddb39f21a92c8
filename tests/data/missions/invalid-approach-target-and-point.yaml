# expect: both target and point_m @ 8
name: approach-target-and-point
world:
  targets:
    - {name: buoy, position_m: [4.0, 3.0], mass_kg: 0.5, diameter_m: 0.2}
steps:
  - name: go
    approach:
      target: buoy
      point_m: [4.0, 3.0]
