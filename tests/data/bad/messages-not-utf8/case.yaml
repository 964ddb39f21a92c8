what: >-
  a mission that is not UTF-8 was refused with no line or column
class: messages
args: [check, mission.yaml]
exit: 2
stderr: ["mission.yaml:2:10", "byte 0xE9 is not UTF-8 text"]
