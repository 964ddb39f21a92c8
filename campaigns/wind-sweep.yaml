# Outdoor pickup against the mean wind speed: 0 to 6 m/s in steps of 1.5, gusts at a quarter
# of the mean, the direction and the start drawn as in outdoor-pickup.yaml.
name: wind-sweep
mission: ../missions/pickup-outdoor.yaml
trials: 50
seed: 2
perception: model
parameters:
  - path: start_x_m
    uniform: {low: -0.2, high: 0.2}
  - path: start_y_m
    uniform: {low: -0.2, high: 0.2}
  - path: wind_direction_deg
    normal: {mean: 120, sd: 20}
  - path: wind_gust_mps
    uniform: {low: 0.2, high: 1.0}
sweep:
  - path: wind_speed_mps
    values: [0.0, 1.5, 3.0, 4.5, 6.0]
