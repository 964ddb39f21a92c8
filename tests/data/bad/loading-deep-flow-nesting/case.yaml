what: >-
  deeply nested flow YAML took time growing with the square of the depth (100,000 levels: 305 s)
class: loading
args: [check, mission.yaml]
exit: 2
stderr: ["mission.yaml:3:72", "nest more than 64 deep"]
