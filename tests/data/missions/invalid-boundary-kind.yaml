# expect: lake @ 4
name: boundary-kind
world:
  boundary: {kind: lake, size_x_m: 6.0, size_y_m: 6.0}
steps:
  - name: hold
    wait: {duration_s: 1}
