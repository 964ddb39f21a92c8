# expect: swap `low` and `high` @ 7
name: bad
mission: short-approach.yaml
trials: 2
parameters:
  - path: start_x_m
    uniform: {low: 2.5, high: 1.5}
