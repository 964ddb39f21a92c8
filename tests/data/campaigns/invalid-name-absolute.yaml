# expect: a plain name for the output folder @ 2
name: /tmp/outside
mission: short-approach.yaml
trials: 2
parameters:
  - path: start_x_m
    uniform: {low: 1.5, high: 2.5}
