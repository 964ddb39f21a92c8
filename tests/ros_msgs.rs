//! The ROS 2 message codecs of `quadboat::ros::msgs` against the Python `rosbags` package
//! (`tests/ros_cdr.py`, in `.venv` made by `scripts/setup`; an implementation independent of
//! the Rust one, with the ROS 2 Jazzy type definitions): the RIHS01 type hashes, the Rust
//! decoders on rosbags' payloads, the Rust encoders' bytes against rosbags' bytes for the same
//! values, and rosbags reading what Rust wrote. Values travel as JSON in the ROS field
//! structure (`{"header": {"stamp": {"sec", "nanosec"}, "frame_id"}, ...}`).

use crate::support::venv_python;
use image::GrayImage;
use quadboat::perception::camera::{CameraModel, Distortion};
use quadboat::ros::msgs::*;
use serde_json::{json, Map, Value};
use std::path::Path;
use std::process::Command;

const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/ros_cdr.py");

/// What `tests/ros_cdr.py ARGS` prints, parsed.
fn python(args: &[&str]) -> Value {
    let o = Command::new(venv_python())
        .arg(SCRIPT)
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    if o.stdout.is_empty() {
        return Value::Null;
    }
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The file a payload of `t` is kept in.
fn file_name(t: &MsgType) -> String {
    format!("{}.cdr", t.name.replace('/', "__"))
}

/// rosbags' fixtures in `dir`: the payload of every type and the values they hold.
fn fixtures(dir: &Path) -> Value {
    python(&["fixtures", dir.to_str().unwrap()]);
    serde_json::from_slice(&std::fs::read(dir.join("values.json")).unwrap()).unwrap()
}

// --- JSON in the ROS field structure ---

fn stamp_json(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nanosec": ns % 1_000_000_000})
}

fn header_json(stamp_ns: u64, frame_id: &str) -> Value {
    json!({"stamp": stamp_json(stamp_ns), "frame_id": frame_id})
}

fn decoded_header_json(h: &Header) -> Value {
    header_json(h.stamp_ns.expect("a stamp after the epoch"), &h.frame_id)
}

fn pose_json(p: &Pose3) -> Value {
    let ([x, y, z], [qx, qy, qz, qw]) = (p.position, p.orientation_xyzw);
    json!({
        "position": {"x": x, "y": y, "z": z},
        "orientation": {"x": qx, "y": qy, "z": qz, "w": qw},
    })
}

fn vector3_json(v: &[f64; 3]) -> Value {
    json!({"x": v[0], "y": v[1], "z": v[2]})
}

fn u64_of(v: &Value) -> u64 {
    v.as_u64()
        .unwrap_or_else(|| panic!("not an unsigned integer: {v}"))
}

fn u32_of(v: &Value) -> u32 {
    u32::try_from(u64_of(v)).unwrap()
}

fn str_of(v: &Value) -> String {
    v.as_str()
        .unwrap_or_else(|| panic!("not a string: {v}"))
        .to_string()
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn f64_array<const N: usize>(v: &Value) -> [f64; N] {
    f64s(v).try_into().unwrap()
}

fn stamp_of(header: &Value) -> u64 {
    u64_of(&header["stamp"]["sec"]) * 1_000_000_000 + u64_of(&header["stamp"]["nanosec"])
}

fn xyz(v: &Value) -> [f64; 3] {
    ["x", "y", "z"].map(|k| v[k].as_f64().unwrap())
}

fn pose_of(v: &Value) -> Pose3 {
    Pose3 {
        position: xyz(&v["position"]),
        orientation_xyzw: ["x", "y", "z", "w"].map(|k| v["orientation"][k].as_f64().unwrap()),
    }
}

/// A message of one of the ten types, as the Rust encoders take it.
enum Msg {
    Image {
        stamp_ns: u64,
        frame_id: String,
        image: GrayImage,
    },
    Compressed {
        stamp_ns: u64,
        frame_id: String,
        format: String,
        data: Vec<u8>,
    },
    CameraInfo {
        stamp_ns: u64,
        frame_id: String,
        camera: CameraModel,
    },
    Pose {
        stamp_ns: u64,
        frame_id: String,
        pose: Pose3,
    },
    Odometry(Box<Odometry>),
    JointState(JointState),
    Bool(bool),
    MultiArray {
        label: String,
        data: Vec<f64>,
    },
    String(String),
    Clock(u64),
}

impl Msg {
    fn ty(&self) -> MsgType {
        match self {
            Msg::Image { .. } => IMAGE,
            Msg::Compressed { .. } => COMPRESSED_IMAGE,
            Msg::CameraInfo { .. } => CAMERA_INFO,
            Msg::Pose { .. } => POSE_STAMPED,
            Msg::Odometry(_) => ODOMETRY,
            Msg::JointState(_) => JOINT_STATE,
            Msg::Bool(_) => BOOL,
            Msg::MultiArray { .. } => FLOAT64_MULTI_ARRAY,
            Msg::String(_) => STRING,
            Msg::Clock(_) => CLOCK,
        }
    }

    /// The payload the Rust encoder of its type writes.
    fn encode(&self) -> Vec<u8> {
        match self {
            Msg::Image {
                stamp_ns,
                frame_id,
                image,
            } => encode_mono8(*stamp_ns, frame_id, image),
            Msg::Compressed {
                stamp_ns,
                frame_id,
                format,
                data,
            } => encode_compressed(*stamp_ns, frame_id, format, data),
            Msg::CameraInfo {
                stamp_ns,
                frame_id,
                camera,
            } => encode_camera_info(*stamp_ns, frame_id, camera),
            Msg::Pose {
                stamp_ns,
                frame_id,
                pose,
            } => encode_pose_stamped(*stamp_ns, frame_id, pose),
            Msg::Odometry(m) => encode_odometry(m),
            Msg::JointState(m) => encode_joint_state(m),
            Msg::Bool(v) => encode_bool(*v),
            Msg::MultiArray { label, data } => encode_f64_multi_array(label, data),
            Msg::String(v) => encode_string(v),
            Msg::Clock(t) => encode_clock(*t),
        }
    }

    /// Every field of the message the encoder writes, including those it fixes (an image's
    /// step, a camera's rectification and projection matrices, an array's layout).
    fn to_json(&self) -> Value {
        match self {
            Msg::Image {
                stamp_ns,
                frame_id,
                image,
            } => json!({
                "header": header_json(*stamp_ns, frame_id),
                "height": image.height(),
                "width": image.width(),
                "encoding": "mono8",
                "is_bigendian": 0,
                "step": image.width(),
                "data": image.as_raw(),
            }),
            Msg::Compressed {
                stamp_ns,
                frame_id,
                format,
                data,
            } => json!({
                "header": header_json(*stamp_ns, frame_id),
                "format": format,
                "data": data,
            }),
            Msg::CameraInfo {
                stamp_ns,
                frame_id,
                camera: c,
            } => json!({
                "header": header_json(*stamp_ns, frame_id),
                "height": c.height,
                "width": c.width,
                "distortion_model": "plumb_bob",
                "d": c.distortion.as_array(),
                "k": [c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0],
                "r": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                "p": [c.fx, 0.0, c.cx, 0.0, 0.0, c.fy, c.cy, 0.0, 0.0, 0.0, 1.0, 0.0],
                "binning_x": 0,
                "binning_y": 0,
                "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": false},
            }),
            Msg::Pose {
                stamp_ns,
                frame_id,
                pose,
            } => json!({"header": header_json(*stamp_ns, frame_id), "pose": pose_json(pose)}),
            Msg::Odometry(m) => odometry_json(m),
            Msg::JointState(m) => joint_state_json(m),
            Msg::Bool(v) => json!({"data": v}),
            Msg::MultiArray { label, data } => json!({
                "layout": {
                    "dim": [{"label": label, "size": data.len(), "stride": data.len()}],
                    "data_offset": 0,
                },
                "data": data,
            }),
            Msg::String(v) => json!({"data": v}),
            Msg::Clock(t) => json!({"clock": stamp_json(*t)}),
        }
    }

    /// The message of type `t` holding `v` (fields in the ROS structure); panics when the
    /// Rust encoder cannot write those values (another image encoding, a general camera).
    fn from_json(t: MsgType, v: &Value) -> Msg {
        let h = &v["header"];
        match t {
            IMAGE => {
                let (width, height) = (u32_of(&v["width"]), u32_of(&v["height"]));
                assert_eq!(v["encoding"], "mono8");
                assert_eq!(u32_of(&v["step"]), width);
                assert_eq!(v["is_bigendian"], 0);
                let data = v["data"].as_array().unwrap();
                let data = data.iter().map(|b| u8::try_from(u64_of(b)).unwrap());
                Msg::Image {
                    stamp_ns: stamp_of(h),
                    frame_id: str_of(&h["frame_id"]),
                    image: GrayImage::from_raw(width, height, data.collect()).unwrap(),
                }
            }
            COMPRESSED_IMAGE => Msg::Compressed {
                stamp_ns: stamp_of(h),
                frame_id: str_of(&h["frame_id"]),
                format: str_of(&v["format"]),
                data: v["data"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|b| u8::try_from(u64_of(b)).unwrap())
                    .collect(),
            },
            CAMERA_INFO => {
                assert_eq!(v["distortion_model"], "plumb_bob");
                let k = f64_array::<9>(&v["k"]);
                Msg::CameraInfo {
                    stamp_ns: stamp_of(h),
                    frame_id: str_of(&h["frame_id"]),
                    camera: CameraModel {
                        width: u32_of(&v["width"]),
                        height: u32_of(&v["height"]),
                        fx: k[0],
                        fy: k[4],
                        cx: k[2],
                        cy: k[5],
                        distortion: Distortion::from_coefficients(&f64s(&v["d"])).unwrap(),
                    },
                }
            }
            POSE_STAMPED => Msg::Pose {
                stamp_ns: stamp_of(h),
                frame_id: str_of(&h["frame_id"]),
                pose: pose_of(&v["pose"]),
            },
            ODOMETRY => Msg::Odometry(Box::new(Odometry {
                stamp_ns: stamp_of(h),
                frame_id: str_of(&h["frame_id"]),
                child_frame_id: str_of(&v["child_frame_id"]),
                pose: pose_of(&v["pose"]["pose"]),
                pose_covariance: f64_array(&v["pose"]["covariance"]),
                linear_mps: xyz(&v["twist"]["twist"]["linear"]),
                angular_radps: xyz(&v["twist"]["twist"]["angular"]),
                twist_covariance: f64_array(&v["twist"]["covariance"]),
            })),
            JOINT_STATE => Msg::JointState(JointState {
                stamp_ns: stamp_of(h),
                frame_id: str_of(&h["frame_id"]),
                name: v["name"].as_array().unwrap().iter().map(str_of).collect(),
                position: f64s(&v["position"]),
                velocity: f64s(&v["velocity"]),
                effort: f64s(&v["effort"]),
            }),
            BOOL => Msg::Bool(v["data"].as_bool().unwrap()),
            FLOAT64_MULTI_ARRAY => {
                let dims = v["layout"]["dim"].as_array().unwrap();
                assert_eq!(dims.len(), 1, "{v}");
                Msg::MultiArray {
                    label: str_of(&dims[0]["label"]),
                    data: f64s(&v["data"]),
                }
            }
            STRING => Msg::String(str_of(&v["data"])),
            CLOCK => Msg::Clock(stamp_of(&json!({"stamp": v["clock"]}))),
            other => panic!("no message {other:?}"),
        }
    }
}

fn odometry_json(m: &Odometry) -> Value {
    json!({
        "header": header_json(m.stamp_ns, &m.frame_id),
        "child_frame_id": m.child_frame_id,
        "pose": {"pose": pose_json(&m.pose), "covariance": m.pose_covariance.to_vec()},
        "twist": {
            "twist": {"linear": vector3_json(&m.linear_mps), "angular": vector3_json(&m.angular_radps)},
            "covariance": m.twist_covariance.to_vec(),
        },
    })
}

fn joint_state_json(m: &JointState) -> Value {
    json!({
        "header": header_json(m.stamp_ns, &m.frame_id),
        "name": m.name,
        "position": m.position,
        "velocity": m.velocity,
        "effort": m.effort,
    })
}

/// What the Rust decoder of `t` makes of `payload`, in the ROS field structure: every field
/// it returns (the camera decoder keeps header, size, model, `d` and `k`; the array decoder
/// the data).
fn rust_decoded(t: MsgType, payload: &[u8]) -> Value {
    let ok = |r: Result<Value, CdrError>| r.unwrap_or_else(|e| panic!("{}: {e}", t.name));
    match t {
        IMAGE => ok(decode_image(payload).map(|(h, raw)| {
            json!({
                "header": decoded_header_json(&h),
                "height": raw.height,
                "width": raw.width,
                "encoding": raw.encoding,
                "is_bigendian": u8::from(raw.is_bigendian),
                "step": raw.step,
                "data": raw.data,
            })
        })),
        COMPRESSED_IMAGE => ok(decode_compressed(payload).map(|(h, format, data)| {
            json!({"header": decoded_header_json(&h), "format": format, "data": data})
        })),
        CAMERA_INFO => ok(decode_camera_info(payload).map(|info| {
            json!({
                "header": decoded_header_json(&info.header),
                "height": info.height,
                "width": info.width,
                "distortion_model": info.distortion_model,
                "d": info.d,
                "k": info.k.to_vec(),
            })
        })),
        POSE_STAMPED => ok(decode_pose_stamped(payload)
            .map(|(h, pose)| json!({"header": decoded_header_json(&h), "pose": pose_json(&pose)}))),
        ODOMETRY => ok(decode_odometry(payload).map(|(h, m)| {
            assert_eq!((h.stamp_ns, &h.frame_id), (Some(m.stamp_ns), &m.frame_id));
            odometry_json(&m)
        })),
        JOINT_STATE => ok(decode_joint_state(payload).map(|m| joint_state_json(&m))),
        BOOL => ok(decode_bool(payload).map(|v| json!({"data": v}))),
        FLOAT64_MULTI_ARRAY => ok(decode_f64_multi_array(payload).map(|v| json!({"data": v}))),
        STRING => ok(decode_string(payload).map(|v| json!({"data": v}))),
        CLOCK => ok(decode_clock(payload).map(|t| json!({"clock": stamp_json(t)}))),
        other => panic!("no message {other:?}"),
    }
}

/// The top-level fields a Rust decoder does not return.
fn not_decoded(t: MsgType) -> &'static [&'static str] {
    match t {
        CAMERA_INFO => &["binning_x", "binning_y", "p", "r", "roi"],
        FLOAT64_MULTI_ARRAY => &["layout"],
        _ => &[],
    }
}

