# expect: unknown field `enviroment` @ 4
name: world-unknown-key
world:
  enviroment:
    wind: {mean_speed_mps: 2.0}
steps:
  - name: hold
    wait: {duration_s: 1}
