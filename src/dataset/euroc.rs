//! The EuRoC/ASL folder layout: reading it, and writing it (for `quadboat record`).
//!
//! ```text
//! DATASET/
//!   dataset.yaml               tag family, tags {id, size_m}, optional target_id
//!   cam0/sensor.yaml           T_BS (camera-to-body, 4x4 row-major), rate_hz, resolution,
//!                              camera_model: pinhole, intrinsics [fu, fv, cu, cv],
//!                              distortion_model: radial-tangential,
//!                              distortion_coefficients [k1, k2, p1, p2(, k3)]
//!   cam0/data.csv              #timestamp [ns],filename
//!   cam0/data/<timestamp>.png|jpg
//!   groundtruth/data.csv       optional: #timestamp [ns],p_x [m],p_y [m],p_z [m],q_w,q_x,q_y,q_z
//!                              (T_world_body at the frame times; extra columns ignored)
//!   groundtruth/tags.csv       optional: #timestamp [ns],id,p0_x [px],p0_y [px],...,p3_y [px],
//!                              t_x [m],t_y [m],t_z [m],q_w,q_x,q_y,q_z (T_cam_tag), one row
//!                              per tag in view
//! ```
//!
//! `T_BS` maps camera (sensor) coordinates to body coordinates, `p_body = T_BS * p_cam`, as in
//! EuRoC; the intrinsics use OpenCV's pixel convention (first pixel centre at 0), the tag
//! corners AprilTag's (first pixel centre at 0.5). Ground truth is matched to frames by exact
//! time stamp. When `groundtruth/tags.csv` exists every frame has tag truth: a frame without a
//! row saw no tag. Without `cam0/data.csv` the images in `cam0/data/` are taken in name order,
//! their names being their time stamps.

use super::{
    read_yaml, DatasetError, DatasetSpec, FrameItem, FrameTruth, FrameWriter, Payload, PoseRecord,
    RawFrame, Skip, SkipReason, TagGroundTruth, TimeOrder,
};
use crate::perception::camera::{CameraModel, Distortion};
use crate::perception::error::CameraMount;
use image::GrayImage;
use nalgebra::{Isometry3, Matrix3, Point2, Rotation3, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A 4x4 matrix as EuRoC writes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Matrix4Yaml {
    /// Always 4.
    pub cols: usize,
    /// Always 4.
    pub rows: usize,
    /// Row-major entries.
    pub data: Vec<f64>,
}

/// `cam0/sensor.yaml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct SensorYaml {
    /// `camera`.
    #[serde(default)]
    pub sensor_type: String,
    /// Free text.
    #[serde(default)]
    pub comment: String,
    /// Camera-to-body transform, `p_body = T_BS * p_cam`.
    pub T_BS: Matrix4Yaml,
    /// Frame rate, Hz.
    pub rate_hz: f64,
    /// `[width, height]`, px.
    pub resolution: [u32; 2],
    /// Only `pinhole`.
    #[serde(default = "pinhole")]
    pub camera_model: String,
    /// `[fu, fv, cu, cv]`, px.
    pub intrinsics: [f64; 4],
    /// Only `radial-tangential` (OpenCV's plumb bob).
    #[serde(default = "radtan")]
    pub distortion_model: String,
    /// `[k1, k2, p1, p2]` or with `k3`.
    #[serde(default)]
    pub distortion_coefficients: Vec<f64>,
}

fn pinhole() -> String {
    "pinhole".into()
}

fn radtan() -> String {
    "radial-tangential".into()
}

impl SensorYaml {
    /// Reads and checks a `cam0/sensor.yaml`.
    ///
    /// # Errors
    /// [`DatasetError`] naming the file, the line and column or the field.
    pub fn load(path: &Path) -> Result<Self, DatasetError> {
        read_yaml(path)
    }

    /// The sensor file of a camera model, mount and rate.
    pub fn new(camera: &CameraModel, mount: &CameraMount, rate_hz: f64, comment: &str) -> Self {
        let m = mount.T_body_cam.to_homogeneous();
        let d = camera.distortion.as_array();
        Self {
            sensor_type: "camera".into(),
            comment: comment.into(),
            T_BS: Matrix4Yaml {
                cols: 4,
                rows: 4,
                data: (0..16).map(|i| m[(i / 4, i % 4)]).collect(),
            },
            rate_hz,
            resolution: [camera.width, camera.height],
            camera_model: pinhole(),
            intrinsics: [camera.fx, camera.fy, camera.cx, camera.cy],
            distortion_model: radtan(),
            distortion_coefficients: if d[4] == 0.0 {
                d[..4].to_vec()
            } else {
                d.to_vec()
            },
        }
    }

