# expect: a grid over one or two parameters @ 5
name: bad
mission: short-approach.yaml
trials: 2
sweep:
  - {path: start_x_m, values: [1.5, 2.0]}
  - {path: start_y_m, values: [2.5, 3.0]}
  - {path: start_yaw_deg, values: [0, 5]}
