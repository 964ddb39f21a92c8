# Indoor pickup against the initial offset: the vehicle starts 0.5 to 2.6 m west of the buoy's
# column (x), at a random heading, so the approach is longer and the first sight of the tag
# comes from further off.
name: offset-sweep
mission: ../missions/pickup-indoor.yaml
trials: 50
seed: 4
perception: model
parameters:
  - path: start_y_m
    uniform: {low: 1.0, high: 2.0}
  - path: start_yaw_deg
    uniform: {low: -90, high: 90}
sweep:
  - path: start_x_m
    values: [2.9, 2.2, 1.5, 0.8]
