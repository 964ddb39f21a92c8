what: >-
  a start 100 m outside the pool passed `check`; `run` then failed at once with exit 1
class: non-finite
args: [check, mission.yaml]
exit: 2
stderr: ["mission.yaml:2:", "`start.position_m` = [-100, 1.5]", "a point inside the pool"]
