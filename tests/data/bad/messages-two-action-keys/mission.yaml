name: two-actions
start: {position_m: [3.0, 3.0]}
steps:
  - name: both
    wait: {duration_s: 1}
    approach: {point_m: [4.0, 3.0]}
