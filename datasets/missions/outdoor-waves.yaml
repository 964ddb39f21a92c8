# Recording for datasets/outdoor-waves: open water with wind, gusts and a short sea that
# rolls the camera, sun glare on the image and a GPS-like fix; the vehicle servoes over a
# drifting tagged buoy.
name: outdoor-waves
seed: 3
world:
  boundary: {kind: open_water}
  environment:
    current: {speed_mps: 0.01, direction_deg: 100, variation_sigma_mps: 0.005, variation_tau_s: 60}
    wind: {mean_speed_mps: 3.0, direction_deg: 120, gust_sigma_mps: 0.8, gust_tau_s: 4.0}
    waves: {significant_height_m: 0.03, peak_period_s: 1.5, direction_deg: 120}
  targets:
    - name: buoy
      position_m: [2.5, 0.8]
      yaw_deg: -30
      mass_kg: 2.0
      diameter_m: 0.14
      leeway_fraction: 0.005
      tags: [{family: tag36h11, id: 0, size_m: 0.12}]
localization: {kind: gps, rate_hz: 10, position_noise_m: 0.02, heading_noise_deg: 1.0}
camera:
  noise_sigma: 3.0
  glare: {center_px: [450, 130], radius_px: 60, peak_grey: 120}
perception: {mode: rendered}
start:
  position_m: [2.06, 1.02]
  yaw_deg: -24
limits:
  max_duration_s: 12
steps:
  - name: servo
    settle: {target: buoy, tolerance_m: 0.05, tolerance_deg: 6, dwell_s: 16}
    timeout_s: 12
