# expect: duration_min @ 6
name: unknown-action-field
steps:
  - name: hold
    wait:
      duration_min: 1
