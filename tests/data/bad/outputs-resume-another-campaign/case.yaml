what: >-
  a second campaign resumed into another's folder mixed their records and reported a wrong result
class: outputs
before:
  - [eval, campaign.yaml, --out, out, --quiet]
args: [eval, other.yaml, --resume, --out, out, --quiet]
exit: 2
stderr: ["out: holds campaign `tiny`", "not `other`", "run into a fresh --out"]
