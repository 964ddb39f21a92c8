# expect: steps[1].timeout_s @ 8
name: negative-timeout
steps:
  - name: hold
    wait: {duration_s: 1}
  - name: go
    approach: {point_m: [4.0, 3.0]}
    timeout_s: -5
