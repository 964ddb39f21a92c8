# The engine against tests/ros_peer.py (a ROS node of eclipse-zenoh and rosbags): hold, then
# find tag 8 of the real ViSP RealSense image the peer publishes as its camera.
name: ros-cross
world:
  targets:
    - name: board
      position_m: [1.0, 0.0]
      mass_kg: 1.0
      diameter_m: 0.3
      tags: [{family: tag36h11, id: 8, size_m: 0.053}]
perception: {mode: rendered}
localization: {kind: motion_capture, rate_hz: 50, position_noise_m: 0.001, heading_noise_deg: 0.1}
steps:
  - name: hold
    wait: {duration_s: 0.5}
  - name: acquire
    search: {target: board, spacing_m: 0.25, extent_m: 1.0}
    timeout_s: 5
