//! Recorded camera datasets: what a recording holds and how its frames are read.
//!
//! Three sources share one model (a [`Dataset`]: the camera, its mount, the tags and a stream
//! of [`FrameItem`]s in time order):
//! - [`euroc`]: a folder in the EuRoC/ASL layout (`cam0/data/<timestamp_ns>.png|jpg`,
//!   `cam0/data.csv`, `cam0/sensor.yaml`, optional `groundtruth/`, and `dataset.yaml`); it is
//!   also what `quadboat record` writes;
//! - [`mcap`]: a ROS 2 bag in MCAP with `sensor_msgs/msg/Image` or `CompressedImage` frames
//!   (CDR payloads decoded in [`cdr`]);
//! - [`video`]: a video file read through OpenCV, with a sidecar YAML.
//!
//! A frame that cannot be used (missing or corrupt file, timestamp out of order, unknown
//! encoding) is a [`Skip`] with its place and reason; the stream goes on after it. Frames are
//! read as [`RawFrame`]s whose (costly) image decoding is left to the caller, so that it can
//! run in parallel; [`RawFrame::decode`] does it.
//!
//! Time stamps are integer nanoseconds (`timestamp_ns`), as in EuRoC and ROS.

pub mod annotate;
pub mod bag;
pub mod cdr;
pub mod euroc;
pub mod mcap;
pub mod open_loop;
pub mod replay;
pub mod video;

use crate::perception::apriltag::TagFamily;
use crate::perception::camera::CameraModel;
use crate::perception::error::CameraMount;
use image::GrayImage;
use nalgebra::{Isometry3, Point2, Quaternion, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One tag of a dataset: id and printed size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TagSpec {
    /// Tag id in its family.
    pub id: u32,
    /// Outer edge of the black border, m.
    pub size_m: f64,
}

/// `dataset.yaml`: what a recording looks at.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetSpec {
    /// A short name.
    #[serde(default)]
    pub name: String,
    /// Free text: how it was made.
    #[serde(default)]
    pub description: String,
    /// The tag family.
    pub tag_family: TagFamily,
    /// The tags that may be seen; the first is the tracked target unless `target_id` says.
    pub tags: Vec<TagSpec>,
    /// The id of the tracked target's tag (default: the first of `tags`).
    #[serde(default)]
    pub target_id: Option<u32>,
}

impl DatasetSpec {
    /// The tracked tag's id.
    pub fn target(&self) -> Option<u32> {
        self.target_id.or_else(|| self.tags.first().map(|t| t.id))
    }

    /// The size of tag `id`, m.
    pub fn size_m(&self, id: u32) -> Option<f64> {
        self.tags.iter().find(|t| t.id == id).map(|t| t.size_m)
    }

    /// Checks the fields; `origin` names the file in errors.
    ///
    /// # Errors
    /// [`DatasetError::Invalid`] for no tags, a size that is not a positive length, or a
    /// `target_id` not among the tags.
    pub fn check(&self, origin: &Path) -> Result<(), DatasetError> {
        let invalid = |field: &str, message: String| DatasetError::Invalid {
            file: origin.to_path_buf(),
            field: field.to_string(),
            message,
        };
        if self.tags.is_empty() {
            return Err(invalid(
                "tags",
                "list at least one tag `{id, size_m}`".into(),
            ));
        }
        for (i, t) in self.tags.iter().enumerate() {
            if !(t.size_m.is_finite() && t.size_m > 0.0 && t.size_m < 100.0) {
                return Err(invalid(
                    &format!("tags[{i}].size_m"),
                    format!("{}: expected a size in metres in (0, 100)", t.size_m),
                ));
            }
        }
        if let Some(id) = self.target_id {
            if self.size_m(id).is_none() {
                return Err(invalid(
                    "target_id",
                    format!("tag {id} is not among `tags`; add it there"),
                ));
            }
        }
        Ok(())
    }
}

