what: >-
  `detect --tag-size 1e300` printed a NaN pose
class: limits
args: [detect, frame.png, --camera, sensor.yaml, --tag-size, "1e300"]
exit: 2
stderr: ["`--tag-size` = 1e300", "[0.005, 5]"]
