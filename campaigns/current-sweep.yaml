# Indoor pickup against the water current: 0 to 0.08 m/s from a random direction, with the
# start and the buoy drawn as in indoor-pickup.yaml.
name: current-sweep
mission: ../missions/pickup-indoor.yaml
trials: 50
seed: 3
perception: model
parameters:
  - path: start_x_m
    uniform: {low: 1.0, high: 1.4}
  - path: start_y_m
    uniform: {low: 1.3, high: 1.7}
  - path: target_x_m
    uniform: {low: 3.2, high: 3.6}
  - path: target_y_m
    uniform: {low: 3.4, high: 3.8}
  - path: current_direction_deg
    uniform: {low: 0, high: 360}
sweep:
  - path: current_speed_mps
    values: [0.0, 0.02, 0.04, 0.06, 0.08]
