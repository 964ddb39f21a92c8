what: >-
  a leg angle theta3_rad of 100 was blamed on theta5_rad
class: messages
args: [vehicle, --vehicle, vehicle.yaml]
exit: 2
stderr: ["vehicle.yaml:2:3: `leg.theta3_rad` = 100"]
