# expect: duration_s @ 6
name: wrong-type
steps:
  - name: hold
    wait:
      duration_s: ten
