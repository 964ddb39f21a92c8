# Object pickup in the 6 m x 6 m pool (paper, indoor: 70 % of 10 trials, 116 s on average):
# approach the floating target on the motion-capture fix, find its tag, servo over it with
# the camera, lower the body and capture it (re-settling after a miss), and carry it to the
# shore zone at the pool's east side.
name: pickup-indoor
seed: 1
world:
  boundary: {kind: pool, size_x_m: 6.0, size_y_m: 6.0}
  shore: {centre_m: [4.9, 3.0], size_m: [0.8, 5.0]}
  environment:
    current: {speed_mps: 0.005, direction_deg: 90}
  targets:
    - name: buoy
      position_m: [3.4, 3.6]
      yaw_deg: 20
      mass_kg: 2.0
      diameter_m: 0.14
      leeway_fraction: 0.03
      tags: [{family: tag36h11, id: 0, size_m: 0.12}]
localization: {kind: motion_capture, rate_hz: 100, position_noise_m: 0.001, heading_noise_deg: 0.1}
perception: {mode: rendered}
start:
  position_m: [1.2, 1.5]
  yaw_deg: 0
limits:
  max_duration_s: 400
steps:
  - name: approach
    approach: {target: buoy, standoff_m: 0.42, speed_mps: 0.2}
    timeout_s: 90
  - name: acquire
    search: {target: buoy, spacing_m: 0.25, extent_m: 1.0}
    timeout_s: 120
  - name: settle
    settle:
      target: buoy
      dwell_s: 16
      search_when_lost: {target: buoy, spacing_m: 0.25, extent_m: 1.0}
    timeout_s: 120
  - name: pickup
    pickup: {target: buoy, capture_radius_m: 0.10}
    timeout_s: 60
    on_failure: {retry: {times: 2, from: settle}}
  - name: transport
    transport: {speed_mps: 0.15}
    timeout_s: 120
