//! Writes a recording as a ROS 2 bag: an MCAP file with CDR messages under their ROS 2
//! message definitions (`ros2msg`), and its sidecar `NAME.yaml` (tags, and the camera with its
//! mount as in `cam0/sensor.yaml`), which [`super::mcap`] reads back.
//!
//! Topics (frame ids `cam0` for the camera, `world` for the inertial frame):
//! - `/cam0/image_raw`, `sensor_msgs/msg/Image` (`mono8`), for [`ImageFormat::Png`] (lossless),
//!   or `/cam0/image_raw/compressed`, `sensor_msgs/msg/CompressedImage` (`jpeg`), for
//!   [`ImageFormat::Jpeg`]: one message per frame, stamped with its time;
//! - `/cam0/camera_info`, `sensor_msgs/msg/CameraInfo`: once, before the first frame;
//! - `/ground_truth/body_pose`, `geometry_msgs/msg/PoseStamped`: the body pose in `world` at
//!   each frame's time, when recorded.
//!
//! A message's log and publish time is its frame's time, so the bag is in time order. The
//! tags' ground truth is not in the bag (ROS 2 has no standard message for it; a dataset
//! folder keeps it in `groundtruth/tags.csv`).

use super::cdr::{encode_camera_info, encode_compressed, encode_mono8, encode_pose_stamped};
use super::euroc::{ImageFormat, SensorYaml};
use super::{DatasetError, DatasetSpec, FrameTruth, FrameWriter, SidecarYaml};
use image::GrayImage;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Frame id of the camera's messages.
pub const CAMERA_FRAME_ID: &str = "cam0";
/// Topic of the camera intrinsics.
pub const CAMERA_INFO_TOPIC: &str = "/cam0/camera_info";
/// Topic of the body pose ground truth.
pub const BODY_POSE_TOPIC: &str = "/ground_truth/body_pose";

const HEADER_DEF: &str = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n";
const TIME_DEF: &str = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
const SEPARATOR: &str =
    "================================================================================\n";

/// The `ros2msg` schema text of a message: its fields, then each dependency.
fn definition(fields: &str, dependencies: &[&str]) -> String {
    let mut text = fields.to_string();
    for d in dependencies {
        text.push_str(SEPARATOR);
        text.push_str(d);
    }
    text
}

/// The ROS 2 definitions of the messages written.
fn schemas() -> [(&'static str, String); 4] {
    let roi = "MSG: sensor_msgs/RegionOfInterest\nuint32 x_offset\nuint32 y_offset\n\
               uint32 height\nuint32 width\nbool do_rectify\n";
    let pose = "MSG: geometry_msgs/Pose\ngeometry_msgs/Point position\n\
                geometry_msgs/Quaternion orientation\n";
    let point = "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n";
    let quaternion = "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n";
    [
        (
            "sensor_msgs/msg/Image",
            definition(
                "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\n\
                 uint8 is_bigendian\nuint32 step\nuint8[] data\n",
                &[HEADER_DEF, TIME_DEF],
            ),
        ),
        (
            "sensor_msgs/msg/CompressedImage",
            definition(
                "std_msgs/Header header\nstring format\nuint8[] data\n",
                &[HEADER_DEF, TIME_DEF],
            ),
        ),
        (
            "sensor_msgs/msg/CameraInfo",
            definition(
                "std_msgs/Header header\nuint32 height\nuint32 width\n\
                 string distortion_model\nfloat64[] d\nfloat64[9] k\nfloat64[9] r\n\
                 float64[12] p\nuint32 binning_x\nuint32 binning_y\n\
                 sensor_msgs/RegionOfInterest roi\n",
                &[HEADER_DEF, TIME_DEF, roi],
            ),
        ),
        (
            "geometry_msgs/msg/PoseStamped",
            definition(
                "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
                &[HEADER_DEF, TIME_DEF, pose, point, quaternion],
            ),
        ),
    ]
}

/// Writes frames and their ground truth into a bag (module docs).
pub struct BagWriter {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    format: ImageFormat,
    camera: crate::perception::camera::CameraModel,
    image: u16,
    info: u16,
    body: u16,
    sequence: u32,
    frames: usize,
}

impl std::fmt::Debug for BagWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BagWriter")
            .field("path", &self.path)
            .field("frames", &self.frames)
            .finish_non_exhaustive()
    }
}

