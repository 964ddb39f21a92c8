what: >-
  with frames 0 and 4 corrupt, the skips were put at frames 3 and 11 (the first frame read was taken for frame 0)
class: frames
args: [replay, ramp.avi, --out, out, --quiet]
exit: 0
stderr: ["video frame 0: corrupt_image", "video frame 4: corrupt_image"]
files:
  out/summary.json: ["\"frames_read\": 10", "\"corrupt_image\": 2", "\"timestamp_ns\": 1533333333"]
