what: >-
  two sweeps of 101 values each make 10,201 points, over the 10,000 a campaign may have
class: limits
args: [eval, campaign.yaml, --out, out, --quiet]
exit: 2
stderr: ["campaign.yaml:", "10201 points", "at most 10000 sweep points"]
absent: [out]