    /// The camera model and mount; `origin` names the file in errors.
    ///
    /// # Errors
    /// [`DatasetError::Invalid`] naming the field: an unsupported model, a `T_BS` that is not
    /// 4x4 or whose rotation is not orthonormal, bad intrinsics or distortion.
    pub fn to_camera(&self, origin: &Path) -> Result<(CameraModel, CameraMount), DatasetError> {
        let invalid = |field: &str, message: String| DatasetError::Invalid {
            file: origin.to_path_buf(),
            field: field.into(),
            message,
        };
        if self.camera_model != "pinhole" {
            return Err(invalid(
                "camera_model",
                format!("`{}`: only `pinhole` is supported", self.camera_model),
            ));
        }
        if self.distortion_model != "radial-tangential" {
            return Err(invalid(
                "distortion_model",
                format!(
                    "`{}`: only `radial-tangential` is supported",
                    self.distortion_model
                ),
            ));
        }
        let distortion = Distortion::from_coefficients(&self.distortion_coefficients)
            .map_err(|m| invalid("distortion_coefficients", m))?;
        let [fx, fy, cx, cy] = self.intrinsics;
        let [w, h] = self.resolution;
        let mut camera = CameraModel::pinhole(w, h, fx, fy, cx, cy);
        camera.distortion = distortion;
        crate::config::Validate::validate(&camera)
            .map_err(|e| invalid("intrinsics", e.to_string()))?;
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= MAX_RATE_HZ) {
            return Err(invalid(
                "rate_hz",
                format!("{}: expected a rate in (0, {MAX_RATE_HZ}] Hz", self.rate_hz),
            ));
        }
        let t = &self.T_BS;
        if t.cols != 4 || t.rows != 4 || t.data.len() != 16 {
            return Err(invalid(
                "T_BS",
                format!(
                    "{}x{} with {} entries: expected a 4x4 matrix, 16 entries row by row",
                    t.rows,
                    t.cols,
                    t.data.len()
                ),
            ));
        }
        let d = &t.data;
        let r = Matrix3::new(d[0], d[1], d[2], d[4], d[5], d[6], d[8], d[9], d[10]);
        let ortho = (r.transpose() * r - Matrix3::identity()).abs().max();
        if !(ortho < 1e-4 && (r.determinant() - 1.0).abs() < 1e-4) {
            return Err(invalid(
                "T_BS",
                "its rotation part is not a rotation (orthonormal, determinant 1)".into(),
            ));
        }
        if [d[3], d[7], d[11]]
            .iter()
            .any(|t| t.abs() > MAX_MOUNT_OFFSET_M)
        {
            return Err(invalid(
                "T_BS",
                format!(
                    "its translation is more than {MAX_MOUNT_OFFSET_M} m from the body: give \
                     the camera's position on the vehicle, in metres"
                ),
            ));
        }
        if d[12..15].iter().any(|&v| v != 0.0) || d[15] != 1.0 {
            return Err(invalid("T_BS", "the last row must be [0, 0, 0, 1]".into()));
        }
        // Shepperd's closed form, normalised: within the 1e-4 checked above, the nearest
        // unit quaternion. (nalgebra's iterative `Rotation3::from_matrix` from the identity
        // never ends for a half turn that is slightly off, such as this mount's.)
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
        let rotation = UnitQuaternion::new_normalize(q.into_inner());
        let mount = CameraMount {
            T_body_cam: Isometry3::from_parts(Translation3::new(d[3], d[7], d[11]), rotation),
        };
        Ok((camera, mount))
    }
}

/// Splits a CSV data line into trimmed fields; `None` for a comment or blank line.
fn fields(line: &str) -> Option<Vec<&str>> {
    let line = line.trim();
    if line.is_empty() || line.starts_with('#') {
        return None;
    }
    Some(line.split(',').map(str::trim).collect())
}

fn bad_record(place: String, detail: String) -> Skip {
    Skip {
        index: None,
        timestamp_ns: None,
        place,
        reason: SkipReason::BadRecord,
        detail,
    }
}

