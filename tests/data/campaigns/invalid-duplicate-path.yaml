# expect: a path not already varied by another parameter @ 8
name: bad
mission: short-approach.yaml
trials: 2
parameters:
  - path: start_x_m
    uniform: {low: 1.5, high: 2.5}
  - path: start.position_m[0]
    fixed: 2.0
