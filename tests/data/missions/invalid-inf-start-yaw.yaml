# expect: `start.yaw_deg` = inf: expected a finite number @ 5
name: inf-start-yaw
start:
  position_m: [1.0, 1.0]
  yaw_deg: .inf
steps:
  - name: hold
    wait: {duration_s: 1}
