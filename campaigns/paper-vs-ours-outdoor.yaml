# The paper's method against ours in the calibrated twin, outdoors: the trials of
# outdoor-pickup.yaml, with each camera frame placed with the pose at its arrival (the paper's)
# or at its exposure (ours). The paper's point is the validation against its 5 of 10
# (SIM_VALIDATION.md); the paper's dead-beat MPC weight fails indoors already
# (paper-vs-ours-indoor.yaml) and is left out.
name: paper-vs-ours-outdoor
mission: ../missions/pickup-outdoor.yaml
trials: 500
seed: 1
perception: model
parameters:
  - path: start_x_m
    uniform: {low: -0.2, high: 0.2}
  - path: start_y_m
    uniform: {low: -0.2, high: 0.2}
  - path: start_yaw_deg
    normal: {mean: 0, sd: 10, min: -30, max: 30}
  - path: target_x_m
    uniform: {low: 2.3, high: 2.7}
  - path: target_y_m
    uniform: {low: 0.6, high: 1.0}
  - path: target_drift
    uniform: {low: 0.0, high: 0.01}
  - path: wind_speed_mps
    normal: {mean: 3.0, sd: 1.0, min: 0.0, max: 6.0}
  - path: wind_direction_deg
    normal: {mean: 120, sd: 20}
  - path: wind_gust_mps
    uniform: {low: 0.4, high: 1.2}
  - path: current_speed_mps
    uniform: {low: 0.0, high: 0.02}
  - path: wave_height_m
    uniform: {low: 0.01, high: 0.04}
  - path: wave_period_s
    uniform: {low: 1.2, high: 2.0}
  - path: corner_noise_px
    normal: {mean: 0.2, sd: 0.05, min: 0.05, max: 0.5}
sweep:
  - path: perception.place_at_exposure
    values: [false, true]