impl BagWriter {
    /// Creates the bag `path` (`.mcap`) and its sidecar beside it.
    ///
    /// # Errors
    /// [`DatasetError::Io`] naming the file: a path without the `.mcap` extension, a bag or
    /// sidecar already there, or a failed write.
    pub fn create(
        path: &Path,
        spec: &DatasetSpec,
        sensor: &SensorYaml,
        format: ImageFormat,
    ) -> Result<Self, DatasetError> {
        let io = |file: &Path, message: String| DatasetError::Io {
            file: file.to_path_buf(),
            message,
        };
        if !path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
        {
            return Err(io(
                path,
                "a bag's name ends in .mcap; choose another --out".into(),
            ));
        }
        let side_path = SidecarYaml::path_for(path);
        for p in [path, side_path.as_path()] {
            if p.exists() {
                return Err(io(p, "already exists; choose another --out".into()));
            }
        }
        let side = SidecarYaml {
            name: spec.name.clone(),
            description: spec.description.clone(),
            tag_family: spec.tag_family,
            tags: spec.tags.clone(),
            target_id: spec.target_id,
            sensor: Some(sensor.clone()),
            start_time_ns: 0,
        };
        let text = serde_yaml::to_string(&side).map_err(|e| io(&side_path, e.to_string()))?;
        std::fs::write(&side_path, text).map_err(|e| io(&side_path, e.to_string()))?;
        let camera = sensor
            .to_camera(&side_path)
            .map_err(DatasetError::located)?
            .0;
        let file = File::create(path).map_err(|e| io(path, e.to_string()))?;
        let mcap_err = |e: mcap::McapError| io(path, e.to_string());
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Lz4))
            .profile("ros2")
            .create(BufWriter::new(file))
            .map_err(mcap_err)?;
        let mut ids = BTreeMap::new();
        for (name, text) in schemas() {
            ids.insert(
                name,
                writer
                    .add_schema(name, "ros2msg", text.as_bytes())
                    .map_err(mcap_err)?,
            );
        }
        let (topic, schema) = match format {
            ImageFormat::Png => ("/cam0/image_raw", "sensor_msgs/msg/Image"),
            ImageFormat::Jpeg(_) => (
                "/cam0/image_raw/compressed",
                "sensor_msgs/msg/CompressedImage",
            ),
        };
        let mut channel = |topic: &str, schema: &str| {
            writer
                .add_channel(ids[schema], topic, "cdr", &BTreeMap::new())
                .map_err(mcap_err)
        };
        let image = channel(topic, schema)?;
        let info = channel(CAMERA_INFO_TOPIC, "sensor_msgs/msg/CameraInfo")?;
        let body = channel(BODY_POSE_TOPIC, "geometry_msgs/msg/PoseStamped")?;
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            format,
            camera,
            image,
            info,
            body,
            sequence: 0,
            frames: 0,
        })
    }

    /// Writes one message on `channel` at `time_ns`.
    fn message(&mut self, channel: u16, time_ns: u64, data: &[u8]) -> Result<(), DatasetError> {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.sequence += 1;
        self.writer
            .write_to_known_channel(&header, data)
            .map_err(|e| DatasetError::Io {
                file: self.path.clone(),
                message: e.to_string(),
            })
    }
}

impl FrameWriter for BagWriter {
    /// Writes one frame and its body pose (the camera intrinsics before the first frame).
    fn write(
        &mut self,
        timestamp_ns: u64,
        image: &GrayImage,
        truth: &FrameTruth,
    ) -> Result<(), DatasetError> {
        if self.frames == 0 {
            let info = encode_camera_info(timestamp_ns, CAMERA_FRAME_ID, &self.camera);
            self.message(self.info, timestamp_ns, &info)?;
        }
        let payload = match self.format {
            ImageFormat::Png => encode_mono8(timestamp_ns, CAMERA_FRAME_ID, image),
            ImageFormat::Jpeg(q) => {
                let mut jpeg = Vec::new();
                image
                    .write_with_encoder(image::codecs::jpeg::JpegEncoder::new_with_quality(
                        &mut jpeg, q,
                    ))
                    .map_err(|e| DatasetError::Io {
                        file: self.path.clone(),
                        message: format!("cannot encode frame {timestamp_ns}: {e}"),
                    })?;
                encode_compressed(timestamp_ns, CAMERA_FRAME_ID, "jpeg", &jpeg)
            }
        };
        self.message(self.image, timestamp_ns, &payload)?;
        if let Some(b) = &truth.T_world_body {
            let pose = encode_pose_stamped(timestamp_ns, "world", b);
            self.message(self.body, timestamp_ns, &pose)?;
        }
        self.frames += 1;
        Ok(())
    }

    /// Writes the end of the bag (summary and indexes); returns the frames written.
    fn finish(&mut self) -> Result<usize, DatasetError> {
        self.writer.finish().map_err(|e| DatasetError::Io {
            file: self.path.clone(),
            message: e.to_string(),
        })?;
        Ok(self.frames)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::apriltag::TagFamily;
    use crate::perception::camera::CameraModel;
    use crate::perception::error::CameraMount;

    fn spec() -> DatasetSpec {
        DatasetSpec {
            name: "t".into(),
            description: String::new(),
            tag_family: TagFamily::Tag36h11,
            tags: vec![super::super::TagSpec {
                id: 0,
                size_m: 0.12,
            }],
            target_id: Some(0),
        }
    }

    #[test]
    fn a_bag_is_named_mcap_and_never_overwritten() {
        let tmp = tempfile::tempdir().unwrap();
        let camera = CameraModel::pinhole(64, 48, 50.0, 50.0, 31.5, 23.5);
        let sensor = SensorYaml::new(&camera, &CameraMount::default(), 15.0, "test");
        let png = ImageFormat::Png;
        let e = BagWriter::create(&tmp.path().join("rec.bag"), &spec(), &sensor, png)
            .unwrap_err()
            .to_string();
        assert!(e.contains("rec.bag") && e.contains(".mcap"), "{e}");
        let bag = tmp.path().join("rec.mcap");
        let mut w = BagWriter::create(&bag, &spec(), &sensor, png).unwrap();
        assert_eq!(w.finish().unwrap(), 0);
        assert!(SidecarYaml::path_for(&bag).exists());
        let e = BagWriter::create(&bag, &spec(), &sensor, png)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("rec.mcap") && e.contains("already exists"),
            "{e}"
        );
    }
}
