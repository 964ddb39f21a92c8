# expect: found settle and pickup, expected exactly one action key among @ 11
name: two-newer-action-keys
world:
  targets:
    - name: buoy
      position_m: [3.4, 3.6]
      mass_kg: 2.0
      diameter_m: 0.14
      tags: [{family: tag36h11, id: 0, size_m: 0.12}]
steps:
  - name: both
    settle: {target: buoy}
    pickup: {target: buoy}