fn parse_f64s(parts: &[&str], place: &str) -> Result<Vec<f64>, Skip> {
    parts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            p.parse::<f64>().map_err(|_| {
                bad_record(
                    format!("{place} column {}", i + 1),
                    format!("`{p}` is not a number"),
                )
            })
        })
        .collect()
}

fn parse_timestamp(s: &str, place: &str) -> Result<u64, Skip> {
    s.parse::<u64>().map_err(|_| {
        bad_record(
            format!("{place} column 1"),
            format!("`{s}` is not a time stamp in integer nanoseconds"),
        )
    })
}

/// The ground truth files of a folder, by time stamp, plus the lines that did not parse.
#[derive(Debug, Default)]
struct GroundTruth {
    body: BTreeMap<u64, Isometry3<f64>>,
    tags: Option<BTreeMap<u64, Vec<TagGroundTruth>>>,
    bad: Vec<Skip>,
}

impl GroundTruth {
    fn read(dir: &Path) -> Result<Self, DatasetError> {
        let mut gt = Self::default();
        let body_path = dir.join("groundtruth/data.csv");
        if let Some(text) = read_optional(&body_path)? {
            for (n, line) in text.lines().enumerate() {
                let place = format!("groundtruth/data.csv:{}", n + 1);
                let Some(parts) = fields(line) else { continue };
                if parts.len() < 8 {
                    gt.bad.push(bad_record(
                        place,
                        format!(
                            "{} columns: expected timestamp, p_x, p_y, p_z, q_w, q_x, q_y, q_z",
                            parts.len()
                        ),
                    ));
                    continue;
                }
                let row = parse_timestamp(parts[0], &place)
                    .and_then(|t| Ok((t, parse_f64s(&parts[1..8], &place)?)));
                match row {
                    Ok((t, v)) => {
                        let pose = PoseRecord {
                            t_m: [v[0], v[1], v[2]],
                            q_wxyz: [v[3], v[4], v[5], v[6]],
                        };
                        match pose.to_isometry() {
                            Some(iso) => {
                                gt.body.insert(t, iso);
                            }
                            None => gt.bad.push(bad_record(
                                place,
                                "the quaternion is zero or a value is not finite".into(),
                            )),
                        }
                    }
                    Err(s) => gt.bad.push(s),
                }
            }
        }
        let tags_path = dir.join("groundtruth/tags.csv");
        if let Some(text) = read_optional(&tags_path)? {
            let mut tags: BTreeMap<u64, Vec<TagGroundTruth>> = BTreeMap::new();
            for (n, line) in text.lines().enumerate() {
                let place = format!("groundtruth/tags.csv:{}", n + 1);
                let Some(parts) = fields(line) else { continue };
                if parts.len() != 17 {
                    gt.bad.push(bad_record(
                        place,
                        format!(
                            "{} columns: expected timestamp, id, 8 corner coordinates, t_x, \
                             t_y, t_z, q_w, q_x, q_y, q_z (17)",
                            parts.len()
                        ),
                    ));
                    continue;
                }
                let row = (|| {
                    let t = parse_timestamp(parts[0], &place)?;
                    let id = parts[1].parse::<u32>().map_err(|_| {
                        bad_record(
                            format!("{place} column 2"),
                            format!("`{}` is not a tag id", parts[1]),
                        )
                    })?;
                    let v = parse_f64s(&parts[2..], &place)?;
                    let pose = PoseRecord {
                        t_m: [v[8], v[9], v[10]],
                        q_wxyz: [v[11], v[12], v[13], v[14]],
                    }
                    .to_isometry()
                    .ok_or_else(|| {
                        bad_record(
                            place.clone(),
                            "the quaternion is zero or a value is not finite".into(),
                        )
                    })?;
                    let corners = [0, 1, 2, 3].map(|i| Point2::new(v[2 * i], v[2 * i + 1]));
                    Ok::<_, Skip>((
                        t,
                        TagGroundTruth {
                            id,
                            corners_px: corners,
                            T_cam_tag: pose,
                        },
                    ))
                })();
                match row {
                    Ok((t, tag)) => tags.entry(t).or_default().push(tag),
                    Err(s) => gt.bad.push(s),
                }
            }
            gt.tags = Some(tags);
        }
        Ok(gt)
    }

