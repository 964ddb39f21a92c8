what: >-
  `run` simulated the whole mission before finding that --out is a file
class: paths
args: [run, mission.yaml, --out, afile, --quiet]
exit: 2
stderr: ["--out afile: it is a file, not a folder"]
files:
  afile: ["untouched"]
