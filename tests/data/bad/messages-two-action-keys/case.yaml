what: >-
  a step with two action keys listed six of the ten valid keys
class: messages
args: [check, mission.yaml]
exit: 2
stderr: ["mission.yaml:4:5", "found approach and wait", "\"approach\", \"track\", \"posture\", \"leg_track\", \"teleop\", \"wait\", \"settle\", \"search\", \"pickup\", \"transport\""]
