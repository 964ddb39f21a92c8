# expect: steps[1] @ 6
name: no-action-key
steps:
  - name: hold
    wait: {duration_s: 1}
  - name: nothing
    timeout_s: 5
