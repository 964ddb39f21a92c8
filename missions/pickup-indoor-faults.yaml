# The indoor pickup with sensor faults, to show the failsafes: the motion-capture fix drops
# out for 2 s during the approach (the vehicle holds still, thrusters off, and goes on when
# the fix is back), and the camera goes dark for 8 s while servoing over the target: longer
# than the 5 s the failsafe waits, so the settle step fails once and its retry settles once
# the camera is back. The fast corner model stands in for the rendered camera.
name: pickup-indoor-faults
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
perception: {mode: model}
start:
  position_m: [1.2, 1.5]
  yaw_deg: 0
limits:
  max_duration_s: 400
failsafe: {pose_fix_timeout_s: 1.0, camera_timeout_s: 1.0, recover_within_s: 5.0}
faults:
  - {stream: pose_fix, start_s: 5.0, duration_s: 2.0, fault: drop}
  - {stream: camera, start_s: 16.0, duration_s: 8.0, fault: drop}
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
    on_failure: {retry: {times: 1}}
  - name: pickup
    pickup: {target: buoy, capture_radius_m: 0.10}
    timeout_s: 60
    on_failure: {retry: {times: 2, from: settle}}
  - name: transport
    transport: {speed_mps: 0.15}
    timeout_s: 120
