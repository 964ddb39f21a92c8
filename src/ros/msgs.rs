//! The ROS 2 message types the engine exchanges with a ROS system, and their CDR codecs.
//!
//! This module owns the list of types ([`ALL`]: each one's full name and RIHS01 type hash,
//! REP 2011, which rmw_zenoh puts in its key expressions beside the DDS-mangled name), the
//! plain Rust values of the messages that have no home elsewhere in the crate
//! ([`JointState`], [`Pose3`], [`Odometry`]), and one encoder and one decoder per type. The
//! payloads are CDR as ROS 2 serialises them, little endian behind the 4-byte encapsulation
//! header `00 01 00 00` (the decoders read big endian too); the primitives are those of
//! [`crate::dataset::cdr`], whose image and camera codecs are re-exported here.
//!
//! The decoders never panic: a truncated payload, an impossible length or count, another
//! encapsulation, a string that is not UTF-8 or a negative time where none is meaningful is
//! a [`CdrError`] naming the field. They ignore bytes after the message (ROS 2 publishers pad
//! a payload to a multiple of 4).

use crate::dataset::cdr::{header, CdrReader, CdrWriter};

pub use crate::dataset::cdr::{
    decode_camera_info, decode_compressed, decode_image, encode_camera_info, encode_compressed,
    encode_mono8, CameraInfo, CdrError, Header, RawImage,
};

/// A ROS 2 message type: its full name and its RIHS01 type hash (REP 2011), 64 lowercase hex.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MsgType {
    /// The full name, `package/msg/Type`.
    pub name: &'static str,
    /// The RIHS01 hash (SHA-256 of the type description), 64 lowercase hex digits.
    pub rihs01_hex: &'static str,
}

/// `sensor_msgs/msg/Image`.
pub const IMAGE: MsgType = MsgType {
    name: "sensor_msgs/msg/Image",
    rihs01_hex: "d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47",
};

/// `sensor_msgs/msg/CompressedImage`.
pub const COMPRESSED_IMAGE: MsgType = MsgType {
    name: "sensor_msgs/msg/CompressedImage",
    rihs01_hex: "15640771531571185e2efc8a100baf923961a4d15d5569652e6cb6691e8e371a",
};

/// `sensor_msgs/msg/CameraInfo`.
pub const CAMERA_INFO: MsgType = MsgType {
    name: "sensor_msgs/msg/CameraInfo",
    rihs01_hex: "b3dfd68ff46c9d56c80fd3bd4ed22c7a4ddce8c8348f2f59c299e73118e7e275",
};

/// `geometry_msgs/msg/PoseStamped`.
pub const POSE_STAMPED: MsgType = MsgType {
    name: "geometry_msgs/msg/PoseStamped",
    rihs01_hex: "10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8",
};

/// `nav_msgs/msg/Odometry`.
pub const ODOMETRY: MsgType = MsgType {
    name: "nav_msgs/msg/Odometry",
    rihs01_hex: "3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0",
};

/// `sensor_msgs/msg/JointState`.
pub const JOINT_STATE: MsgType = MsgType {
    name: "sensor_msgs/msg/JointState",
    rihs01_hex: "a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e",
};

/// `std_msgs/msg/Bool`.
pub const BOOL: MsgType = MsgType {
    name: "std_msgs/msg/Bool",
    rihs01_hex: "feb91e995ff9ebd09c0cb3d2aed18b11077585839fb5db80193b62d74528f6c9",
};

/// `std_msgs/msg/Float64MultiArray`.
pub const FLOAT64_MULTI_ARRAY: MsgType = MsgType {
    name: "std_msgs/msg/Float64MultiArray",
    rihs01_hex: "1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f",
};

/// `std_msgs/msg/String`.
pub const STRING: MsgType = MsgType {
    name: "std_msgs/msg/String",
    rihs01_hex: "df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
};

/// `rosgraph_msgs/msg/Clock`.
pub const CLOCK: MsgType = MsgType {
    name: "rosgraph_msgs/msg/Clock",
    rihs01_hex: "692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
};

/// Every message type of this module.
pub const ALL: [MsgType; 10] = [
    IMAGE,
    COMPRESSED_IMAGE,
    CAMERA_INFO,
    POSE_STAMPED,
    ODOMETRY,
    JOINT_STATE,
    BOOL,
    FLOAT64_MULTI_ARRAY,
    STRING,
    CLOCK,
];