fn keys(v: &Value) -> Vec<&str> {
    let mut k: Vec<&str> = v
        .as_object()
        .map(Map::keys)
        .into_iter()
        .flatten()
        .map(String::as_str)
        .collect();
    k.sort_unstable();
    k
}

/// The offset and bytes around the first difference of `a` and `b`.
fn first_difference(a: &[u8], b: &[u8]) -> String {
    let at = a
        .iter()
        .zip(b)
        .position(|(x, y)| x != y)
        .unwrap_or(a.len().min(b.len()));
    let around = |s: &[u8]| format!("{:02x?}", &s[at.saturating_sub(4)..(at + 8).min(s.len())]);
    format!(
        "lengths {} and {}, first difference at byte {at}: {} vs {}",
        a.len(),
        b.len(),
        around(a),
        around(b)
    )
}

#[test]
fn ros_msgs_rihs01_hashes_match_rosbags() {
    let by_distribution = python(&["hashes"]);
    assert_eq!(by_distribution.as_object().unwrap().len(), 3);
    for (distribution, hashes) in by_distribution.as_object().unwrap() {
        assert_eq!(hashes.as_object().unwrap().len(), ALL.len());
        for t in ALL {
            assert_eq!(hashes[t.name], t.rihs01(), "{distribution} {}", t.name);
        }
    }
}

