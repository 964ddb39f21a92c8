what: >-
  a folder without data.csv listed frames in name order and skipped most as unsorted; it is read in time-stamp order
class: frames
args: [replay, ds, --out, out, --quiet]
exit: 0
files:
  out/summary.json: ["\"frames_read\": 3", "\"total\": 0"]