impl MsgType {
    /// `sensor_msgs::msg::dds_::Image_` : the DDS-mangled name rmw_zenoh puts in keys.
    pub fn dds_name(&self) -> String {
        match self.name.rsplit_once('/') {
            Some((namespace, ty)) => format!("{}::dds_::{ty}_", namespace.replace('/', "::")),
            None => format!("dds_::{}_", self.name),
        }
    }

    /// `RIHS01_<hex>`.
    pub fn rihs01(&self) -> String {
        format!("RIHS01_{}", self.rihs01_hex)
    }

    /// The type of a name such as `sensor_msgs/msg/Image` (None if not one of ALL).
    pub fn by_name(name: &str) -> Option<MsgType> {
        ALL.iter().copied().find(|t| t.name == name)
    }
}

/// A `sensor_msgs/msg/JointState`: per joint (in `name` order) its position (rad or m),
/// velocity and effort; each of the three sequences is either one value per name or empty.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointState {
    /// `header.stamp`, ns since the epoch.
    pub stamp_ns: u64,
    /// `header.frame_id`.
    pub frame_id: String,
    /// The joint names.
    pub name: Vec<String>,
    /// Positions, rad or m.
    pub position: Vec<f64>,
    /// Velocities, rad/s or m/s.
    pub velocity: Vec<f64>,
    /// Efforts, N m or N.
    pub effort: Vec<f64>,
}

/// Encodes a `sensor_msgs/msg/JointState`.
pub fn encode_joint_state(m: &JointState) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.header(m.stamp_ns, &m.frame_id)
        .string_sequence(&m.name)
        .f64_sequence(&m.position)
        .f64_sequence(&m.velocity)
        .f64_sequence(&m.effort);
    w.finish()
}

/// Decodes a `sensor_msgs/msg/JointState` (the sequence lengths are not checked against the
/// names).
///
/// # Errors
/// [`CdrError`] for a malformed payload, and [`CdrError::NegativeTime`] for a stamp before
/// the epoch.
pub fn decode_joint_state(payload: &[u8]) -> Result<JointState, CdrError> {
    let mut r = CdrReader::new(payload)?;
    let stamp_ns = r.time("header.stamp")?;
    let frame_id = r.string("header.frame_id")?;
    Ok(JointState {
        stamp_ns,
        frame_id,
        name: r.string_sequence("name")?,
        position: r.f64_sequence("position")?,
        velocity: r.f64_sequence("velocity")?,
        effort: r.f64_sequence("effort")?,
    })
}

/// A `geometry_msgs/msg/Pose` (of a `PoseStamped`, or the pose of an `Odometry`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose3 {
    /// Position x, y, z, m.
    pub position: [f64; 3],
    /// Orientation quaternion x, y, z, w.
    pub orientation_xyzw: [f64; 4],
}

impl Pose3 {
    fn write(&self, w: &mut CdrWriter) {
        w.f64_array(&self.position)
            .f64_array(&self.orientation_xyzw);
    }

    fn read(
        r: &mut CdrReader<'_>,
        position: &'static str,
        orientation: &'static str,
    ) -> Result<Self, CdrError> {
        Ok(Self {
            position: r.f64_array::<3>(position)?,
            orientation_xyzw: r.f64_array::<4>(orientation)?,
        })
    }
}

/// Decodes a `geometry_msgs/msg/PoseStamped`.
///
/// # Errors
/// [`CdrError`] for a malformed payload.
pub fn decode_pose_stamped(payload: &[u8]) -> Result<(Header, Pose3), CdrError> {
    let mut r = CdrReader::new(payload)?;
    let h = header(&mut r)?;
    let pose = Pose3::read(&mut r, "pose.position", "pose.orientation")?;
    Ok((h, pose))
}

/// Encodes a `geometry_msgs/msg/PoseStamped` of `pose` in `frame_id`.
pub fn encode_pose_stamped(stamp_ns: u64, frame_id: &str, pose: &Pose3) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.header(stamp_ns, frame_id);
    pose.write(&mut w);
    w.finish()
}

