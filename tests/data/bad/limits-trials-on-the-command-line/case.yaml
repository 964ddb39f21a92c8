what: >-
  `--trials 1000000000` skipped the file's check and took 13.7 GB before any trial
class: limits
args: [eval, campaign.yaml, --trials, "1000000000", --out, out, --quiet]
exit: 2
stderr: ["--trials", "1 to 10000000"]
absent: [out]
