what: >-
  `run` of a mission whose target sits at [.nan, 3] simulated it; it is refused before any output
class: non-finite
args: [run, mission.yaml, --out, out, --quiet]
exit: 2
stderr: ["mission.yaml:", "world.targets[0].position_m[0]", "a finite number"]
absent: [out]
