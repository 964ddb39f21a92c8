# expect: unknown field `trails` @ 5
name: bad
mission: short-approach.yaml
seed: 1
trails: 10
