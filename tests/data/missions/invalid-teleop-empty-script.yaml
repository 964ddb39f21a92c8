# expect: teleop.script @ 6
name: teleop-empty-script
steps:
  - name: drive
    teleop:
      script: []
