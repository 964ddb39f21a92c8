name: outside
start: {position_m: [-100, 1.5]}
steps:
  - name: hold
    wait: {duration_s: 0.2}