/// The sidecar YAML of a bag or video (`NAME.yaml` beside `NAME.mcap` or `NAME.mp4`): the
/// fields of `dataset.yaml`, the camera as in `cam0/sensor.yaml` (needed for a video; for a
/// bag, its `CameraInfo` gives the intrinsics and `sensor` the mount), and a video's start
/// time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SidecarYaml {
    /// A short name.
    #[serde(default)]
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The tag family.
    pub tag_family: TagFamily,
    /// The tags.
    pub tags: Vec<TagSpec>,
    /// The tracked tag's id (default: the first of `tags`).
    #[serde(default)]
    pub target_id: Option<u32>,
    /// The camera: intrinsics, distortion, rate and `T_BS`.
    #[serde(default)]
    pub sensor: Option<euroc::SensorYaml>,
    /// Time stamp of a video's first frame, ns (default 0).
    #[serde(default)]
    pub start_time_ns: u64,
}

impl SidecarYaml {
    /// The sidecar of `media` (`x.mcap` -> `x.yaml`).
    pub fn path_for(media: &Path) -> PathBuf {
        media.with_extension("yaml")
    }

    /// Reads and checks the sidecar of `media`.
    ///
    /// # Errors
    /// [`DatasetError`] when it is missing, does not parse or has bad values.
    pub fn load_for(media: &Path) -> Result<Self, DatasetError> {
        Self::load_or(media, None)
    }

    /// The sidecar of `media`, or when it has none, one naming `tag` alone (no camera: a bag
    /// gives it by its CameraInfo).
    ///
    /// # Errors
    /// [`DatasetError`] when the sidecar is missing and no tag is given, or it does not parse
    /// or has bad values.
    pub fn load_or(media: &Path, tag: Option<&TagOption>) -> Result<Self, DatasetError> {
        let path = Self::path_for(media);
        if let (false, Some(tag)) = (path.exists(), tag) {
            let side = Self {
                name: String::new(),
                description: String::new(),
                tag_family: tag.family,
                tags: vec![TagSpec {
                    id: tag.id,
                    size_m: tag.size_m,
                }],
                target_id: Some(tag.id),
                sensor: None,
                start_time_ns: 0,
            };
            side.spec().check(&path)?;
            return Ok(side);
        }
        if !path.exists() {
            return Err(DatasetError::Io {
                file: path,
                message: format!(
                    "missing: {} needs a sidecar YAML naming `tag_family` and `tags` \
                     (and for a video `sensor`), see src/dataset/mod.rs; for a bag, \
                     `--family` and `--tag-size` may stand in for it",
                    media.display()
                ),
            });
        }
        let side: Self = read_yaml(&path)?;
        side.spec().check(&path).map_err(DatasetError::located)?;
        Ok(side)
    }

    /// The `dataset.yaml` part.
    pub fn spec(&self) -> DatasetSpec {
        DatasetSpec {
            name: self.name.clone(),
            description: self.description.clone(),
            tag_family: self.tag_family,
            tags: self.tags.clone(),
            target_id: self.target_id,
        }
    }
}

/// A rigid transform as stored in files: translation (m) and unit quaternion `[w, x, y, z]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseRecord {
    /// Translation, m.
    pub t_m: [f64; 3],
    /// Rotation `[w, x, y, z]`.
    pub q_wxyz: [f64; 4],
}

impl PoseRecord {
    /// From an isometry.
    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        let t = iso.translation.vector;
        let q = iso.rotation;
        Self {
            t_m: [t.x, t.y, t.z],
            q_wxyz: [q.w, q.i, q.j, q.k],
        }
    }

    /// As an isometry (the quaternion normalised); `None` for a zero or non-finite one.
    pub fn to_isometry(&self) -> Option<Isometry3<f64>> {
        let [w, x, y, z] = self.q_wxyz;
        let q = Quaternion::new(w, x, y, z);
        let n = q.norm();
        if !(n.is_finite() && n > 1e-9 && self.t_m.iter().all(|v| v.is_finite())) {
            return None;
        }
        Some(Isometry3::from_parts(
            Translation3::new(self.t_m[0], self.t_m[1], self.t_m[2]),
            UnitQuaternion::from_quaternion(q),
        ))
    }
}

