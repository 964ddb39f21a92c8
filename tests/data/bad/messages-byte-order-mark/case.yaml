what: >-
  a mission saved with a UTF-8 byte-order mark was refused with "missing field `steps`"
class: messages
args: [check, mission.yaml]
exit: 0
stdout: ["mission.yaml: ok"]
files:
  mission.yaml: ["wait-a-little"]
