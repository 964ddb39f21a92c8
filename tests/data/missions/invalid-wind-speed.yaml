# expect: world.environment.wind.mean_speed_mps @ 6
name: wind-speed
world:
  environment:
    wind:
      mean_speed_mps: 55
      direction_deg: 90
steps:
  - name: hold
    wait: {duration_s: 1}
