sensor_type: camera
comment: synthetic camera of mission indoor-approach
T_BS:
  cols: 4
  rows: 4
  data:
  - -2.220446049250313e-16
  - -1.0
  - 0.0
  - 0.42
  - -1.0
  - 2.220446049250313e-16
  - 0.0
  - 0.0
  - -0.0
  - 0.0
  - -1.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 1.0
rate_hz: 7.5
resolution:
- 64
- 48
camera_model: pinhole
intrinsics:
- 50.0
- 50.0
- 1000000000.0
- 23.5
distortion_model: radial-tangential
distortion_coefficients:
- 0.0
- 0.0
- 0.0
- 0.0
