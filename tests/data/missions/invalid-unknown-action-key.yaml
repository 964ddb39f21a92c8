# expect: fly @ 5
name: unknown-action-key
steps:
  - name: up
    fly:
      altitude_m: 3
