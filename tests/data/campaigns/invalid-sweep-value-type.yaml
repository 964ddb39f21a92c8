# expect: invalid type @ 8
name: bad
mission: short-approach.yaml
trials: 2
sweep:
  - path: steps[0].approach.speed_mps
    values:
      - fast
