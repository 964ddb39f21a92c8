# expect: `steps[0].approach.point_m[0]` = NaN: expected a finite number @ 5
name: nan-approach-point
steps:
  - name: go
    approach: {point_m: [.nan, .inf]}
