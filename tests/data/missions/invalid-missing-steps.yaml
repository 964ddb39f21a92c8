# expect: steps @ 2
name: missing-steps
seed: 3
start:
  position_m: [3.0, 3.0]
