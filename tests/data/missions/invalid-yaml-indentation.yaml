# expect: did not find expected key @ 7
name: yaml-indentation
steps:
  - name: hold
    wait:
      duration_s: 1
     timeout_s: 5