/// A `nav_msgs/msg/Odometry`: the pose of `child_frame_id` in `frame_id` and its velocity in
/// `child_frame_id`, each with its row-major 6x6 covariance (x, y, z, then the rotations
/// about x, y, z).
#[derive(Debug, Clone, PartialEq)]
pub struct Odometry {
    /// `header.stamp`, ns since the epoch (0 when the decoded stamp is negative: the
    /// [`Header`] returned beside it says `None`).
    pub stamp_ns: u64,
    /// `header.frame_id`: the frame of the pose.
    pub frame_id: String,
    /// The frame of the body, and of the twist.
    pub child_frame_id: String,
    /// `pose.pose`.
    pub pose: Pose3,
    /// `pose.covariance`.
    pub pose_covariance: [f64; 36],
    /// `twist.twist.linear`, m/s.
    pub linear_mps: [f64; 3],
    /// `twist.twist.angular`, rad/s.
    pub angular_radps: [f64; 3],
    /// `twist.covariance`.
    pub twist_covariance: [f64; 36],
}

impl Default for Odometry {
    /// At rest at the origin, unstamped, with zero covariances (`[f64; 36]` has no `Default`).
    fn default() -> Self {
        Self {
            stamp_ns: 0,
            frame_id: String::new(),
            child_frame_id: String::new(),
            pose: Pose3::default(),
            pose_covariance: [0.0; 36],
            linear_mps: [0.0; 3],
            angular_radps: [0.0; 3],
            twist_covariance: [0.0; 36],
        }
    }
}

/// Encodes a `nav_msgs/msg/Odometry`.
pub fn encode_odometry(m: &Odometry) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.header(m.stamp_ns, &m.frame_id).string(&m.child_frame_id);
    m.pose.write(&mut w);
    w.f64_array(&m.pose_covariance)
        .f64_array(&m.linear_mps)
        .f64_array(&m.angular_radps)
        .f64_array(&m.twist_covariance);
    w.finish()
}

/// Decodes a `nav_msgs/msg/Odometry`, with its header (whose stamp is `None` when negative).
///
/// # Errors
/// [`CdrError`] for a malformed payload.
pub fn decode_odometry(payload: &[u8]) -> Result<(Header, Odometry), CdrError> {
    let mut r = CdrReader::new(payload)?;
    let h = header(&mut r)?;
    let child_frame_id = r.string("child_frame_id")?;
    let pose = Pose3::read(&mut r, "pose.pose.position", "pose.pose.orientation")?;
    let pose_covariance = r.f64_array::<36>("pose.covariance")?;
    let linear_mps = r.f64_array::<3>("twist.twist.linear")?;
    let angular_radps = r.f64_array::<3>("twist.twist.angular")?;
    let twist_covariance = r.f64_array::<36>("twist.covariance")?;
    let m = Odometry {
        stamp_ns: h.stamp_ns.unwrap_or(0),
        frame_id: h.frame_id.clone(),
        child_frame_id,
        pose,
        pose_covariance,
        linear_mps,
        angular_radps,
        twist_covariance,
    };
    Ok((h, m))
}

/// Encodes a `std_msgs/msg/Bool`.
pub fn encode_bool(v: bool) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.bool(v);
    w.finish()
}

/// Decodes a `std_msgs/msg/Bool`: any non-zero byte is true.
///
/// # Errors
/// [`CdrError`] for a malformed payload.
pub fn decode_bool(payload: &[u8]) -> Result<bool, CdrError> {
    CdrReader::new(payload)?.bool("data")
}

/// Encodes a `std_msgs/msg/String`.
pub fn encode_string(v: &str) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.string(v);
    w.finish()
}

/// Decodes a `std_msgs/msg/String`.
///
/// # Errors
/// [`CdrError`] for a malformed payload or a string that is not UTF-8.
pub fn decode_string(payload: &[u8]) -> Result<String, CdrError> {
    CdrReader::new(payload)?.string("data")
}

/// Encodes a `std_msgs/msg/Float64MultiArray` with one layout dimension labelled `label` of
/// size `data.len()`, stride `data.len()`, data_offset 0.
pub fn encode_f64_multi_array(label: &str, data: &[f64]) -> Vec<u8> {
    let n = data.len() as u32;
    let mut w = CdrWriter::new();
    // layout.dim: one MultiArrayDimension {label, size, stride}; layout.data_offset.
    w.u32(1)
        .string(label)
        .u32(n)
        .u32(n)
        .u32(0)
        .f64_sequence(data);
    w.finish()
}

