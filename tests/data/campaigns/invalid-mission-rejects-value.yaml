# expect: the mission rejects -1.0: `world.environment.wind.mean_speed_mps` = -1 @ 6
name: bad
mission: short-approach.yaml
trials: 2
parameters:
  - path: wind_speed_mps
    uniform: {low: -1.0, high: 3.0}
