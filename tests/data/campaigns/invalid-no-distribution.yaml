# expect: one distribution key beside `path` @ 8
name: bad
mission: short-approach.yaml
trials: 2
parameters:
  - path: start_x_m
    uniform: {low: 1.5, high: 2.5}
  - path: start_y_m
