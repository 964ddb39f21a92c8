name: tiny
mission: mission.yaml
trials: 3
seed: 1
parameters:
  - path: start_x_m
    uniform: {low: 2.9, high: 3.1}
