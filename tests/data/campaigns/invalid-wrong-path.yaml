# expect: unknown field `enviroment` @ 8
name: bad
mission: short-approach.yaml
trials: 2
parameters:
  - path: start_x_m
    uniform: {low: 1.5, high: 2.5}
  - path: world.enviroment.wind.mean_speed_mps
    uniform: {low: 0, high: 3}
