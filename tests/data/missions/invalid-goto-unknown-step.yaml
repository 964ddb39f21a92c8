# expect: nowhere @ 6
name: goto-unknown-step
steps:
  - name: go
    approach: {point_m: [4.0, 3.0]}
    on_failure: {goto: nowhere}
  - name: hold
    wait: {duration_s: 1}
