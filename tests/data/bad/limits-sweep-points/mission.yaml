name: wait-a-little
start: {position_m: [3.0, 3.0]}
steps:
  - name: hold
    wait: {duration_s: 0.2}
