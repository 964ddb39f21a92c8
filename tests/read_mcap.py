"""Reads a run.mcap with the Python `mcap` reader (independent of the Rust writer) and prints
what the tests compare as one JSON object: per topic its schema name and encodings and the
messages counted, whether the file's messages are in non-decreasing log time with the
publish time equal, and the decoded values the tests check against telemetry.csv.

Usage: read_mcap.py RUN.MCAP
"""

import base64
import json
import math
import sys

from mcap.reader import make_reader


def yaw(q):
    """Rotation about z of a quaternion that turns only about z, rad."""
    return 2.0 * math.atan2(q["z"], q["w"])


def stamp_ns(t):
    return t["sec"] * 1_000_000_000 + t["nsec"]


def main(path):
    out = {
        "channels": {},
        "in_order": True,
        "poses": [],
        "tf_body": [],
        "tf_children": [],
        "images": [],
        "annotations": [],
        "scene_ids": [],
        "commands_u_mps": [],
        "errors_x_m": [],
    }
    children = set()
    last = -1
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            entry = out["channels"].setdefault(
                channel.topic,
                {
                    "schema": schema.name,
                    "schema_encoding": schema.encoding,
                    "message_encoding": channel.message_encoding,
                    "count": 0,
                },
            )
            entry["count"] += 1
            t = message.log_time
            if t < last or message.publish_time != t:
                out["in_order"] = False
            last = t
            m = json.loads(message.data)
            topic = channel.topic
            if topic == "/body/pose":
                p = m["pose"]
                out["poses"].append(
                    [t, p["position"]["x"], p["position"]["y"], yaw(p["orientation"])]
                )
            elif topic == "/tf":
                for tf in m["transforms"]:
                    children.add(tf["child_frame_id"])
                    if tf["parent_frame_id"] == "world" and tf["child_frame_id"] == "base_link":
                        tr = tf["translation"]
                        out["tf_body"].append([t, tr["x"], tr["y"], yaw(tf["rotation"])])
            elif topic == "/camera/image/compressed":
                data = base64.b64decode(m["data"])
                jpeg = data[:2] == b"\xff\xd8" and m["format"] == "jpeg"
                out["images"].append([t, stamp_ns(m["timestamp"]), jpeg])
            elif topic == "/camera/annotations":
                points = m["points"][0]
                out["annotations"].append(
                    [t, stamp_ns(points["timestamp"]), len(points["points"])]
                )
            elif topic == "/scene":
                out["scene_ids"] += [e["id"] for e in m["entities"]]
            elif topic == "/commands":
                out["commands_u_mps"].append(m["velocity_command"]["u_mps"])
            elif topic == "/errors":
                e = m["error_body"]
                out["errors_x_m"].append(None if e is None else e["x_m"])
    out["tf_children"] = sorted(children)
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1])