/// Ground truth of one tag in one frame.
#[derive(Debug, Clone, PartialEq)]
#[allow(non_snake_case)]
pub struct TagGroundTruth {
    /// Tag id.
    pub id: u32,
    /// Corners `p0..p3` in AprilTag's order and pixel convention (pixel centres at `+0.5`).
    pub corners_px: [Point2<f64>; 4],
    /// `T_cam_tag`.
    pub T_cam_tag: Isometry3<f64>,
}

/// Ground truth attached to one frame.
#[derive(Debug, Clone, PartialEq, Default)]
#[allow(non_snake_case)]
pub struct FrameTruth {
    /// The body pose in the world at the frame's time, when recorded.
    pub T_world_body: Option<Isometry3<f64>>,
    /// The tags in view (only those recorded; a frame with truth but no tag saw none).
    pub tags: Vec<TagGroundTruth>,
}

/// Writes recorded frames with their ground truth: a dataset folder
/// ([`euroc::EurocWriter`]) or a ROS 2 bag ([`bag::BagWriter`]).
pub trait FrameWriter {
    /// Writes one frame, exposed at `timestamp_ns`, and its ground truth.
    ///
    /// # Errors
    /// [`DatasetError::Io`] naming the file that cannot be written.
    fn write(
        &mut self,
        timestamp_ns: u64,
        image: &GrayImage,
        truth: &FrameTruth,
    ) -> Result<(), DatasetError>;

    /// Writes out what is buffered (and a bag's summary); returns the frames written. Call
    /// it once, after the last frame.
    ///
    /// # Errors
    /// [`DatasetError::Io`] naming the file that cannot be written.
    fn finish(&mut self) -> Result<usize, DatasetError>;
}

/// Where a frame's image is and how it is encoded, before decoding.
#[derive(Debug, Clone)]
pub enum Payload {
    /// A PNG or JPEG file.
    File(PathBuf),
    /// PNG or JPEG bytes (a `CompressedImage`).
    Encoded(Vec<u8>),
    /// Raw pixels of a `sensor_msgs/msg/Image`.
    Raw(cdr::RawImage),
    /// An already decoded image (video).
    Decoded(GrayImage),
}

/// A frame read from a source, not yet decoded.
#[derive(Debug, Clone)]
pub struct RawFrame {
    /// Position in the source, from 0 (skipped entries count).
    pub index: usize,
    /// Capture time, ns.
    pub timestamp_ns: u64,
    /// Where it came from, for messages (file name, or topic and message number).
    pub place: String,
    /// The image.
    pub payload: Payload,
    /// Ground truth, when the dataset has it for this time stamp.
    pub truth: Option<FrameTruth>,
}

/// A decoded frame.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Position in the source, from 0.
    pub index: usize,
    /// Capture time, ns.
    pub timestamp_ns: u64,
    /// Where it came from.
    pub place: String,
    /// The grey image.
    pub image: GrayImage,
    /// Ground truth, when present.
    pub truth: Option<FrameTruth>,
}

/// Why a frame was not used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SkipReason {
    /// The listed image file does not exist or cannot be opened.
    MissingFile,
    /// The image cannot be decoded (corrupt or truncated data).
    CorruptImage,
    /// The time stamp is earlier than the previous frame's.
    UnsortedTimestamp,
    /// The time stamp equals the previous frame's.
    DuplicateTimestamp,
    /// The pixel encoding or compression format is not supported.
    UnknownEncoding,
    /// A line of an index or ground-truth file cannot be parsed.
    BadRecord,
    /// A message could not be decoded or a frame not be read from the container.
    BadMessage,
    /// The image (by its header) or its file is larger than any camera's frame: not decoded.
    TooLarge,
}

impl SkipReason {
    /// The snake-case name used in `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            Self::MissingFile => "missing_file",
            Self::CorruptImage => "corrupt_image",
            Self::UnsortedTimestamp => "unsorted_timestamp",
            Self::DuplicateTimestamp => "duplicate_timestamp",
            Self::UnknownEncoding => "unknown_encoding",
            Self::BadRecord => "bad_record",
            Self::BadMessage => "bad_message",
            Self::TooLarge => "too_large",
        }
    }
}

