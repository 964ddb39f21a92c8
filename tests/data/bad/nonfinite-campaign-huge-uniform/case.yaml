what: >-
  a draw between -1e308 and 1e308 ran every trial into divergence
class: non-finite
args: [eval, campaign.yaml, --out, out, --quiet]
exit: 2
stderr: ["campaign.yaml:", "uniform"]
absent: [out]
