name: nan-goal
start: {position_m: [3.0, 3.0]}
steps:
  - name: go
    approach:
      point_m: [.nan, .inf]