/// A frame (or index line, or message) that was not used, with where and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Skip {
    /// Position in the source, when it has one.
    pub index: Option<usize>,
    /// Its time stamp, when known, ns.
    pub timestamp_ns: Option<u64>,
    /// File and line, or topic and message.
    pub place: String,
    /// The reason.
    pub reason: SkipReason,
    /// What exactly went wrong and how to fix it.
    pub detail: String,
}

/// One item of a frame stream.
#[derive(Debug, Clone)]
pub enum FrameItem {
    /// A frame to decode.
    Frame(RawFrame),
    /// An entry that was skipped.
    Skip(Skip),
}

/// An error that stops a dataset from being read at all.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A file or folder cannot be read.
    #[error("{}: {message}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// What went wrong and the fix.
        message: String,
    },
    /// A YAML file does not parse.
    #[error("{}{}: {message}", file.display(), location.map_or(String::new(), |(l, c)| format!(":{l}:{c}")))]
    Yaml {
        /// The file.
        file: PathBuf,
        /// Line and column, from 1.
        location: Option<(usize, usize)>,
        /// The parser's message.
        message: String,
    },
    /// A field has a bad value.
    #[error("{}: field `{field}`: {message}", file.display())]
    Invalid {
        /// The file.
        file: PathBuf,
        /// The field.
        field: String,
        /// What is wrong and the fix.
        message: String,
    },
    /// The container has no usable image stream.
    #[error("{}: {message}", file.display())]
    NoImages {
        /// The file.
        file: PathBuf,
        /// Which streams there are, and how to choose one.
        message: String,
    },
}

impl DatasetError {
    /// An [`DatasetError::Invalid`] of a YAML file given the line and column of its field,
    /// when the field is written there (read again from the file); any other error as it is.
    pub fn located(self) -> Self {
        let Self::Invalid {
            file,
            field,
            message,
        } = self
        else {
            return self;
        };
        let found = crate::config::read_text(&file)
            .ok()
            .and_then(|text| crate::config::locate_field(&text, &field));
        match found {
            Some(location) => Self::Yaml {
                file,
                location: Some(location),
                message: format!("field `{field}`: {message}"),
            },
            None => Self::Invalid {
                file,
                field,
                message,
            },
        }
    }
}

/// A dataset opened for reading: what it looks at and its frames.
pub struct Dataset {
    /// The path it was opened from.
    pub path: PathBuf,
    /// `euroc`, `mcap` or `video`.
    pub kind: &'static str,
    /// The camera's intrinsics and distortion.
    pub camera: CameraModel,
    /// `T_body_cam`.
    pub mount: CameraMount,
    /// Nominal frame rate, Hz, when the source states it.
    pub rate_hz: Option<f64>,
    /// The tags.
    pub spec: DatasetSpec,
    /// How many entries the stream will give, when known (for progress).
    pub expected_entries: Option<usize>,
    /// The frames and skipped entries, in source order.
    pub frames: Box<dyn Iterator<Item = FrameItem> + Send>,
}

impl std::fmt::Debug for Dataset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Dataset")
            .field("path", &self.path)
            .field("kind", &self.kind)
            .field("camera", &self.camera)
            .field("spec", &self.spec)
            .finish_non_exhaustive()
    }
}

/// Options for opening a dataset.
#[derive(Debug, Clone, Default)]
pub struct OpenOptions {
    /// The image topic of a bag (default: the only image topic, or an error listing them).
    pub topic: Option<String>,
    /// The tag to look for in a bag or video that has no sidecar YAML (a sidecar, when
    /// there is one, names the tags).
    pub tag: Option<TagOption>,
}

/// The tag of a bag or video without a sidecar: `replay --family F --tag-size S [--tag-id I]`.
#[derive(Debug, Clone, PartialEq)]
pub struct TagOption {
    /// Its family.
    pub family: TagFamily,
    /// Its id.
    pub id: u32,
    /// Outer edge of the black border, m.
    pub size_m: f64,
}

