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
- 640
- 480
camera_model: pinhole
intrinsics:
- 500.0
- 500.0
- 319.5
- 239.5
distortion_model: radial-tangential
distortion_coefficients:
- 0.0
- 0.0
- 0.0
- 0.0
