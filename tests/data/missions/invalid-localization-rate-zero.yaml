# expect: localization.rate_hz @ 5
name: localization-rate-zero
localization:
  kind: gps
  rate_hz: 0
  position_noise_m: 0.02
  heading_noise_deg: 1
steps:
  - name: hold
    wait: {duration_s: 1}