/// Opens a dataset: a folder (EuRoC layout), a `.mcap` file, or any other file as a video.
///
/// # Errors
/// [`DatasetError`] when the dataset cannot be read at all (see each source).
pub fn open(path: &Path, options: &OpenOptions) -> Result<Dataset, DatasetError> {
    if path.is_dir() {
        euroc::open(path)
    } else if !path.exists() {
        Err(DatasetError::Io {
            file: path.to_path_buf(),
            message: "no such file or folder; give a dataset folder, a .mcap bag or a video".into(),
        })
    } else if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
    {
        mcap::open(path, options)
    } else {
        video::open(path, options)
    }
}

/// Orders a stream by time: frames whose time stamp is not after the previous frame's become
/// [`Skip`]s (duplicate or unsorted), so the estimator sees time going forward.
pub(crate) struct TimeOrder<I> {
    inner: I,
    last_ns: Option<u64>,
}

impl<I: Iterator<Item = FrameItem>> TimeOrder<I> {
    pub(crate) fn new(inner: I) -> Self {
        Self {
            inner,
            last_ns: None,
        }
    }
}

impl<I: Iterator<Item = FrameItem>> Iterator for TimeOrder<I> {
    type Item = FrameItem;

    fn next(&mut self) -> Option<FrameItem> {
        let item = self.inner.next()?;
        let FrameItem::Frame(f) = item else {
            return Some(item);
        };
        match self.last_ns {
            Some(last) if f.timestamp_ns <= last => {
                let (reason, what) = if f.timestamp_ns == last {
                    (SkipReason::DuplicateTimestamp, "equals")
                } else {
                    (SkipReason::UnsortedTimestamp, "is before")
                };
                Some(FrameItem::Skip(Skip {
                    index: Some(f.index),
                    timestamp_ns: Some(f.timestamp_ns),
                    place: f.place,
                    reason,
                    detail: format!(
                        "time stamp {} ns {what} the previous frame's ({last} ns); \
                         frames must be listed in increasing time",
                        f.timestamp_ns
                    ),
                }))
            }
            _ => {
                self.last_ns = Some(f.timestamp_ns);
                Some(FrameItem::Frame(f))
            }
        }
    }
}

/// The largest image side decoded, px: a camera file or mission camera allows at most 4096 px
/// a side, so a larger image cannot match its camera, and it is refused from its header
/// before any decoding (a small PNG can claim 20000 x 20000 px, 1.5 GB decoded).
pub const MAX_IMAGE_SIDE_PX: u32 = crate::perception::camera::MAX_CAMERA_SIDE_PX;

/// The largest image file read, bytes (a 4096 x 4096 PNG of noise is about 17 MB).
pub const MAX_IMAGE_FILE_BYTES: u64 = 64 << 20;

/// Decodes PNG or JPEG bytes to grey; the error names the problem.
pub(crate) fn decode_encoded(bytes: &[u8]) -> Result<GrayImage, (SkipReason, String)> {
    let format = image::guess_format(bytes).map_err(|_| {
        (
            SkipReason::UnknownEncoding,
            "not PNG or JPEG data (unrecognised header)".to_string(),
        )
    })?;
    if !matches!(format, image::ImageFormat::Png | image::ImageFormat::Jpeg) {
        return Err((
            SkipReason::UnknownEncoding,
            format!("{format:?} images are not supported; use PNG or JPEG"),
        ));
    }
    let (width, height) = image::ImageReader::with_format(std::io::Cursor::new(bytes), format)
        .into_dimensions()
        .map_err(|e| {
            (
                SkipReason::CorruptImage,
                format!("cannot read the {format:?} header: {e} (corrupt or truncated)"),
            )
        })?;
    if width > MAX_IMAGE_SIDE_PX || height > MAX_IMAGE_SIDE_PX {
        return Err((
            SkipReason::TooLarge,
            format!(
                "the {format:?} header says {width} x {height} px, more than the \
                 {MAX_IMAGE_SIDE_PX} px a side of any camera; not decoded"
            ),
        ));
    }
    let img = image::load_from_memory_with_format(bytes, format).map_err(|e| {
        (
            SkipReason::CorruptImage,
            format!("cannot decode the {format:?} data: {e} (corrupt or truncated)"),
        )
    })?;
    let gray = img.to_luma8();
    if gray.width() == 0 || gray.height() == 0 {
        return Err((SkipReason::CorruptImage, "the image has zero size".into()));
    }
    Ok(gray)
}

