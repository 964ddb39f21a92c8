# expect: truncation bounds that overlap mean +- 2 sd @ 7
name: bad
mission: short-approach.yaml
trials: 2
parameters:
  - path: start_yaw_deg
    normal: {mean: 0, sd: 1, min: 5}
