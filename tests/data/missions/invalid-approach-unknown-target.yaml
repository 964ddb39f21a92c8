# expect: approach.target @ 10
name: approach-unknown-target
world:
  targets:
    - {name: buoy, position_m: [4.0, 3.0], mass_kg: 0.5, diameter_m: 0.2}
steps:
  - name: go
    approach:
      standoff_m: 0.3
      target: ghost
