# expect: bad-vehicle.yaml:3:3 @ 4
name: vehicle-file-invalid
seed: 2
vehicle_file: bad-vehicle.yaml
steps:
  - name: hold
    wait: {duration_s: 1}
