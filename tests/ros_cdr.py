"""The ROS 2 messages of `quadboat::ros::msgs` as the Python `rosbags` package (an
implementation independent of the Rust codecs, with the ROS 2 Jazzy type definitions) hashes,
serialises and deserialises them. Every message value is printed as JSON in its ROS field
structure (nested objects, arrays as lists, `uint8[]` as lists of integers).

Usage:
  ros_cdr.py hashes        prints {distribution: {type name: "RIHS01_<hex>"}} for the ten types
  ros_cdr.py fixtures DIR  writes DIR/<pkg>__msg__<Type>.cdr for each type, serialised by
                           rosbags from the values below, and DIR/values.json of those values
  ros_cdr.py decode DIR    prints {type name: value} for each DIR/<pkg>__msg__<Type>.cdr
                           present, deserialised by rosbags

The fixture values are chosen to exercise the layout: strings whose length with the NUL is
not a multiple of 4 (so the next field is padded), several joint names, non-zero covariances,
an empty sequence. Every float is a short decimal or a dyadic fraction, which any JSON parser
reads back to the same double.
"""

import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
from rosbags.typesys import Stores, get_typestore

TYPES = [
    "sensor_msgs/msg/Image",
    "sensor_msgs/msg/CompressedImage",
    "sensor_msgs/msg/CameraInfo",
    "geometry_msgs/msg/PoseStamped",
    "nav_msgs/msg/Odometry",
    "sensor_msgs/msg/JointState",
    "std_msgs/msg/Bool",
    "std_msgs/msg/Float64MultiArray",
    "std_msgs/msg/String",
    "rosgraph_msgs/msg/Clock",
]

STORE = get_typestore(Stores.ROS2_JAZZY)


def t(name):
    return STORE.types[name]


def file_name(name):
    return name.replace("/", "__") + ".cdr"


def plain(value):
    """A message value as JSON-ready Python: dataclasses to dicts (without `__msgtype__`),
    numpy arrays to lists."""
    if dataclasses.is_dataclass(value):
        return {
            f.name: plain(getattr(value, f.name))
            for f in dataclasses.fields(value)
            if not f.name.startswith("__")
        }
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def header(sec, nanosec, frame_id):
    return t("std_msgs/msg/Header")(
        stamp=t("builtin_interfaces/msg/Time")(sec=sec, nanosec=nanosec), frame_id=frame_id
    )


def pose(position, xyzw):
    return t("geometry_msgs/msg/Pose")(
        position=t("geometry_msgs/msg/Point")(x=position[0], y=position[1], z=position[2]),
        orientation=t("geometry_msgs/msg/Quaternion")(
            x=xyzw[0], y=xyzw[1], z=xyzw[2], w=xyzw[3]
        ),
    )


def vector3(v):
    return t("geometry_msgs/msg/Vector3")(x=v[0], y=v[1], z=v[2])


