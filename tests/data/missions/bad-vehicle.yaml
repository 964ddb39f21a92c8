# A vehicle with a zero thrust limit, named by invalid-vehicle-file-invalid.yaml.
thruster:
  max_forward_n: 0
