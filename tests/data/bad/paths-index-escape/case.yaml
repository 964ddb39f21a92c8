what: >-
  a dataset index naming ../../secret.png or /etc/hostname was read; such entries are skipped, unread
class: paths
args: [replay, ds, --out, out, --quiet]
exit: 0
stderr: ["cam0/data.csv:3: bad_record", "cam0/data.csv:4: bad_record"]
files:
  out/summary.json: ["\"frames_read\": 1", "\"bad_record\": 2", "leaves cam0/data/"]
