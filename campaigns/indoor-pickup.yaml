# The paper's indoor pickup (70 % of 10 trials, 116 s on average) as we model it: the pool
# mission with the start pose, the buoy's position and heading, the weak pool current and the
# tag detection drawn anew each trial. Model-mode perception, for thousands of trials.
name: indoor-pickup
mission: ../missions/pickup-indoor.yaml
trials: 1000
seed: 1
perception: model
parameters:
  # Where the vehicle is put in the water: within about 0.2 m and 10 degrees.
  - path: start_x_m
    uniform: {low: 1.0, high: 1.4}
  - path: start_y_m
    uniform: {low: 1.3, high: 1.7}
  - path: start_yaw_deg
    normal: {mean: 0, sd: 5, min: -15, max: 15}
  # Where the buoy floats.
  - path: target_x_m
    uniform: {low: 3.2, high: 3.6}
  - path: target_y_m
    uniform: {low: 3.4, high: 3.8}
  - path: world.targets[0].yaw_deg
    uniform: {low: -180, high: 180}
  # The pool's circulation: weak, from any direction.
  - path: current_speed_mps
    uniform: {low: 0.0, high: 0.01}
  - path: current_direction_deg
    uniform: {low: 0, high: 360}
  # Tag corner noise of the detector, px.
  - path: corner_noise_px
    normal: {mean: 0.15, sd: 0.05, min: 0.05, max: 0.4}
