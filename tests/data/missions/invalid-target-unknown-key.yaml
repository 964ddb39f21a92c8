# expect: unknown field `mass` @ 6
name: target-unknown-key
world:
  targets:
    - name: dummy
      mass: 3.0
      diameter_m: 0.3
      position_m: [4.0, 3.0]
steps:
  - name: hold
    wait: {duration_s: 1}
