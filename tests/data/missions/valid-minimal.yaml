# The least a mission needs: a name and one step.
name: minimal
steps:
  - name: hold
    wait: {duration_s: 1}
