# expect: steps[1].name @ 6
name: duplicate-step-name
steps:
  - name: hold
    wait: {duration_s: 1}
  - name: hold
    wait: {duration_s: 2}