/// Decodes a `std_msgs/msg/Float64MultiArray` to its data (the layout is read and checked for
/// well-formedness, not interpreted).
///
/// # Errors
/// [`CdrError`] for a malformed payload.
pub fn decode_f64_multi_array(payload: &[u8]) -> Result<Vec<f64>, CdrError> {
    let mut r = CdrReader::new(payload)?;
    let dims = r.u32("layout.dim")? as usize;
    for _ in 0..dims {
        r.string("layout.dim.label")?;
        r.u32("layout.dim.size")?;
        r.u32("layout.dim.stride")?;
    }
    r.u32("layout.data_offset")?;
    r.f64_sequence("data")
}

/// Encodes a `rosgraph_msgs/msg/Clock` of `stamp_ns` since the epoch.
pub fn encode_clock(stamp_ns: u64) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.time(stamp_ns);
    w.finish()
}

/// Decodes a `rosgraph_msgs/msg/Clock` to ns since the epoch.
///
/// # Errors
/// [`CdrError`] for a malformed payload, [`CdrError::NegativeTime`] for a time before the
/// epoch.
pub fn decode_clock(payload: &[u8]) -> Result<u64, CdrError> {
    CdrReader::new(payload)?.time("clock")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::camera::CameraModel;

    /// `00 01 00 00`: CDR_LE, no options.
    const LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

    fn le(parts: &[&[u8]]) -> Vec<u8> {
        let mut b = LE.to_vec();
        for p in parts {
            b.extend_from_slice(p);
        }
        b
    }

    fn sample_joint_state() -> JointState {
        JointState {
            stamp_ns: 1_000_000_002,
            frame_id: "b".into(),
            name: vec!["j1".into(), "legs".into()],
            position: vec![0.5],
            velocity: vec![],
            effort: vec![1.0, -2.0],
        }
    }

    fn sample_odometry() -> Odometry {
        let pose_covariance = std::array::from_fn(|i| i as f64 * 0.25);
        let twist_covariance = std::array::from_fn(|i| -(i as f64) / 8.0);
        Odometry {
            stamp_ns: 12_345_678_901,
            frame_id: "odom".into(),
            child_frame_id: "base_link".into(),
            pose: Pose3 {
                position: [1.0, -2.0, 0.25],
                orientation_xyzw: [0.0, 0.0, 0.6, 0.8],
            },
            pose_covariance,
            linear_mps: [0.5, 0.0, 0.0],
            angular_radps: [0.0, 0.0, -0.1],
            twist_covariance,
        }
    }

    /// One encoded payload of every type, by name.
    fn every_payload() -> Vec<(&'static str, Vec<u8>)> {
        let mut img = image::GrayImage::new(3, 2);
        img.as_mut().copy_from_slice(&[1, 2, 3, 4, 5, 6]);
        let mut camera = CameraModel::pinhole(64, 48, 50.0, 51.0, 31.5, 23.5);
        camera.distortion.k1 = -0.2;
        let pose = Pose3 {
            position: [1.0, 2.0, 3.0],
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
        };
        vec![
            (IMAGE.name, encode_mono8(7, "cam", &img)),
            (
                COMPRESSED_IMAGE.name,
                encode_compressed(7, "cam", "png", &[1, 2, 3]),
            ),
            (CAMERA_INFO.name, encode_camera_info(7, "cam", &camera)),
            (POSE_STAMPED.name, encode_pose_stamped(7, "map", &pose)),
            (ODOMETRY.name, encode_odometry(&sample_odometry())),
            (JOINT_STATE.name, encode_joint_state(&sample_joint_state())),
            (BOOL.name, encode_bool(true)),
            (
                FLOAT64_MULTI_ARRAY.name,
                encode_f64_multi_array("abc", &[1.0, 2.0]),
            ),
            (STRING.name, encode_string("hi")),
            (CLOCK.name, encode_clock(5_000_000_007)),
        ]
    }

    /// Runs the decoder of `name` on `payload`, reporting only whether it succeeded.
    fn decode_any(name: &str, payload: &[u8]) -> Result<(), CdrError> {
        match name {
            n if n == IMAGE.name => decode_image(payload).map(drop),
            n if n == COMPRESSED_IMAGE.name => decode_compressed(payload).map(drop),
            n if n == CAMERA_INFO.name => decode_camera_info(payload).map(drop),
            n if n == POSE_STAMPED.name => decode_pose_stamped(payload).map(drop),
            n if n == ODOMETRY.name => decode_odometry(payload).map(drop),
            n if n == JOINT_STATE.name => decode_joint_state(payload).map(drop),
            n if n == BOOL.name => decode_bool(payload).map(drop),
            n if n == FLOAT64_MULTI_ARRAY.name => decode_f64_multi_array(payload).map(drop),
            n if n == STRING.name => decode_string(payload).map(drop),
            n if n == CLOCK.name => decode_clock(payload).map(drop),
            other => panic!("no decoder for {other}"),
        }
    }

    #[test]
    fn type_names_hashes_and_lookup() {
        assert_eq!(IMAGE.dds_name(), "sensor_msgs::msg::dds_::Image_");
        assert_eq!(
            FLOAT64_MULTI_ARRAY.dds_name(),
            "std_msgs::msg::dds_::Float64MultiArray_"
        );
        assert_eq!(CLOCK.dds_name(), "rosgraph_msgs::msg::dds_::Clock_");
        assert_eq!(
            BOOL.rihs01(),
            "RIHS01_feb91e995ff9ebd09c0cb3d2aed18b11077585839fb5db80193b62d74528f6c9"
        );
        for (i, t) in ALL.iter().enumerate() {
            assert_eq!(t.rihs01_hex.len(), 64, "{t:?}");
            assert!(
                t.rihs01_hex
                    .bytes()
                    .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b)),
                "{t:?}"
            );
            assert_eq!(MsgType::by_name(t.name), Some(*t));
            // Names and hashes are all different.
            for u in &ALL[i + 1..] {
                assert_ne!(t.name, u.name);
                assert_ne!(t.rihs01_hex, u.rihs01_hex);
            }
        }
        assert_eq!(MsgType::by_name("sensor_msgs/msg/Imu"), None);
        assert_eq!(MsgType::by_name("sensor_msgs::msg::dds_::Image_"), None);
        assert_eq!(MsgType::by_name(""), None);
    }

    #[test]
    fn bool_by_hand() {
        // Header, then the one byte: no padding before or after.
        assert_eq!(encode_bool(true), vec![0x00, 0x01, 0x00, 0x00, 0x01]);
        assert_eq!(encode_bool(false), vec![0x00, 0x01, 0x00, 0x00, 0x00]);
        assert_eq!(decode_bool(&le(&[&[0x01]])), Ok(true));
        assert_eq!(decode_bool(&le(&[&[0x00]])), Ok(false));
        assert_eq!(decode_bool(&le(&[&[0x02]])), Ok(true));
        assert_eq!(decode_bool(&le(&[&[0xff]])), Ok(true));
        // A publisher's padding to 4 bytes after the message is ignored.
        assert_eq!(
            decode_bool(&[0x00, 0x01, 0x00, 0x03, 0, 0, 0, 0]),
            Ok(false)
        );
        // Big endian reads the same.
        assert_eq!(decode_bool(&[0x00, 0x00, 0x00, 0x00, 0x01]), Ok(true));
    }

    #[test]
    fn string_by_hand() {
        // Length 3 ("hi" and its NUL) @4, the bytes @8..11.
        assert_eq!(
            encode_string("hi"),
            vec![0x00, 0x01, 0x00, 0x00, 3, 0, 0, 0, b'h', b'i', 0]
        );
        // The empty string is its NUL alone.
        assert_eq!(
            encode_string(""),
            vec![0x00, 0x01, 0x00, 0x00, 1, 0, 0, 0, 0]
        );
        assert_eq!(decode_string(&encode_string("hi")), Ok("hi".into()));
        // Some writers send "" as length 0.
        assert_eq!(decode_string(&le(&[&[0, 0, 0, 0]])), Ok(String::new()));
        // UTF-8 bytes, counted as bytes.
        let b = encode_string("é");
        assert_eq!(&b[4..8], &3u32.to_le_bytes());
        assert_eq!(decode_string(&b), Ok("é".into()));
        // No NUL, or not UTF-8.
        assert_eq!(
            decode_string(&le(&[&[2, 0, 0, 0], b"hi"])),
            Err(CdrError::BadString("data"))
        );
        assert_eq!(
            decode_string(&le(&[&[2, 0, 0, 0], &[0xc3, 0]])),
            Err(CdrError::BadString("data"))
        );
        // Big endian length.
        assert_eq!(
            decode_string(&[0, 0, 0, 0, 0, 0, 0, 3, b'h', b'i', 0]),
            Ok("hi".into())
        );
    }

    #[test]
    fn clock_by_hand() {
        // sec (int32) @4, nanosec (uint32) @8.
        assert_eq!(
            encode_clock(5_000_000_007),
            vec![0x00, 0x01, 0x00, 0x00, 5, 0, 0, 0, 7, 0, 0, 0]
        );
        assert_eq!(
            decode_clock(&encode_clock(5_000_000_007)),
            Ok(5_000_000_007)
        );
        assert_eq!(
            decode_clock(&le(&[
                &1_700_000_000i32.to_le_bytes(),
                &999_999_999u32.to_le_bytes()
            ])),
            Ok(1_700_000_000_999_999_999)
        );
        // A time before the epoch is an error naming the field.
        assert_eq!(
            decode_clock(&le(&[&(-1i32).to_le_bytes(), &5u32.to_le_bytes()])),
            Err(CdrError::NegativeTime {
                field: "clock",
                sec: -1
            })
        );
    }

    #[test]
    fn joint_state_by_hand() {
        let mut b = LE.to_vec();
        // Offsets relative to the end of the header (where alignment counts from):
        b.extend(1i32.to_le_bytes()); // rel 0: header.stamp.sec
        b.extend(2u32.to_le_bytes()); // rel 4: header.stamp.nanosec
        b.extend(2u32.to_le_bytes()); // rel 8: frame_id length ("b" and NUL)
        b.extend(b"b\0"); // rel 12..14
        b.extend([0, 0]); // pad: the next uint32 aligns to rel 16
        b.extend(2u32.to_le_bytes()); // rel 16: name count
        b.extend(3u32.to_le_bytes()); // rel 20: "j1" length
        b.extend(b"j1\0"); // rel 24..27
        b.push(0); // pad to rel 28
        b.extend(5u32.to_le_bytes()); // rel 28: "legs" length
        b.extend(b"legs\0"); // rel 32..37
        b.extend([0, 0, 0]); // pad to rel 40
        b.extend(1u32.to_le_bytes()); // rel 40: position count
        b.extend([0, 0, 0, 0]); // pad: float64 aligns to rel 48
        b.extend(0.5f64.to_le_bytes()); // rel 48..56
        b.extend(0u32.to_le_bytes()); // rel 56: velocity count, no elements
        b.extend(2u32.to_le_bytes()); // rel 60: effort count
        b.extend(1.0f64.to_le_bytes()); // rel 64: already 8-aligned
        b.extend((-2.0f64).to_le_bytes()); // rel 72..80
        assert_eq!(b.len(), 4 + 80);
        assert_eq!(encode_joint_state(&sample_joint_state()), b);
        assert_eq!(decode_joint_state(&b), Ok(sample_joint_state()));

        // A negative stamp is refused (the message has no other way to say "unknown").
        let mut neg = b.clone();
        neg[4..8].copy_from_slice(&(-3i32).to_le_bytes());
        assert_eq!(
            decode_joint_state(&neg),
            Err(CdrError::NegativeTime {
                field: "header.stamp",
                sec: -3
            })
        );
    }

    #[test]
    fn pose_stamped_and_odometry_by_offsets() {
        let pose = Pose3 {
            position: [1.0, 2.0, 3.0],
            orientation_xyzw: [0.0, 0.0, 0.6, 0.8],
        };
        let b = encode_pose_stamped(1_000_000_002, "world", &pose);
        // "world\0" ends at rel 18, the first float64 at rel 24 (abs 28), seven of them.
        assert_eq!(b.len(), 28 + 7 * 8);
        assert!(b[22..28].iter().all(|&x| x == 0));
        assert_eq!(&b[68..76], &0.6f64.to_le_bytes());
        // The same bytes as the dataset writer's, from an isometry.
        let iso = nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(1.0, 2.0, 3.0),
            nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(0.8, 0.0, 0.0, 0.6)),
        );
        assert_eq!(
            b,
            crate::dataset::cdr::encode_pose_stamped(1_000_000_002, "world", &iso)
        );
        let (h, back) = decode_pose_stamped(&b).unwrap();
        assert_eq!(
            (h.stamp_ns, h.frame_id.as_str()),
            (Some(1_000_000_002), "world")
        );
        assert_eq!(back, pose);

        let o = sample_odometry();
        let b = encode_odometry(&o);
        // header "odom\0" to rel 17, pad to 20, child "base_link\0" rel 20..34, pad to rel 40,
        // then 7 + 36 + 6 + 36 float64.
        assert_eq!(b.len(), 4 + 40 + (7 + 36 + 6 + 36) * 8);
        assert_eq!(&b[24..28], &10u32.to_le_bytes());
        assert_eq!(&b[28..38], b"base_link\0");
        assert_eq!(&b[44..52], &1.0f64.to_le_bytes());
        let (h, back) = decode_odometry(&b).unwrap();
        assert_eq!(h.stamp_ns, Some(12_345_678_901));
        assert_eq!(back, o);
        // A negative stamp: None in the header, 0 in the message.
        let mut neg = b.clone();
        neg[4..8].copy_from_slice(&(-1i32).to_le_bytes());
        let (h, back) = decode_odometry(&neg).unwrap();
        assert_eq!((h.stamp_ns, back.stamp_ns), (None, 0));
    }

    #[test]
    fn f64_multi_array_by_hand() {
        let b = encode_f64_multi_array("abc", &[1.5, -2.0]);
        let mut want = LE.to_vec();
        want.extend(1u32.to_le_bytes()); // rel 0: layout.dim count
        want.extend(4u32.to_le_bytes()); // rel 4: label length
        want.extend(b"abc\0"); // rel 8..12
        want.extend(2u32.to_le_bytes()); // rel 12: size
        want.extend(2u32.to_le_bytes()); // rel 16: stride
        want.extend(0u32.to_le_bytes()); // rel 20: data_offset
        want.extend(2u32.to_le_bytes()); // rel 24: data count
        want.extend([0; 4]); // pad to rel 32
        want.extend(1.5f64.to_le_bytes());
        want.extend((-2.0f64).to_le_bytes());
        assert_eq!(b, want);
        assert_eq!(decode_f64_multi_array(&b), Ok(vec![1.5, -2.0]));
        // Two dimensions and an empty one are read past, not interpreted.
        let mut w = CdrWriter::new();
        w.u32(2)
            .string("rows")
            .u32(2)
            .u32(4)
            .string("")
            .u32(2)
            .u32(2)
            .u32(0);
        w.f64_sequence(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(
            decode_f64_multi_array(&w.finish()),
            Ok(vec![1.0, 2.0, 3.0, 4.0])
        );
        let mut w = CdrWriter::new();
        w.u32(0).u32(0).f64_sequence(&[]);
        assert_eq!(decode_f64_multi_array(&w.finish()), Ok(vec![]));
    }

    #[test]
    fn every_truncation_is_an_error() {
        for (name, b) in every_payload() {
            decode_any(name, &b).unwrap_or_else(|e| panic!("{name}: {e}"));
            for cut in 0..b.len() {
                assert!(
                    decode_any(name, &b[..cut]).is_err(),
                    "{name} cut to {cut} of {} bytes decoded",
                    b.len()
                );
            }
        }
        // The field is named.
        let b = encode_joint_state(&sample_joint_state());
        assert!(matches!(
            decode_joint_state(&b[..b.len() - 1]),
            Err(CdrError::Truncated {
                field: "effort",
                ..
            })
        ));
        assert!(matches!(
            decode_joint_state(&b[..26]),
            Err(CdrError::Truncated { field: "name", .. })
        ));
        let b = encode_odometry(&sample_odometry());
        assert!(matches!(
            decode_odometry(&b[..b.len() - 8]),
            Err(CdrError::Truncated {
                field: "twist.covariance",
                ..
            })
        ));
    }

    #[test]
    fn other_encapsulations_are_refused() {
        for (name, b) in every_payload() {
            for kind in [0x0002u16, 0x0003, 0x0100, 0x0a01] {
                let mut other = b.clone();
                other[..2].copy_from_slice(&kind.to_be_bytes());
                assert_eq!(
                    decode_any(name, &other),
                    Err(CdrError::Encapsulation(kind)),
                    "{name}"
                );
            }
        }
    }

    #[test]
    fn huge_lengths_and_counts_fail_without_allocating() {
        let huge = u32::MAX.to_le_bytes();
        // String length, string count, float64 count, dimension count.
        assert!(matches!(
            decode_string(&le(&[&huge, b"x\0"])),
            Err(CdrError::Truncated { field: "data", .. })
        ));
        let mut js = LE.to_vec();
        js.extend(0i32.to_le_bytes());
        js.extend(0u32.to_le_bytes());
        js.extend(1u32.to_le_bytes());
        js.extend([0, 0, 0, 0]); // "" and padding
        let mut names = js.clone();
        names.extend(huge);
        assert!(matches!(
            decode_joint_state(&names),
            Err(CdrError::Truncated { field: "name", .. })
        ));
        let mut positions = js.clone();
        positions.extend(0u32.to_le_bytes());
        positions.extend(huge);
        positions.extend([0; 64]);
        assert!(matches!(
            decode_joint_state(&positions),
            Err(CdrError::Truncated {
                field: "position",
                ..
            })
        ));
        let mut dims = LE.to_vec();
        dims.extend(huge);
        dims.extend([0; 40]);
        assert!(decode_f64_multi_array(&dims).is_err());
        let mut data = LE.to_vec();
        data.extend(0u32.to_le_bytes());
        data.extend(0u32.to_le_bytes());
        data.extend(0x2000_0000u32.to_le_bytes());
        assert!(matches!(
            decode_f64_multi_array(&data),
            Err(CdrError::Truncated { field: "data", .. })
        ));
    }

    #[test]
    fn corrupted_payloads_never_panic() {
        // A deterministic xorshift: flip, overwrite and cut bytes of every payload.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for (name, b) in every_payload() {
            for _ in 0..2000 {
                let mut c = b.clone();
                for _ in 0..1 + next() % 4 {
                    let i = (next() as usize) % c.len();
                    c[i] = next() as u8;
                }
                c.truncate((next() as usize) % (c.len() + 1));
                // Any result, no panic; the encapsulation byte is kept valid half the time.
                if next() % 2 == 0 && c.len() >= 2 {
                    c[0] = 0;
                    c[1] = 1;
                }
                let _ = decode_any(name, &c);
            }
        }
    }

    #[test]
    fn round_trips() {
        assert_eq!(decode_bool(&encode_bool(false)), Ok(false));
        for s in ["", "a", "odd", "four", "mission: pickup ✓"] {
            assert_eq!(decode_string(&encode_string(s)), Ok(s.to_string()));
        }
        for t in [0, 1, 999_999_999, 1_000_000_000, 1_700_000_000_123_456_789] {
            assert_eq!(decode_clock(&encode_clock(t)), Ok(t));
        }
        let data = [0.1, -0.0, f64::MAX, f64::MIN_POSITIVE, 1e-300];
        for n in 0..data.len() {
            for label in ["", "x", "thrusters"] {
                let back = decode_f64_multi_array(&encode_f64_multi_array(label, &data[..n]));
                assert_eq!(back.unwrap(), data[..n].to_vec());
            }
        }
        let mut js = sample_joint_state();
        for extra in ["", "a", "ab", "abc", "abcd"] {
            js.name.push(extra.into());
            js.frame_id.push('x');
            js.velocity.push(js.velocity.len() as f64);
            assert_eq!(decode_joint_state(&encode_joint_state(&js)), Ok(js.clone()));
        }
        assert_eq!(
            decode_joint_state(&encode_joint_state(&JointState::default())),
            Ok(JointState::default())
        );
        let mut o = sample_odometry();
        for child in ["", "b", "bo", "boa"] {
            o.child_frame_id = child.into();
            o.frame_id = format!("{child}{child}");
            assert_eq!(decode_odometry(&encode_odometry(&o)).unwrap().1, o);
        }
        let odom = Odometry::default();
        assert_eq!(decode_odometry(&encode_odometry(&odom)).unwrap().1, odom);
        for frame in ["", "m", "ma", "map"] {
            let p = Pose3 {
                position: [frame.len() as f64, 0.5, -0.5],
                orientation_xyzw: [0.5, 0.5, 0.5, 0.5],
            };
            let (h, back) = decode_pose_stamped(&encode_pose_stamped(3, frame, &p)).unwrap();
            assert_eq!((h.stamp_ns, h.frame_id.as_str(), back), (Some(3), frame, p));
        }
    }
}
