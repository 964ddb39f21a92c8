# expect: neither target nor point_m @ 5
name: approach-no-goal
steps:
  - name: go
    approach:
      speed_mps: 0.1
