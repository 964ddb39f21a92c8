# expect: approach and wait @ 4
name: two-action-keys
steps:
  - name: both
    wait:
      duration_s: 1
    approach:
      point_m: [4.0, 3.0]
