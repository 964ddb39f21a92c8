what: >-
  an approach to a point at [.nan, .inf] passed `check`, and `run` reported success after 0 s
class: non-finite
args: [check, mission.yaml]
exit: 2
stderr: ["mission.yaml:6:", "`steps[0].approach.point_m[0]` = NaN", "a finite number"]
