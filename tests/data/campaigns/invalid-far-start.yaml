# expect: `start.position_m[0]` = -1e300 @ 6
name: bad
mission: short-approach.yaml
trials: 2
parameters:
  - path: start_x_m
    uniform: {low: -1.0e300, high: 1.0e300}
