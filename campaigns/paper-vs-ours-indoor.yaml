# The paper's method against ours in the calibrated twin, indoors: the trials of
# indoor-pickup.yaml, with each camera frame placed with the pose at its arrival (the paper's)
# or at its exposure (ours), and the MPC's velocity weight the paper's (0.01: dead-beat, which
# the twin's thrusters cannot follow) or ours (Q / 4). The point with the paper's placement and
# our weight is the validation against the paper's 7 of 10 (SIM_VALIDATION.md).
name: paper-vs-ours-indoor
mission: ../missions/pickup-indoor.yaml
trials: 500
seed: 1
perception: model
parameters:
  - path: start_x_m
    uniform: {low: 1.0, high: 1.4}
  - path: start_y_m
    uniform: {low: 1.3, high: 1.7}
  - path: start_yaw_deg
    normal: {mean: 0, sd: 5, min: -15, max: 15}
  - path: target_x_m
    uniform: {low: 3.2, high: 3.6}
  - path: target_y_m
    uniform: {low: 3.4, high: 3.8}
  - path: world.targets[0].yaw_deg
    uniform: {low: -180, high: 180}
  - path: current_speed_mps
    uniform: {low: 0.0, high: 0.01}
  - path: current_direction_deg
    uniform: {low: 0, high: 360}
  - path: corner_noise_px
    normal: {mean: 0.15, sd: 0.05, min: 0.05, max: 0.4}
sweep:
  - path: perception.place_at_exposure
    values: [false, true]
  - path: control.mpc.qv
    values: [[0.01, 0.01, 0.01], [1000.0, 1000.0, 250.0]]
