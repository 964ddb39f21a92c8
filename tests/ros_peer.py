"""A ROS 2 node written against eclipse-zenoh and rosbags alone: an independent peer for the
engine's ROS 2 plant.

It is the Zenoh router (as rmw_zenohd would be) and plays a boat: it publishes a real camera
image with its calibration, a pose fix, joint readings and the payload switch, every message
CDR-encoded by rosbags on the key rmw_zenoh would use and with rmw_zenoh's attachment; it
declares its node and publisher tokens; and it records the engine's tokens, thruster and
joint rate commands and mission events (decoded by rosbags) until the mission ends.

Usage: ros_peer.py PORT IMAGE.png OUT.json [--seconds N]
Prints "ready" once serving; writes OUT.json when done.
"""

import json
import struct
import sys
import threading
import time

import numpy as np
import xxhash
import zenoh
from PIL import Image
from rosbags.typesys import Stores, get_typestore

TS = get_typestore(Stores.ROS2_JAZZY)
T = TS.types
DOMAIN = 0
NS = "quadboat"
JOINTS = [f"leg{leg}_{j}" for leg in range(1, 5) for j in ("hee", "hfe", "kfe", "aee")]
# The ViSP RealSense image's camera (testdata README).
FX, FY, CX, CY = 615.1674805, 615.1675415, 312.1889954, 243.4373779
POSE = (0.25, -0.5, 0.3)  # x, y, yaw the boat reports


def dds(name):
    pkg, kind, base = name.split("/")
    return f"{pkg}::{kind}::dds_::{base}_"


def key(topic, name):
    return f"{DOMAIN}/{topic.strip('/')}/{dds(name)}/{TS.hash_rihs01(name)}"


def stamp(ns):
    return T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)


def header(ns, frame):
    return T["std_msgs/msg/Header"](stamp=stamp(ns), frame_id=frame)


class Pub:
    """A publisher with rmw_zenoh's token, GID and attachment."""

    def __init__(self, session, zid, eid, topic, name):
        self.name = name
        self.token_key = (
            f"@ros2_lv/{DOMAIN}/{zid}/0/{eid}/MP/%/%{NS}/boat/{topic.replace('/', '%')}/"
            f"{dds(name)}/{TS.hash_rihs01(name)}/2::,5:,:,:,,"
        )
        self.token = session.liveliness().declare_token(self.token_key)
        self.gid = xxhash.xxh3_128_intdigest(self.token_key.encode()).to_bytes(16, "little")
        self.pub = session.declare_publisher(key(topic, name))
        self.seq = 0

    def put(self, msg):
        self.seq += 1
        att = struct.pack("<qqB", self.seq, time.time_ns(), 16) + self.gid
        self.pub.put(bytes(TS.serialize_cdr(msg, self.name)), attachment=att)