def fixtures():
    """The fixture message of every type."""
    f64 = lambda xs: np.array(xs, dtype=np.float64)  # noqa: E731
    fx, fy, cx, cy = 525.5, 524.25, 319.75, 239.5
    roi = t("sensor_msgs/msg/RegionOfInterest")(
        x_offset=0, y_offset=0, height=0, width=0, do_rectify=False
    )
    dim = t("std_msgs/msg/MultiArrayDimension")(label="thrusters", size=4, stride=4)
    return {
        # 5 x 3 mono8, frame id of 9 bytes (10 with the NUL: 2 bytes of padding follow).
        "sensor_msgs/msg/Image": t("sensor_msgs/msg/Image")(
            header=header(1_700_000_123, 456_789_012, "cam_front"),
            height=3,
            width=5,
            encoding="mono8",
            is_bigendian=0,
            step=5,
            data=np.array([(17 * i + 3) % 256 for i in range(15)], dtype=np.uint8),
        ),
        "sensor_msgs/msg/CompressedImage": t("sensor_msgs/msg/CompressedImage")(
            header=header(42, 7, "cam"),
            format="jpeg",
            data=np.array([0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x10, 0x4A], dtype=np.uint8),
        ),
        # A pinhole camera with plumb_bob distortion, as a calibration gives it.
        "sensor_msgs/msg/CameraInfo": t("sensor_msgs/msg/CameraInfo")(
            header=header(1_700_000_000, 1, "camera_optical"),
            height=480,
            width=640,
            distortion_model="plumb_bob",
            d=f64([-0.28, 0.07, 0.001, -0.0005, 0.0125]),
            k=f64([fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]),
            r=f64([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]),
            p=f64([fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]),
            binning_x=0,
            binning_y=0,
            roi=roi,
        ),
        "geometry_msgs/msg/PoseStamped": t("geometry_msgs/msg/PoseStamped")(
            header=header(3, 999_999_999, "map"),
            pose=pose([1.5, -2.25, 0.125], [0.0, 0.6, 0.0, 0.8]),
        ),
        "nav_msgs/msg/Odometry": t("nav_msgs/msg/Odometry")(
            header=header(1_700_000_456, 250_000_000, "odom"),
            child_frame_id="base_link",
            pose=t("geometry_msgs/msg/PoseWithCovariance")(
                pose=pose([10.5, -3.75, 0.0], [0.0, 0.0, 0.28, 0.96]),
                covariance=f64([(i * 7 % 36 - 18) / 16.0 for i in range(36)]),
            ),
            twist=t("geometry_msgs/msg/TwistWithCovariance")(
                twist=t("geometry_msgs/msg/Twist")(
                    linear=vector3([0.75, -0.125, 0.0]), angular=vector3([0.0, 0.0, -0.3])
                ),
                covariance=f64([(i * 5 % 36) / 64.0 + 0.5 for i in range(36)]),
            ),
        ),
        # Names of 8, 15 and 2 bytes; no efforts.
        "sensor_msgs/msg/JointState": t("sensor_msgs/msg/JointState")(
            header=header(12, 345, "body"),
            name=["leg1_hip", "leg2_knee_joint", "j3"],
            position=f64([0.1, -1.5, 3.141592653589793]),
            velocity=f64([0.25, 0.0, -0.5]),
            effort=f64([]),
        ),
        "std_msgs/msg/Bool": t("std_msgs/msg/Bool")(data=True),
        "std_msgs/msg/Float64MultiArray": t("std_msgs/msg/Float64MultiArray")(
            layout=t("std_msgs/msg/MultiArrayLayout")(dim=[dim], data_offset=0),
            data=f64([0.5, -1.25, 2.0, 100.0]),
        ),
        "std_msgs/msg/String": t("std_msgs/msg/String")(data="mission: pickup \u2713"),
        "rosgraph_msgs/msg/Clock": t("rosgraph_msgs/msg/Clock")(
            clock=t("builtin_interfaces/msg/Time")(sec=1_700_000_789, nanosec=999_999_999)
        ),
    }


def main(argv):
    if argv[:1] == ["hashes"]:
        # By distribution: Jazzy, Kilted and Lyrical, the releases rmw_zenoh's format covers.
        stores = {s: get_typestore(getattr(Stores, s)) for s in ("ROS2_JAZZY", "ROS2_KILTED", "ROS2_LYRICAL")}
        print(json.dumps({s: {name: ts.hash_rihs01(name) for name in TYPES} for s, ts in stores.items()}))
    elif argv[:1] == ["fixtures"] and len(argv) == 2:
        folder = Path(argv[1])
        folder.mkdir(parents=True, exist_ok=True)
        messages = fixtures()
        assert sorted(messages) == sorted(TYPES)
        for name, msg in messages.items():
            (folder / file_name(name)).write_bytes(bytes(STORE.serialize_cdr(msg, name)))
        values = {name: plain(msg) for name, msg in messages.items()}
        (folder / "values.json").write_text(json.dumps(values, indent=1))
    elif argv[:1] == ["decode"] and len(argv) == 2:
        folder = Path(argv[1])
        out = {}
        for name in TYPES:
            path = folder / file_name(name)
            if path.exists():
                out[name] = plain(STORE.deserialize_cdr(path.read_bytes(), name))
        print(json.dumps(out))
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])
