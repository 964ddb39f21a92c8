# Object pickup outdoors (paper: 50 % of 10 trials, 132 s on average, with wind, waves and
# glare): open water with a shore zone, a drifting target, wind with gusts, a short sea that
# rolls the camera, sun glare on the image and a GPS-like fix instead of motion capture.
name: pickup-outdoor
seed: 1
world:
  boundary: {kind: open_water}
  shore: {centre_m: [6.0, 0.0], size_m: [1.0, 8.0]}
  environment:
    current: {speed_mps: 0.01, direction_deg: 100, variation_sigma_mps: 0.005, variation_tau_s: 60}
    wind: {mean_speed_mps: 3.0, direction_deg: 120, gust_sigma_mps: 0.8, gust_tau_s: 4.0}
    waves: {significant_height_m: 0.02, peak_period_s: 1.5, direction_deg: 120}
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
  glare: {center_px: [420, 150], radius_px: 80, peak_grey: 100}
perception:
  mode: rendered
  # The target's inertial fix combines the camera (rocked by the waves) with the 2 cm GPS fix:
  # measurements scatter by several centimetres, and the drifting buoy barely accelerates.
  # Filter accordingly, so that the estimated drift the pickup dead-reckons on is steady.
  estimator:
    position_sigma_m: 0.05
    yaw_sigma_rad: 0.05
    accel_psd_m2ps3: 1.0e-4
    yaw_accel_psd_rad2ps3: 1.0e-4
start:
  position_m: [0.0, 0.0]
  yaw_deg: 0
limits:
  max_duration_s: 400
  geofence: {centre_m: [3.0, 0.0], size_m: [12.0, 10.0]}
steps:
  - name: approach
    approach: {target: buoy, standoff_m: 0.42, speed_mps: 0.2}
    timeout_s: 90
  - name: acquire
    # The pattern drifts with the target's expected drift (current plus leeway).
    search: {target: buoy, spacing_m: 0.25, extent_m: 1.2, drift_mps: [-0.009, 0.023]}
    timeout_s: 150
  - name: settle
    settle:
      target: buoy
      tolerance_m: 0.05
      tolerance_deg: 6
      dwell_s: 16
      # The waves swing the errors through the tolerance at their 1.5 s period while the body
      # holds over the target on average: judge the errors low-passed over 2 s, and keep a
      # dwell through a swing up to 1.5 times the tolerance.
      smoothing_s: 2.0
      exit_ratio: 1.5
      search_when_lost: {target: buoy, spacing_m: 0.25, extent_m: 1.2, drift_mps: [-0.009, 0.023]}
    timeout_s: 150
  - name: pickup
    # Once the tag passes under the body the camera no longer sees it: advance quickly, so
    # that the dead-reckoned drift has little time to go wrong.
    pickup: {target: buoy, capture_radius_m: 0.10, advance_speed_mps: 0.1}
    timeout_s: 60
    on_failure: {retry: {times: 2, from: settle}}
  - name: transport
    transport: {speed_mps: 0.15}
    timeout_s: 150