def main():
    port, image_path, out_path = sys.argv[1], sys.argv[2], sys.argv[3]
    seconds = float(sys.argv[5]) if len(sys.argv) > 5 and sys.argv[4] == "--seconds" else 30.0
    conf = zenoh.Config()
    conf.insert_json5("mode", '"router"')
    conf.insert_json5("listen/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
    conf.insert_json5("connect/endpoints", "[]")
    conf.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(conf)
    zid = str(session.zid())
    node_token = session.liveliness().declare_token(f"@ros2_lv/{DOMAIN}/{zid}/0/0/NN/%/%{NS}/boat")

    lock = threading.Lock()
    got = {"tokens": [], "thrusters": [], "joint_rates": [], "events": [], "attachments": {}}
    done = threading.Event()

    def on_token(sample):
        if sample.kind == zenoh.SampleKind.PUT:
            with lock:
                got["tokens"].append(str(sample.key_expr))

    def keep_attachment(topic, sample):
        att = sample.attachment.to_bytes() if sample.attachment is not None else b""
        with lock:
            got["attachments"].setdefault(topic, []).append(att.hex())

    def on_thrusters(sample):
        m = TS.deserialize_cdr(sample.payload.to_bytes(), "std_msgs/msg/Float64MultiArray")
        keep_attachment("thrusters", sample)
        with lock:
            got["thrusters"].append([float(v) for v in m.data])

    def on_rates(sample):
        m = TS.deserialize_cdr(sample.payload.to_bytes(), "sensor_msgs/msg/JointState")
        keep_attachment("joint_rates", sample)
        with lock:
            got["joint_rates"].append({
                "stamp_ns": m.header.stamp.sec * 10**9 + m.header.stamp.nanosec,
                "name": list(m.name),
                "velocity": [float(v) for v in m.velocity],
            })

    def on_state(sample):
        m = TS.deserialize_cdr(sample.payload.to_bytes(), "std_msgs/msg/String")
        event = json.loads(m.data)
        with lock:
            got["events"].append(event)
        if event.get("kind") == "mission_end":
            done.set()

    subs = [
        session.liveliness().declare_subscriber("@ros2_lv/**", on_token, history=True),
        session.declare_subscriber(key(f"/{NS}/thrusters/command", "std_msgs/msg/Float64MultiArray"), on_thrusters),
        session.declare_subscriber(key(f"/{NS}/joints/rate_command", "sensor_msgs/msg/JointState"), on_rates),
        session.declare_subscriber(key(f"/{NS}/mission/state", "std_msgs/msg/String"), on_state),
    ]
    pubs = {
        "image": Pub(session, zid, 1, f"/{NS}/camera/image_raw", "sensor_msgs/msg/Image"),
        "info": Pub(session, zid, 2, f"/{NS}/camera/camera_info", "sensor_msgs/msg/CameraInfo"),
        "pose": Pub(session, zid, 3, f"/{NS}/pose", "geometry_msgs/msg/PoseStamped"),
        "joints": Pub(session, zid, 4, f"/{NS}/joint_states", "sensor_msgs/msg/JointState"),
        "payload": Pub(session, zid, 5, f"/{NS}/payload/held", "std_msgs/msg/Bool"),
    }
    pixels = np.asarray(Image.open(image_path).convert("L"), dtype=np.uint8)
    height, width = pixels.shape
    print("ready", flush=True)

    x, y, yaw = POSE
    start = time.monotonic()
    tick = 0
    while not done.is_set() and time.monotonic() - start < seconds:
        now = time.time_ns()
        pubs["pose"].put(T["geometry_msgs/msg/PoseStamped"](
            header=header(now, "map"),
            pose=T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=np.sin(yaw / 2), w=np.cos(yaw / 2)),
            ),
        ))
        pubs["joints"].put(T["sensor_msgs/msg/JointState"](
            header=header(now, "base_link"),
            name=JOINTS,
            position=np.zeros(16, dtype=np.float64),
            velocity=np.zeros(0, dtype=np.float64),
            effort=np.zeros(0, dtype=np.float64),
        ))
        pubs["payload"].put(T["std_msgs/msg/Bool"](data=False))
        if tick % 3 == 0:
            pubs["info"].put(T["sensor_msgs/msg/CameraInfo"](
                header=header(now, "camera_optical_frame"), height=height, width=width,
                distortion_model="plumb_bob", d=np.zeros(5, dtype=np.float64),
                k=np.array([FX, 0, CX, 0, FY, CY, 0, 0, 1], dtype=np.float64),
                r=np.eye(3).flatten(),
                p=np.array([FX, 0, CX, 0, 0, FY, CY, 0, 0, 0, 1, 0], dtype=np.float64),
                binning_x=0, binning_y=0,
                roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False),
            ))
            pubs["image"].put(T["sensor_msgs/msg/Image"](
                header=header(now, "camera_optical_frame"), height=height, width=width,
                encoding="mono8", is_bigendian=0, step=width, data=pixels.flatten(),
            ))
        tick += 1
        time.sleep(0.02)

    with lock:
        # Whose GID each topic's samples carry: the token whose XXH3-128 (low half first,
        # little endian) it is, by this package's own hash.
        by_gid = {
            xxhash.xxh3_128_intdigest(t.encode()).to_bytes(16, "little").hex(): t for t in got["tokens"]
        }
        got["gid_owner"] = {
            topic: sorted({by_gid.get(a[34:]) or "none" for a in atts})
            for topic, atts in got["attachments"].items()
        }
        got["own_tokens"] = {n: p.token_key for n, p in pubs.items()}
        got["pose"] = POSE
        got["ended_by_mission"] = done.is_set()
        with open(out_path, "w") as f:
            json.dump(got, f)
    del subs, node_token
    session.close()


if __name__ == "__main__":
    main()
