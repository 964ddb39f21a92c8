what: >-
  a campaign named with an absolute path wrote outside runs/
class: paths
args: [eval, campaign.yaml, --quiet]
exit: 2
stderr: ["campaign.yaml:1:1", "a plain name"]
absent: [runs]
