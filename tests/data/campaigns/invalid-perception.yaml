# expect: unknown variant `camera` @ 5
name: bad
mission: short-approach.yaml
trials: 2
perception: camera
