# The engine against tests/ros_peer.py (a ROS node of eclipse-zenoh and rosbags): hold, then
# find tag 8 of the real ViSP RealSense image the peer publishes as its camera. The file holds
# the engine's part of a mission alone, as a run on a real boat needs: no simulated bodies,
# no simulated pose fix.
name: ros-cross
world:
  targets:
    - name: board
      position_m: [1.0, 0.0]
      tags: [{family: tag36h11, id: 8, size_m: 0.053}]
perception: {mode: rendered}
localization: {rate_hz: 50}
steps:
  - name: hold
    wait: {duration_s: 0.5}
  - name: acquire
    search: {target: board, spacing_m: 0.25, extent_m: 1.0}
    timeout_s: 5
