what: >-
  a merge with one of three shards missing exited 0 with 2 of 3 trials
class: merge
before:
  - [eval, campaign.yaml, --shard, 0/3, --out, s0, --quiet]
  - [eval, campaign.yaml, --shard, 1/3, --out, s1, --quiet]
args: [eval, merge, s0, s1, --out, merged]
exit: 2
stderr: ["2 of the campaign's 3 trials", "shards 2/3 are not among them", "--partial"]
absent: [merged/summary.json]
