what: >-
  a small PNG whose header claims 20000 x 20000 px was decoded whole (1.5 GB) before it was refused; it is skipped from its header
class: limits
args: [replay, ds, --out, out, --quiet]
exit: 0
stderr: ["233333333.png: too_large"]
files:
  out/summary.json: ["\"frames_read\": 2", "\"too_large\": 1", "20000 x 20000 px"]