    fn at(&self, t: u64) -> Option<FrameTruth> {
        let body = self.body.get(&t).copied();
        let tags = self
            .tags
            .as_ref()
            .map(|m| m.get(&t).cloned().unwrap_or_default());
        if body.is_none() && tags.is_none() {
            return None;
        }
        Some(FrameTruth {
            T_world_body: body,
            tags: tags.unwrap_or_default(),
        })
    }
}

/// The fastest camera rate a sensor file may give, Hz.
pub const MAX_RATE_HZ: f64 = 1000.0;

/// The farthest a camera may be mounted from the body origin, m.
pub const MAX_MOUNT_OFFSET_M: f64 = 100.0;

/// The largest CSV (image index, ground truth) of a dataset folder read: 256 MiB, some
/// five million lines.
pub const MAX_CSV_FILE_BYTES: u64 = 256 << 20;

fn read_optional(path: &Path) -> Result<Option<String>, DatasetError> {
    use crate::config::{byte_size, read_capped, CappedReadError};
    let io = |message: String| DatasetError::Io {
        file: path.to_path_buf(),
        message,
    };
    match read_capped(path, MAX_CSV_FILE_BYTES) {
        Ok(bytes) => String::from_utf8(bytes)
            .map(Some)
            .map_err(|e| io(format!("not UTF-8 text: {}", e.utf8_error()))),
        Err(CappedReadError::Io(e)) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(CappedReadError::TooLarge { limit }) => Err(io(format!(
            "larger than the {} a dataset CSV may be; split the recording into several datasets",
            byte_size(limit)
        ))),
        Err(CappedReadError::Io(e)) => Err(io(format!("cannot read: {e}"))),
    }
}

/// One line of the image index: time stamp, image path, place for messages.
type IndexEntry = Result<(u64, PathBuf, String), Skip>;

/// Index entries of `cam0/data.csv` (or of the folder listing), with their bad lines.
fn read_index(dir: &Path) -> Result<Vec<IndexEntry>, DatasetError> {
    let data_dir = dir.join("cam0/data");
    let index_path = dir.join("cam0/data.csv");
    if let Some(text) = read_optional(&index_path)? {
        let mut out = Vec::new();
        for (n, line) in text.lines().enumerate() {
            let place = format!("cam0/data.csv:{}", n + 1);
            let Some(parts) = fields(line) else { continue };
            if parts.len() != 2 {
                out.push(Err(bad_record(
                    place,
                    format!(
                        "{} columns: expected `timestamp [ns],filename`",
                        parts.len()
                    ),
                )));
                continue;
            }
            out.push(
                parse_timestamp(parts[0], &place)
                    .and_then(|t| inside_data_dir(parts[1], &place).map(|_| t))
                    .map(|t| {
                        (
                            t,
                            data_dir.join(parts[1]),
                            format!("cam0/data/{}", parts[1]),
                        )
                    }),
            );
        }
        return Ok(out);
    }
    let listing = std::fs::read_dir(&data_dir).map_err(|e| DatasetError::Io {
        file: data_dir.clone(),
        message: format!(
            "cannot list the images ({e}); a dataset folder needs cam0/data.csv or cam0/data/"
        ),
    })?;
    let names: Vec<String> = listing
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| {
            let l = n.to_ascii_lowercase();
            l.ends_with(".png") || l.ends_with(".jpg") || l.ends_with(".jpeg")
        })
        .collect();
    let mut entries: Vec<IndexEntry> = names
        .into_iter()
        .map(|n| {
            let place = format!("cam0/data/{n}");
            let stem = n.split('.').next().unwrap_or_default().to_string();
            stem.parse::<u64>()
                .map(|t| (t, data_dir.join(&n), place.clone()))
                .map_err(|_| {
                    bad_record(
                        place,
                        "the file name is not a time stamp in nanoseconds; list it in \
                         cam0/data.csv"
                            .into(),
                    )
                })
        })
        .collect();
    // In time order: names of time stamps with different numbers of digits do not sort as
    // text (`999.png` after `1000.png`). Names that are not time stamps come first, by name.
    entries.sort_by(|a, b| match (a, b) {
        (Ok(x), Ok(y)) => x.0.cmp(&y.0).then_with(|| x.2.cmp(&y.2)),
        (Err(x), Err(y)) => x.place.cmp(&y.place),
        (Err(_), Ok(_)) => std::cmp::Ordering::Less,
        (Ok(_), Err(_)) => std::cmp::Ordering::Greater,
    });
    Ok(entries)
}

