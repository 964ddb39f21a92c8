what: >-
  a vehicle with zero yaw inertia was accepted and diverged in `run`
class: non-finite
args: [vehicle, --vehicle, vehicle.yaml]
exit: 2
stderr: ["vehicle.yaml:2:3", "`hydro.yaw_inertia_kgm2` = 0", "[0.01, 1000]"]
