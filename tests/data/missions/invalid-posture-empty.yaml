# expect: neither mode nor constraints @ 5
name: posture-empty
steps:
  - name: reshape
    posture:
      tolerance_deg: 2
