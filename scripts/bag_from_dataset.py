#!/usr/bin/env python3
"""Writes the frames of a dataset folder (EuRoC layout, PNG frames) as a ROS 2 bag in MCAP,
with the independent `mcap-ros2-support` writer, for the replay tests.

Topics (all stamped with the frame's time stamp):
  /cam0/image_raw             sensor_msgs/msg/Image mono8
  /cam0/image_bgr8            sensor_msgs/msg/Image bgr8 (grey g as (g, g, g))
  /cam0/image_mono16          sensor_msgs/msg/Image mono16 little endian (g * 256 + 0x7f)
  /cam0/image_raw/compressed  sensor_msgs/msg/CompressedImage png (the file's bytes)
  /cam0/camera_info           sensor_msgs/msg/CameraInfo from cam0/sensor.yaml

Usage: bag_from_dataset.py DATASET_DIR OUT.mcap
Also writes OUT.yaml, the sidecar with the dataset's tags and T_BS.
"""

import sys
from pathlib import Path

import yaml
from mcap.writer import CompressionType
from mcap_ros2.writer import Writer
from PIL import Image

SEP = "=" * 80 + "\n"
HEADER = (
    SEP
    + "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
    + SEP
    + "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
)
IMAGE = (
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\n"
    "uint8 is_bigendian\nuint32 step\nuint8[] data\n" + HEADER
)
COMPRESSED = "std_msgs/Header header\nstring format\nuint8[] data\n" + HEADER
CAMERA_INFO = (
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n"
    "float64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\n"
    "uint32 binning_y\nRegionOfInterest roi\n"
    + SEP
    + "MSG: sensor_msgs/RegionOfInterest\nuint32 x_offset\nuint32 y_offset\n"
    "uint32 height\nuint32 width\nbool do_rectify\n" + HEADER
)


def header(t_ns):
    return {
        "stamp": {"sec": t_ns // 1_000_000_000, "nanosec": t_ns % 1_000_000_000},
        "frame_id": "cam0",
    }


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    root, out = Path(sys.argv[1]), Path(sys.argv[2])
    sensor = yaml.safe_load((root / "cam0/sensor.yaml").read_text())
    spec = yaml.safe_load((root / "dataset.yaml").read_text())
    rows = []
    for line in (root / "cam0/data.csv").read_text().splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            t, name = [p.strip() for p in line.split(",")]
            rows.append((int(t), root / "cam0/data" / name))
    fu, fv, cu, cv = sensor["intrinsics"]
    w, h = sensor["resolution"]
    d = list(sensor["distortion_coefficients"]) + [0.0] * (5 - len(sensor["distortion_coefficients"]))
    with open(out, "wb") as f:
        writer = Writer(f, compression=CompressionType.LZ4)
        s_image = writer.register_msgdef("sensor_msgs/msg/Image", IMAGE)
        s_comp = writer.register_msgdef("sensor_msgs/msg/CompressedImage", COMPRESSED)
        s_info = writer.register_msgdef("sensor_msgs/msg/CameraInfo", CAMERA_INFO)
        for t, path in rows:
            img = Image.open(path)
            if img.mode != "L":
                sys.exit(f"{path}: expected an 8-bit grey PNG, got mode {img.mode}")
            grey = img.tobytes()
            writer.write_message(
                "/cam0/camera_info",
                s_info,
                {
                    "header": header(t),
                    "height": h,
                    "width": w,
                    "distortion_model": "plumb_bob",
                    "d": d,
                    "k": [fu, 0.0, cu, 0.0, fv, cv, 0.0, 0.0, 1.0],
                    "r": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                    "p": [fu, 0.0, cu, 0.0, 0.0, fv, cv, 0.0, 0.0, 0.0, 1.0, 0.0],
                    "binning_x": 0,
                    "binning_y": 0,
                    "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": False},
                },
                log_time=t,
                publish_time=t,
            )
            for topic, enc, step, data in [
                ("/cam0/image_raw", "mono8", w, grey),
                ("/cam0/image_bgr8", "bgr8", 3 * w, bytes(b for g in grey for b in (g, g, g))),
                ("/cam0/image_mono16", "mono16", 2 * w, bytes(b for g in grey for b in (0x7F, g))),
            ]:
                writer.write_message(
                    topic,
                    s_image,
                    {
                        "header": header(t),
                        "height": h,
                        "width": w,
                        "encoding": enc,
                        "is_bigendian": 0,
                        "step": step,
                        "data": data,
                    },
                    log_time=t,
                    publish_time=t,
                )
            writer.write_message(
                "/cam0/image_raw/compressed",
                s_comp,
                {"header": header(t), "format": "png", "data": path.read_bytes()},
                log_time=t,
                publish_time=t,
            )
        writer.finish()
    sidecar = {
        "name": spec.get("name", ""),
        "tag_family": spec["tag_family"],
        "tags": spec["tags"],
        "sensor": sensor,
    }
    out.with_suffix(".yaml").write_text(yaml.safe_dump(sidecar))


if __name__ == "__main__":
    main()
