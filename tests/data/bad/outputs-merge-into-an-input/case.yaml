what: >-
  `eval merge --out s0` rewrote the input shard s0 with the merge
class: outputs
before:
  - [eval, campaign.yaml, --shard, 0/3, --out, s0, --quiet]
  - [eval, campaign.yaml, --shard, 1/3, --out, s1, --quiet]
  - [eval, campaign.yaml, --shard, 2/3, --out, s2, --quiet]
args: [eval, merge, s0, s1, s2, --out, s0]
exit: 2
stderr: ["is one of the outputs being merged", "merge into a new --out"]
files:
  s0/meta.json: ["\"index\": 0"]
