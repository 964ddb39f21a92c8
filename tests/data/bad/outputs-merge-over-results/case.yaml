what: >-
  `eval merge --out res` replaced another campaign's results in res with the merge
class: outputs
before:
  - [eval, campaign.yaml, --shard, 0/3, --out, s0, --quiet]
  - [eval, campaign.yaml, --shard, 1/3, --out, s1, --quiet]
  - [eval, campaign.yaml, --shard, 2/3, --out, s2, --quiet]
  - [eval, other.yaml, --out, res, --quiet]
args: [eval, merge, s0, s1, s2, --out, res]
exit: 2
stderr: ["already holds campaign results", "merge into a new --out"]
files:
  res/meta.json: ["other"]
