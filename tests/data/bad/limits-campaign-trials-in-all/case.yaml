what: >-
  a sweep of 100 values at 10,000,000 trials per point listed a billion trials (3.9 GB) before running one
class: limits
args: [eval, campaign.yaml, --trials, "10000000", --out, out, --quiet]
exit: 2
stderr: ["--trials", "at most 10000000 trials in all"]
absent: [out]
