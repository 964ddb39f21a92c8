# expect: exactly one distribution key per parameter @ 8
name: bad
mission: short-approach.yaml
trials: 2
parameters:
  - path: start_x_m
    uniform: {low: 1.5, high: 2.5}
    normal: {mean: 2, sd: 0.1}
