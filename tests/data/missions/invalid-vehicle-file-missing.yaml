# expect: no-such-vehicle.yaml @ 3
name: vehicle-file-missing
vehicle_file: no-such-vehicle.yaml
steps:
  - name: hold
    wait: {duration_s: 1}
