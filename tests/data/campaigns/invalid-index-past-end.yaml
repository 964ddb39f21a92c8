# expect: `start.position_m` has 2 items, so [2] is past its end @ 6
name: bad
mission: short-approach.yaml
trials: 2
parameters:
  - path: start.position_m[2]
    fixed: 1.0
