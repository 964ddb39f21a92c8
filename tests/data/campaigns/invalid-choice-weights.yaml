# expect: one weight per value (2) @ 7
name: bad
mission: short-approach.yaml
trials: 2
parameters:
  - path: current_speed_mps
    choice: {values: [0.0, 0.01], weights: [1, 2, 3]}