/// The bytes of an image file, refused unread when larger than [`MAX_IMAGE_FILE_BYTES`].
fn read_image_file(path: &Path) -> Result<Vec<u8>, (SkipReason, String)> {
    let missing = |e: std::io::Error| {
        (
            SkipReason::MissingFile,
            format!("cannot read {}: {e}", path.display()),
        )
    };
    let size = std::fs::metadata(path).map_err(missing)?.len();
    if size > MAX_IMAGE_FILE_BYTES {
        return Err((
            SkipReason::TooLarge,
            format!(
                "{} is {size} bytes, more than the {MAX_IMAGE_FILE_BYTES} an image file may \
                 have; not read",
                path.display()
            ),
        ));
    }
    std::fs::read(path).map_err(missing)
}

/// Reads a PNG or JPEG file as grey, with the limits every frame has: a file over
/// [`MAX_IMAGE_FILE_BYTES`] is not read, and an image whose header says more than
/// [`MAX_IMAGE_SIDE_PX`] a side is not decoded.
///
/// # Errors
/// The reason and what exactly went wrong.
pub fn read_image(path: &Path) -> Result<GrayImage, (SkipReason, String)> {
    read_image_file(path).and_then(|b| decode_encoded(&b))
}

impl RawFrame {
    /// Decodes the image to grey.
    ///
    /// # Errors
    /// A [`Skip`] naming the frame and why: missing file, corrupt data, unknown encoding.
    pub fn decode(self) -> Result<Frame, Skip> {
        let result = match self.payload {
            Payload::File(ref path) => read_image(path),
            Payload::Encoded(ref bytes) => decode_encoded(bytes),
            Payload::Raw(ref raw) => raw.to_gray(),
            Payload::Decoded(ref img) => Ok(img.clone()),
        };
        match result {
            Ok(image) => Ok(Frame {
                index: self.index,
                timestamp_ns: self.timestamp_ns,
                place: self.place,
                image,
                truth: self.truth,
            }),
            Err((reason, detail)) => Err(Skip {
                index: Some(self.index),
                timestamp_ns: Some(self.timestamp_ns),
                place: self.place,
                reason,
                detail,
            }),
        }
    }
}

