# expect: world.targets[0].tags[0].size_m @ 10
name: tag-size
world:
  targets:
    - name: dummy
      mass_kg: 3.0
      diameter_m: 0.3
      position_m: [4.0, 3.0]
      tags:
        - {family: tag36h11, id: 0, size_m: 0.001}
steps:
  - name: hold
    wait: {duration_s: 1}
