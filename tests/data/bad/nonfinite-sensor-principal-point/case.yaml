what: >-
  a sensor.yaml with its principal point at 1e9 px was accepted, and replay reported a translation error of 869 km
class: non-finite
args: [replay, ds, --out, out, --quiet]
exit: 2
stderr: ["ds/cam0/sensor.yaml:28:1: field `intrinsics`", "`cx` = 1000000000", "[0, 64]"]
