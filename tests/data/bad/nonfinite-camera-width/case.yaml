what: >-
  a camera 100,000 px wide passed `check`; `run` then failed without a line or column
class: non-finite
args: [check, mission.yaml]
exit: 2
stderr: ["mission.yaml:", "`camera.width_px` = 100000", "[64, 4096]"]
