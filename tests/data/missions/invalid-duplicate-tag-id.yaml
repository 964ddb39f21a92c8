# expect: `world.targets[1].tags[0].id` = 0: expected an id no other tag36h11 tag has (target 0 has it) @ 11
name: duplicate-tag-id
world:
  targets:
    - name: buoy
      position_m: [4.0, 3.0]
      tags: [{family: tag36h11, id: 0, size_m: 0.12}]
    - name: decoy
      position_m: [2.0, 3.0]
      tags:
        - {family: tag36h11, id: 0, size_m: 0.12}
start: {position_m: [3.0, 3.0]}
steps:
  - name: go
    approach: {target: buoy}