/// Reads a YAML file into `T`, with the file, line and column in errors.
pub(crate) fn read_yaml<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, DatasetError> {
    let text = crate::config::read_text(path).map_err(|e| match e {
        crate::config::ConfigError::Parse {
            line,
            column,
            message,
            ..
        } => DatasetError::Yaml {
            file: path.to_path_buf(),
            location: line.zip(column),
            message,
        },
        crate::config::ConfigError::Io { source, .. } => DatasetError::Io {
            file: path.to_path_buf(),
            message: format!("cannot read: {source}"),
        },
        other => DatasetError::Io {
            file: path.to_path_buf(),
            message: other.to_string(),
        },
    })?;
    if let Some((line, column, message)) = crate::config::flow_nesting_error(&text) {
        return Err(DatasetError::Yaml {
            file: path.to_path_buf(),
            location: Some((line, column)),
            message,
        });
    }
    let value: T = serde_yaml::from_str(&text).map_err(|e| DatasetError::Yaml {
        file: path.to_path_buf(),
        location: e.location().map(|l| (l.line(), l.column())),
        message: crate::config::shortened(&e.to_string()),
    })?;
    let tree: serde_yaml::Value = serde_yaml::from_str(&text).unwrap_or_default();
    match crate::config::number_error_in(&tree) {
        Some(e) => Err(DatasetError::Yaml {
            file: path.to_path_buf(),
            location: crate::config::locate_field(&text, &e.field),
            message: e.to_string(),
        }),
        None => Ok(value),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_yaml_file_with_a_non_finite_number_is_refused_at_its_line() {
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct Tag {
            id: u32,
            size_m: f64,
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("tags.yaml");
        std::fs::write(&path, "id: 3\nsize_m: .nan\n").unwrap();
        match read_yaml::<Tag>(&path) {
            Err(DatasetError::Yaml {
                location, message, ..
            }) => {
                assert_eq!(location, Some((2, 1)));
                assert!(message.contains("`size_m` = NaN"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        std::fs::write(&path, "id: 3\nsize_m: 0.1\n").unwrap();
        assert!(read_yaml::<Tag>(&path).is_ok());
    }

    fn raw(index: usize, t: u64) -> FrameItem {
        FrameItem::Frame(RawFrame {
            index,
            timestamp_ns: t,
            place: format!("f{index}"),
            payload: Payload::Decoded(GrayImage::new(1, 1)),
            truth: None,
        })
    }

    #[test]
    fn time_order_skips_duplicates_and_going_back() {
        let items = vec![raw(0, 10), raw(1, 20), raw(2, 20), raw(3, 15), raw(4, 30)];
        let out: Vec<_> = TimeOrder::new(items.into_iter()).collect();
        let kinds: Vec<_> = out
            .iter()
            .map(|i| match i {
                FrameItem::Frame(f) => format!("ok{}", f.index),
                FrameItem::Skip(s) => s.reason.name().to_string(),
            })
            .collect();
        assert_eq!(
            kinds,
            [
                "ok0",
                "ok1",
                "duplicate_timestamp",
                "unsorted_timestamp",
                "ok4"
            ]
        );
    }

    #[test]
    fn pose_record_round_trip() {
        let iso = Isometry3::from_parts(
            Translation3::new(0.1, -0.2, 1.5),
            UnitQuaternion::from_euler_angles(0.1, 0.2, -0.3),
        );
        let back = PoseRecord::from_isometry(&iso).to_isometry().unwrap();
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-15);
        assert!(back.rotation.angle_to(&iso.rotation) < 1e-12);
        let zero = PoseRecord {
            t_m: [0.0; 3],
            q_wxyz: [0.0; 4],
        };
        assert!(zero.to_isometry().is_none());
    }

    #[test]
    fn decode_reports_corrupt_and_unknown() {
        let (r, _) = decode_encoded(b"hello world, not an image").unwrap_err();
        assert_eq!(r, SkipReason::UnknownEncoding);
        let mut png = Vec::new();
        image::DynamicImage::ImageLuma8(GrayImage::new(8, 8))
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        let (r, _) = decode_encoded(&png[..png.len() / 2]).unwrap_err();
        assert_eq!(r, SkipReason::CorruptImage);
        assert_eq!(decode_encoded(&png).unwrap().dimensions(), (8, 8));
    }

    /// CRC-32 (ISO-HDLC, as PNG chunks use), bit by bit.
    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = 0xFFFF_FFFFu32;
        for b in bytes {
            c ^= u32::from(*b);
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }

    /// A PNG whose header claims 20000 x 20000 px (its data is the 8 x 8 image's) is refused
    /// from the header as too large, not decoded (decoding would find it corrupt); the
    /// largest side allowed still goes on to the decoder.
    #[test]
    fn an_image_larger_than_any_camera_is_refused_from_its_header() {
        assert_eq!(crc32(b"IEND"), 0xAE42_6082);
        let mut png = Vec::new();
        image::DynamicImage::ImageLuma8(GrayImage::new(8, 8))
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        let claim = |w: u32, h: u32| {
            let mut p = png.clone();
            // Signature (8), IHDR length (4), "IHDR" (4), then width and height.
            p[16..20].copy_from_slice(&w.to_be_bytes());
            p[20..24].copy_from_slice(&h.to_be_bytes());
            let crc = crc32(&p[12..29]);
            p[29..33].copy_from_slice(&crc.to_be_bytes());
            p
        };
        let (r, detail) = decode_encoded(&claim(20_000, 20_000)).unwrap_err();
        assert_eq!(r, SkipReason::TooLarge, "{detail}");
        assert!(detail.contains("20000 x 20000"), "{detail}");
        let (r, detail) = decode_encoded(&claim(MAX_IMAGE_SIDE_PX, 8)).unwrap_err();
        assert_eq!(r, SkipReason::CorruptImage, "{detail}");
    }
}
