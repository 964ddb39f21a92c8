# expect: `trials` = 0: expected a number in [1, 10000000] @ 4
name: bad
mission: short-approach.yaml
trials: 0
