# expect: `parameters[0].fixed` = NaN: expected a finite number @ 7
name: bad
mission: short-approach.yaml
trials: 2
parameters:
  - path: start_x_m
    fixed: .nan
