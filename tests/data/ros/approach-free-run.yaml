# The indoor pickup's approach alone, for `sim serve --free-run` (the simulator paced by the
# wall clock, the engine following its clock topic).
name: approach-free-run
seed: 1
world:
  boundary: {kind: pool, size_x_m: 6.0, size_y_m: 6.0}
  targets:
    - name: buoy
      position_m: [3.0, 1.5]
      mass_kg: 2.0
      diameter_m: 0.14
      tags: [{family: tag36h11, id: 0, size_m: 0.12}]
localization: {kind: motion_capture, rate_hz: 100, position_noise_m: 0.001, heading_noise_deg: 0.1}
perception: {mode: rendered}
start:
  position_m: [1.2, 1.5]
  yaw_deg: 0
steps:
  - name: approach
    approach: {target: buoy, standoff_m: 0.42, speed_mps: 0.2}
    timeout_s: 30
