# expect: unknown field `position_noise` @ 6
name: localization-unknown-key
localization:
  kind: gps
  rate_hz: 10
  position_noise: 0.02
  heading_noise_deg: 1
steps:
  - name: hold
    wait: {duration_s: 1}