#[test]
fn ros_msgs_rust_decoders_read_rosbags_fixtures() {
    let tmp = tempfile::tempdir().unwrap();
    let values = fixtures(tmp.path());
    for t in ALL {
        let payload = std::fs::read(tmp.path().join(file_name(&t))).unwrap();
        let want = &values[t.name];
        let got = rust_decoded(t, &payload);
        // Each field the decoder returns equals rosbags' value; only the listed ones are
        // not returned.
        let missing: Vec<&str> = keys(want)
            .into_iter()
            .filter(|k| got.get(k).is_none())
            .collect();
        assert_eq!(missing, not_decoded(t), "{}", t.name);
        for k in keys(&got) {
            assert_eq!(got[k], want[k], "{}.{k}", t.name);
        }
    }
}

#[test]
fn ros_msgs_rust_encoders_write_rosbags_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let values = fixtures(tmp.path());
    for t in ALL {
        let want = std::fs::read(tmp.path().join(file_name(&t))).unwrap();
        let msg = Msg::from_json(t, &values[t.name]);
        // The Rust values hold every field of rosbags' (none is lost or fixed otherwise).
        assert_eq!(msg.to_json(), values[t.name], "{}", t.name);
        let got = msg.encode();
        assert!(
            got == want,
            "{}: Rust and rosbags bytes differ: {}",
            t.name,
            first_difference(&got, &want)
        );
    }
}

