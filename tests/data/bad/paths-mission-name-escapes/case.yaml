what: >-
  a mission named `../escaped` wrote its report outside runs/
class: paths
args: [run, mission.yaml, --quiet]
exit: 2
stderr: ["mission.yaml:1:1", "`name` = \"../escaped\"", "a plain name"]
absent: [runs, ../escaped]
