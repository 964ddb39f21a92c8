# expect: `world.targets[0].position_m[0]` = NaN: expected a finite number @ 6
name: nan-target
world:
  targets:
    - name: buoy
      position_m: [.nan, 3.0]
      mass_kg: 2.0
      diameter_m: 0.14
steps:
  - name: hold
    wait: {duration_s: 1}
