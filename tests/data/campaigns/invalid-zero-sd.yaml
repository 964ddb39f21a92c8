# expect: `parameters[0].normal.sd` = 0 @ 7
name: bad
mission: short-approach.yaml
trials: 2
parameters:
  - path: start_yaw_deg
    normal: {mean: 0, sd: 0}
