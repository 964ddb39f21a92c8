# Every step kind, every path shape and every on_failure form.
name: every-step-kind
seed: 7
world:
  boundary: {kind: pool, size_x_m: 6.0, size_y_m: 6.0}
  targets:
    - {name: buoy, position_m: [4.5, 3.0], mass_kg: 0.5, diameter_m: 0.2}
start:
  position_m: [1.5, 3.0]
  yaw_deg: 0
  posture: fully_actuated
steps:
  - name: settle
    wait: {duration_s: 2}
  - name: narrow
    posture:
      constraints: {max_width_m: 1.05}
    timeout_s: 60
  - name: wide
    posture: {mode: fully_actuated}
  - name: to-buoy
    approach:
      target: buoy
      standoff_m: 0.6
      speed_mps: 0.1
    timeout_s: 120
    on_failure:
      retry: {times: 2, from: settle}
  - name: to-point
    approach:
      point_m: [3.0, 3.0]
      yaw_deg: 90
      tolerance_m: 0.1
      tolerance_deg: 5
    on_failure: {goto: circle}
  - name: circle
    track:
      path: {circle: {centre_m: [3.0, 3.0], diameter_m: 1.0, start_angle_deg: 90}}
      speed_mps: 0.1
      heading: tangent
      laps: 0.5
  - name: eight
    track:
      path:
        figure_eight: {centre_m: [3.0, 3.0], extent_x_m: 1.5, extent_y_m: 1.0}
      speed_mps: 0.1
      heading: {fixed_deg: 30}
  - name: line
    track:
      path:
        waypoints:
          points_m:
            - [2.0, 2.0]
            - [4.0, 2.0]
            - [4.0, 4.0]
      speed_mps: 0.1
      approach_start: false
  - name: leg
    leg_track:
      leg: 2
      plane: x0y0
      diameter_m: 0.1
      period_s: 60
      laps: 1
  - name: drive
    teleop:
      script:
        - {duration_s: 2, u_mps: 0.1}
        - {duration_s: 1, r_radps: 0.2}
        - {duration_s: 1, v_mps: -0.05}
    on_failure: abort
limits:
  max_duration_s: 1200
  abort_on_collision: true
