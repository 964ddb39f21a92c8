sensor:
  T_BS:
    cols: 4
    data:
    - -3.3306690738754696e-16
    - -0.9999999999999998
    - -2.321641838332974e-16
    - 0.42
    - -0.9999999999999998
    - 3.3306690738754696e-16
    - -2.887148852515988e-17
    - 0.0
    - 2.887148852515993e-17
    - 2.321641838332974e-16
    - -0.9999999999999999
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    - 1.0
    rows: 4
  camera_model: pinhole
  comment: video
  distortion_coefficients:
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  distortion_model: radial-tangential
  intrinsics:
  - 50.0
  - 50.0
  - 31.5
  - 23.5
  rate_hz: 7.5
  resolution:
  - 64
  - 48
  sensor_type: camera
start_time_ns: 1000000000
tag_family: tag36h11
tags:
- id: 0
  size_m: 0.12
