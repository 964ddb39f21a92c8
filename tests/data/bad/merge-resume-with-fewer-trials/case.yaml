what: >-
  `--resume` with another `--trials` silently rewrote meta.json
class: merge
before:
  - [eval, campaign.yaml, --out, out, --quiet]
args: [eval, campaign.yaml, --resume, --trials, "2", --out, out, --quiet]
exit: 2
stderr: ["holds 3 trials per point", "resume with --trials 3 or more"]
files:
  out/meta.json: ["\"trials\": 3"]
