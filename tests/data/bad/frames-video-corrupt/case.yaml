what: >-
  a video with a corrupted middle frame dropped it silently and stamped every later frame one period early
class: frames
args: [replay, ramp.avi, --out, out, --quiet]
exit: 0
stderr: ["video frame 4: corrupt_image"]
files:
  out/summary.json: ["\"frames_read\": 11", "\"corrupt_image\": 1", "\"timestamp_ns\": 1533333333"]
