# expect: `parameters[0].uniform.high` = 1e308 @ 7
name: bad
mission: short-approach.yaml
trials: 2
parameters:
  - path: start_x_m
    uniform: {low: -1.0e308, high: 1.0e308}
