# Campaign tests: random starts and current on the short approach, swept over the speed.
name: short
mission: short-approach.yaml
trials: 4
seed: 3
perception: model
parameters:
  - path: start_x_m
    uniform: {low: 1.8, high: 2.7}
  - path: start_yaw_deg
    normal: {mean: 0, sd: 5, min: -10, max: 10}
  - path: current_speed_mps
    choice: {values: [0.0, 0.02], weights: [3, 1]}
sweep:
  - path: steps[0].approach.speed_mps
    values: [0.1, 0.25]
