what: >-
  a sensor.yaml with its principal point at 1e9 px was accepted, and replay reported a translation error of 869 km
class: non-finite
args: [replay, ds, --out, out, --quiet]
exit: 2
stderr: ["sensor.yaml", "cx", "[0, 64]"]
