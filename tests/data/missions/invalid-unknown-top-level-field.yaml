# expect: speed_limit @ 3
name: unknown-top-level
speed_limit: 2
steps:
  - name: hold
    wait: {duration_s: 1}
