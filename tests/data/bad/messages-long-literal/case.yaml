what: >-
  a 10 MB literal in a number's place was echoed whole in the error
class: messages
args: [check, mission.yaml]
exit: 2
stderr: ["mission.yaml:", "more characters)"]
