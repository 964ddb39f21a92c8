# expect: both mode and constraints @ 5
name: posture-mode-and-constraints
steps:
  - name: reshape
    posture:
      mode: underactuated
      constraints: {max_width_m: 1.0}
