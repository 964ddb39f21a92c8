what: >-
  a waypoint at x = 1e300 m passed `check` and `run` reported success after 3.5 s
class: non-finite
args: [check, mission.yaml]
exit: 2
stderr: ["mission.yaml:", "points_m[1][0]` = 1e300", "a length within 100 km"]