/// Values of every type other than the fixtures': empty and even-length strings, an empty
/// velocity, every distortion coefficient, an odd image size.
fn rust_messages() -> Vec<Msg> {
    let image = GrayImage::from_fn(7, 3, |x, y| image::Luma([(x * 40 + y * 3) as u8]));
    let mut camera = CameraModel::pinhole(1280, 720, 912.5, 911.75, 640.25, 359.5);
    camera.distortion = Distortion {
        k1: -0.125,
        k2: 0.0625,
        p1: 0.001,
        p2: -0.002,
        k3: 0.015625,
    };
    let pose_covariance = std::array::from_fn(|i| f64::from(i as u8) / 32.0 - 0.5);
    let twist_covariance = std::array::from_fn(|i| if i % 7 == 0 { 0.25 } else { 0.0 });
    vec![
        Msg::Image {
            stamp_ns: 1_234_567_890_123_456_789,
            frame_id: String::new(),
            image,
        },
        Msg::Compressed {
            stamp_ns: 0,
            frame_id: "camera".into(),
            format: "png".into(),
            data: (0..=255).collect(),
        },
        Msg::CameraInfo {
            stamp_ns: 2_000_000_000,
            frame_id: "cam0".into(),
            camera,
        },
        Msg::Pose {
            stamp_ns: 5,
            frame_id: "world_frame".into(),
            pose: Pose3 {
                position: [-100.25, 0.5, 1e-3],
                orientation_xyzw: [0.5, -0.5, 0.5, -0.5],
            },
        },
        Msg::Odometry(Box::new(Odometry {
            stamp_ns: 1_700_000_000_000_000_001,
            frame_id: "o".into(),
            child_frame_id: "body".into(),
            pose: Pose3 {
                position: [1.0, 2.0, 3.0],
                orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
            },
            pose_covariance,
            linear_mps: [-0.5, 0.25, 0.0],
            angular_radps: [0.0, 0.125, 1.5],
            twist_covariance,
        })),
        Msg::JointState(JointState {
            stamp_ns: 999_999_999,
            frame_id: String::new(),
            name: (1..=4)
                .map(|j| format!("leg{j}_{}", "x".repeat(j)))
                .collect(),
            position: vec![0.5, -0.25, 1.0, 0.0],
            velocity: vec![],
            effort: vec![2.5, -2.5, 0.75, 10.0],
        }),
        Msg::Bool(false),
        Msg::MultiArray {
            label: String::new(),
            data: vec![],
        },
        Msg::String("ab".into()),
        Msg::Clock(1_999_999_999),
    ]
}

#[test]
fn ros_msgs_rosbags_reads_rust_payloads() {
    let tmp = tempfile::tempdir().unwrap();
    let messages = rust_messages();
    assert_eq!(
        messages.iter().map(Msg::ty).collect::<Vec<_>>(),
        ALL.to_vec()
    );
    for m in &messages {
        std::fs::write(tmp.path().join(file_name(&m.ty())), m.encode()).unwrap();
    }
    let read = python(&["decode", tmp.path().to_str().unwrap()]);
    for m in &messages {
        assert_eq!(read[m.ty().name], m.to_json(), "{}", m.ty().name);
        // And the Rust decoder agrees with itself on them.
        let got = rust_decoded(m.ty(), &m.encode());
        for k in keys(&got) {
            assert_eq!(got[k], read[m.ty().name][k], "{}.{k}", m.ty().name);
        }
    }
}
