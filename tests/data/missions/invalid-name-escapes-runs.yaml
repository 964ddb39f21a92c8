# expect: a plain name for the output folder @ 2
name: ../../outside
steps:
  - name: hold
    wait: {duration_s: 1}
