# Open water with wind and a GPS-like fix; the vehicle from the shipped file.
name: open-water
seed: 3
vehicle_file: ../../../vehicles/quadboat.yaml
world:
  boundary: {kind: open_water}
  environment:
    wind: {mean_speed_mps: 4, direction_deg: 45, gust_sigma_mps: 0.5, gust_tau_s: 5}
    current: {speed_mps: 0.05, direction_deg: 180}
localization:
  kind: gps
  rate_hz: 10
  position_noise_m: 0.02
  heading_noise_deg: 1
start:
  position_m: [0.0, 0.0]
steps:
  - name: out
    approach: {point_m: [10.0, 0.0], speed_mps: 0.3}
    timeout_s: 120
