what: >-
  `--jobs 100000` hung
class: limits
args: [eval, campaign.yaml, --jobs, "100000", --out, out, --quiet]
exit: 2
stderr: ["--jobs", "worker threads"]
absent: [out]