/// Checks that an index entry's file name stays inside `cam0/data/`: a relative path of
/// normal components only (no `..`, no root, no drive).
fn inside_data_dir(name: &str, place: &str) -> Result<(), Skip> {
    use std::path::Component;
    let path = Path::new(name);
    let normal = path.components().all(|c| matches!(c, Component::Normal(_)));
    if normal && path.components().next().is_some() {
        Ok(())
    } else {
        Err(bad_record(
            place.to_string(),
            format!(
                "the file name `{name}` leaves cam0/data/: name an image inside the dataset's \
                 cam0/data/ folder, relative to it"
            ),
        ))
    }
}

/// Opens a folder dataset.
///
/// # Errors
/// [`DatasetError`] for a missing or invalid `dataset.yaml` or `cam0/sensor.yaml`, or no
/// image index at all. Bad index or ground-truth lines, missing images and out-of-order time
/// stamps are [`Skip`]s in the stream instead.
pub fn open(dir: &Path) -> Result<super::Dataset, DatasetError> {
    let spec_path = dir.join("dataset.yaml");
    let spec: DatasetSpec = read_yaml(&spec_path)?;
    spec.check(&spec_path).map_err(DatasetError::located)?;
    let sensor_path = dir.join("cam0/sensor.yaml");
    let sensor: SensorYaml = read_yaml(&sensor_path)?;
    let (camera, mount) = sensor
        .to_camera(&sensor_path)
        .map_err(DatasetError::located)?;
    let truth = GroundTruth::read(dir)?;
    let index = read_index(dir)?;
    let bad_truth = truth.bad.clone();
    let expected = index.len() + bad_truth.len();
    let items = index
        .into_iter()
        .enumerate()
        .map(move |(i, entry)| match entry {
            Ok((t, path, place)) => FrameItem::Frame(RawFrame {
                index: i,
                timestamp_ns: t,
                place,
                payload: Payload::File(path),
                truth: truth.at(t),
            }),
            Err(mut skip) => {
                skip.index = Some(i);
                FrameItem::Skip(skip)
            }
        });
    let frames = bad_truth.into_iter().map(FrameItem::Skip).chain(items);
    Ok(super::Dataset {
        path: dir.to_path_buf(),
        kind: "euroc",
        camera,
        mount,
        rate_hz: Some(sensor.rate_hz),
        spec,
        expected_entries: Some(expected),
        frames: Box::new(TimeOrder::new(frames)),
    })
}

/// Image file format of a written dataset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    /// Lossless PNG.
    Png,
    /// JPEG at a quality 1-100.
    Jpeg(u8),
}

/// Writes a folder dataset frame by frame.
#[derive(Debug)]
pub struct EurocWriter {
    dir: PathBuf,
    format: ImageFormat,
    index: std::io::BufWriter<std::fs::File>,
    body: std::io::BufWriter<std::fs::File>,
    tags: std::io::BufWriter<std::fs::File>,
    frames: usize,
}

fn io_err(file: &Path) -> impl Fn(std::io::Error) -> DatasetError + '_ {
    move |e| DatasetError::Io {
        file: file.to_path_buf(),
        message: format!("cannot write: {e}"),
    }
}

fn create(path: &Path) -> Result<std::io::BufWriter<std::fs::File>, DatasetError> {
    std::fs::File::create(path)
        .map(std::io::BufWriter::new)
        .map_err(io_err(path))
}

