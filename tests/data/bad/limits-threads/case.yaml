what: >-
  `replay --threads 1000` on an 18-frame bag took 22 GB
class: limits
args: [replay, ds, --threads, "1000", --out, out, --quiet]
exit: 2
stderr: ["--threads", "worker threads"]
absent: [out]