impl EurocWriter {
    /// Creates the folder layout (the folder may exist but must not hold a dataset) and writes
    /// `dataset.yaml` and `cam0/sensor.yaml`.
    ///
    /// # Errors
    /// [`DatasetError::Io`] when a file cannot be written or `dir` already holds a dataset.
    pub fn create(
        dir: &Path,
        spec: &DatasetSpec,
        sensor: &SensorYaml,
        format: ImageFormat,
    ) -> Result<Self, DatasetError> {
        if dir.join("cam0/data.csv").exists() {
            return Err(DatasetError::Io {
                file: dir.to_path_buf(),
                message: "already holds a dataset (cam0/data.csv); choose another --out".into(),
            });
        }
        for sub in ["cam0/data", "groundtruth"] {
            let p = dir.join(sub);
            std::fs::create_dir_all(&p).map_err(io_err(&p))?;
        }
        let write_yaml = |path: PathBuf, text: Result<String, serde_yaml::Error>| {
            let text = text.map_err(|e| DatasetError::Io {
                file: path.clone(),
                message: e.to_string(),
            })?;
            std::fs::write(&path, text).map_err(io_err(&path))
        };
        write_yaml(dir.join("dataset.yaml"), serde_yaml::to_string(spec))?;
        write_yaml(dir.join("cam0/sensor.yaml"), serde_yaml::to_string(sensor))?;
        let mut index = create(&dir.join("cam0/data.csv"))?;
        let mut body = create(&dir.join("groundtruth/data.csv"))?;
        let mut tags = create(&dir.join("groundtruth/tags.csv"))?;
        let header = (|| {
            writeln!(index, "#timestamp [ns],filename")?;
            writeln!(
                body,
                "#timestamp [ns],p_x [m],p_y [m],p_z [m],q_w [],q_x [],q_y [],q_z []"
            )?;
            writeln!(
                tags,
                "#timestamp [ns],id,p0_x [px],p0_y [px],p1_x [px],p1_y [px],p2_x [px],\
                 p2_y [px],p3_x [px],p3_y [px],t_x [m],t_y [m],t_z [m],q_w [],q_x [],q_y [],\
                 q_z []"
            )
        })();
        header.map_err(io_err(dir))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            format,
            index,
            body,
            tags,
            frames: 0,
        })
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }
}

impl FrameWriter for EurocWriter {
    /// Writes one frame and its ground truth.
    ///
    /// # Errors
    /// [`DatasetError::Io`] when a file cannot be written.
    fn write(
        &mut self,
        timestamp_ns: u64,
        image: &GrayImage,
        truth: &FrameTruth,
    ) -> Result<(), DatasetError> {
        let name = match self.format {
            ImageFormat::Png => format!("{timestamp_ns}.png"),
            ImageFormat::Jpeg(_) => format!("{timestamp_ns}.jpg"),
        };
        let path = self.dir.join("cam0/data").join(&name);
        let file = create(&path)?;
        let encoded = match self.format {
            ImageFormat::Png => image.write_with_encoder(image::codecs::png::PngEncoder::new(file)),
            ImageFormat::Jpeg(q) => image
                .write_with_encoder(image::codecs::jpeg::JpegEncoder::new_with_quality(file, q)),
        };
        encoded.map_err(|e| DatasetError::Io {
            file: path.clone(),
            message: format!("cannot encode: {e}"),
        })?;
        let index_path = self.dir.join("cam0/data.csv");
        writeln!(self.index, "{timestamp_ns},{name}").map_err(io_err(&index_path))?;
        if let Some(b) = &truth.T_world_body {
            let p = PoseRecord::from_isometry(b);
            writeln!(
                self.body,
                "{timestamp_ns},{},{},{},{},{},{},{}",
                p.t_m[0], p.t_m[1], p.t_m[2], p.q_wxyz[0], p.q_wxyz[1], p.q_wxyz[2], p.q_wxyz[3]
            )
            .map_err(io_err(&self.dir))?;
        }
        for t in &truth.tags {
            let p = PoseRecord::from_isometry(&t.T_cam_tag);
            let c = t.corners_px;
            writeln!(
                self.tags,
                "{timestamp_ns},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                t.id,
                c[0].x,
                c[0].y,
                c[1].x,
                c[1].y,
                c[2].x,
                c[2].y,
                c[3].x,
                c[3].y,
                p.t_m[0],
                p.t_m[1],
                p.t_m[2],
                p.q_wxyz[0],
                p.q_wxyz[1],
                p.q_wxyz[2],
                p.q_wxyz[3]
            )
            .map_err(io_err(&self.dir))?;
        }
        self.frames += 1;
        Ok(())
    }

    /// Flushes the index and ground-truth files.
    ///
    /// # Errors
    /// [`DatasetError::Io`] when a file cannot be written.
    fn finish(&mut self) -> Result<usize, DatasetError> {
        for w in [&mut self.index, &mut self.body, &mut self.tags] {
            w.flush().map_err(io_err(&self.dir))?;
        }
        Ok(self.frames)
    }
}
