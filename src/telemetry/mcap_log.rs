//! `run.mcap`: a run's telemetry as an MCAP file that Foxglove opens without a plugin.
//!
//! Every message is JSON (`json` message encoding) under a JSON Schema (`jsonschema` schema
//! encoding); the schemas of the visual topics carry Foxglove's well-known names, so its
//! panels recognise them:
//!
//! | topic | schema | what, when |
//! |---|---|---|
//! | `/tf` | `foxglove.FrameTransforms` | every row: `world -> base_link` (true pose), `base_link -> camera` (the mount), `world -> target/<name>` (each target's true pose, when the plant knows it) |
//! | `/body/pose` | `foxglove.PoseInFrame` | every row: the true body pose in `world` |
//! | `/body/pose_estimate` | `foxglove.PoseInFrame` | every row: the pose the controller used |
//! | `/scene` | `foxglove.SceneUpdate` | once at time 0: pool walls, shore, obstacles (in `world`), the targets (each in its own frame) |
//! | `/camera/calibration` | `foxglove.CameraCalibration` | once at time 0: the pinhole model |
//! | `/camera/image/compressed` | `foxglove.CompressedImage` | every [`McapSettings::frames_every`]-th whole rendered frame, JPEG (rendered perception only) |
//! | `/camera/annotations` | `foxglove.ImageAnnotations` | every frame in which the tracked tag was detected: its outline and id |
//! | `/commands` | `quadboat.Commands` | every row: commanded body velocity, thrust, PWM duty |
//! | `/errors` | `quadboat.Errors` | every row: body-frame errors to the reference and to the target |
//! | `/events` | `foxglove.Log` | every event of `events.jsonl` |
//!
//! Frames: `world` is the inertial frame (x east, y north, z up), `base_link` the body frame
//! (X forward, Y left, Z up, origin at the body centre, on the water plane), `camera` the
//! camera frame in OpenCV's convention (x right, y down, z along the optical axis), which is
//! also Foxglove's. Lengths in m, angles in rad, image points in pixels with the origin at the
//! top-left corner of the top-left pixel (AprilTag's convention and Foxglove's).
//!
//! Time is simulated time: every message's log and publish time is the control tick (ns) at
//! which it was recorded, so the file's messages are in non-decreasing time order; a
//! message's own `timestamp` is its sample's time (the exposure for frames and sightings).
//! The bytes depend only on the run (no wall clock; LZ4 chunks compressed on the calling
//! thread), so the same mission and seed give the same file.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use base64::Engine as _;
use image::GrayImage;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use serde::Serialize;
use serde_json::{json, Value};

use super::record::{Event, EventKind, Scene, TelemetryRow};
use super::sink::{TagSighting, TelemetrySink};
use super::writer::WriteError;
use crate::config::RangeError;
use crate::perception::camera::CameraModel;

/// File name of the MCAP log inside the run's output directory.
pub const MCAP_FILE: &str = "run.mcap";

/// Frame id of the inertial frame.
pub const WORLD_FRAME: &str = "world";
/// Frame id of the body frame.
pub const BODY_FRAME: &str = "base_link";
/// Frame id of the camera frame (OpenCV convention).
pub const CAMERA_FRAME: &str = "camera";

/// Whole rendered frames per frame written, by default: JPEG-encoding every frame of a
/// rendered run costs about as much again as the rest of the log (BENCHMARKS.md).
pub const DEFAULT_FRAMES_EVERY: usize = 3;

/// Height of the cylinders that draw the targets in the scene, m.
const TARGET_HEIGHT_M: f64 = 0.1;

/// What goes into `run.mcap` besides the telemetry rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct McapSettings {
    /// Write every N-th whole rendered camera frame (1 = all).
    pub frames_every: usize,
    /// JPEG quality of the written frames, 1-100.
    pub jpeg_quality: u8,
}

impl McapSettings {
    /// Settings writing every `frames_every`-th frame at JPEG quality `jpeg_quality`.
    ///
    /// # Errors
    /// [`RangeError`] naming the setting when `frames_every` is 0 or `jpeg_quality` is not
    /// 1-100.
    pub fn new(frames_every: usize, jpeg_quality: u8) -> Result<Self, RangeError> {
        if frames_every == 0 {
            return Err(RangeError::new(
                "mcap frames_every",
                "0",
                "an integer >= 1 (1 writes every frame)",
            ));
        }
        if !(1..=100).contains(&jpeg_quality) {
            return Err(RangeError::new(
                "mcap jpeg_quality",
                jpeg_quality.to_string(),
                "an integer in [1, 100]",
            ));
        }
        Ok(Self {
            frames_every,
            jpeg_quality,
        })
    }
}

impl Default for McapSettings {
    /// Every [`DEFAULT_FRAMES_EVERY`]-th frame at JPEG quality 90.
    fn default() -> Self {
        Self {
            frames_every: DEFAULT_FRAMES_EVERY,
            jpeg_quality: 90,
        }
    }
}

/// The fixed facts of a run that `run.mcap` draws: the scene, the camera and its mount.
#[derive(Debug, Clone)]
#[allow(non_snake_case)]
pub struct McapSetup<'a> {
    /// The static scene (inertial frame); its discs are the targets, in the scenario's order.
    pub scene: &'a Scene,
    /// The camera's pinhole model.
    pub camera: &'a CameraModel,
    /// The camera's pose in the body frame.
    pub T_body_cam: Isometry3<f64>,
    /// Frame rate and quality.
    pub settings: McapSettings,
}

/// One topic: its channel and the sequence number of its next message.
#[derive(Debug, Clone, Copy)]
struct Topic {
    channel: u16,
    sequence: u32,
}

/// The channels of `run.mcap`, one per topic of the module's table.
#[derive(Debug)]
struct Topics {
    tf: Topic,
    pose: Topic,
    pose_estimate: Topic,
    scene: Topic,
    calibration: Topic,
    image: Topic,
    annotations: Topic,
    commands: Topic,
    errors: Topic,
    events: Topic,
}

/// Writes a run's `run.mcap` as its [`TelemetrySink`] (module docs).
///
/// A failed write does not stop the run: the log stops writing and keeps the first error
/// for [`McapLog::finish`].
#[allow(non_snake_case)]
pub struct McapLog {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    topics: Topics,
    settings: McapSettings,
    T_body_cam: Isometry3<f64>,
    /// The targets' frame ids, in the scenario's order.
    target_frames: Vec<String>,
    /// The targets' poses handed over for the next row.
    targets: Vec<[f64; 3]>,
    /// Whole frames handed over so far (written or skipped by `frames_every`).
    frames_seen: usize,
    /// Log time of the latest message, ns.
    last_ns: u64,
    error: Option<WriteError>,
}

impl std::fmt::Debug for McapLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapLog")
            .field("path", &self.path)
            .field("frames_seen", &self.frames_seen)
            .finish_non_exhaustive()
    }
}

impl McapLog {
    /// Creates `dir/run.mcap` (replacing a file of that name; `dir` must exist), registers
    /// its schemas and channels and writes the scene and the camera calibration at time 0.
    ///
    /// # Errors
    /// [`WriteError::Io`] or [`WriteError::Mcap`] naming the file.
    pub fn create(dir: &Path, setup: &McapSetup<'_>) -> Result<Self, WriteError> {
        let path = dir.join(MCAP_FILE);
        let file = File::create(&path).map_err(|source| WriteError::Io {
            path: path.clone(),
            source,
        })?;
        let mcap_error = |source| WriteError::Mcap {
            path: path.clone(),
            source,
        };
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Lz4))
            .profile("")
            .create(BufWriter::new(file))
            .map_err(mcap_error)?;
        let topics = register_topics(&mut writer).map_err(mcap_error)?;
        let target_frames = setup
            .scene
            .discs
            .iter()
            .map(|(name, _, _)| format!("target/{name}"))
            .collect();
        let mut log = Self {
            path,
            writer,
            topics,
            settings: setup.settings,
            T_body_cam: setup.T_body_cam,
            target_frames,
            targets: Vec::new(),
            frames_seen: 0,
            last_ns: 0,
            error: None,
        };
        let scene = scene_update(setup.scene, &log.target_frames);
        log.write(Which::Scene, 0, &scene);
        log.write(Which::Calibration, 0, &calibration(setup.camera));
        match log.error.take() {
            Some(e) => Err(e),
            None => Ok(log),
        }
    }

    /// Writes the end of the file (summary, statistics, indexes) and returns its path.
    ///
    /// # Errors
    /// The first write error of the run, or [`WriteError::Mcap`] when the end cannot be
    /// written.
    pub fn finish(mut self) -> Result<PathBuf, WriteError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.writer.finish().map_err(|source| WriteError::Mcap {
            path: self.path.clone(),
            source,
        })?;
        Ok(self.path)
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Serialises `message` and writes it on `which` at log time `time_ns`.
    fn write(&mut self, which: Which, time_ns: u64, message: &impl Serialize) {
        let data = serde_json::to_vec(message);
        self.write_data(which, time_ns, data);
    }

    /// Writes a serialised message on `which` at log time `time_ns` (raised to the latest
    /// log time, so the file stays in order); the first failure is kept and ends writing.
    fn write_data(&mut self, which: Which, time_ns: u64, data: serde_json::Result<Vec<u8>>) {
        if self.error.is_some() {
            return;
        }
        let data = match data {
            Ok(d) => d,
            Err(source) => {
                self.error = Some(WriteError::Json {
                    path: self.path.clone(),
                    source,
                });
                return;
            }
        };
        let time_ns = time_ns.max(self.last_ns);
        self.last_ns = time_ns;
        let topic = self.topics.get(which);
        let header = mcap::records::MessageHeader {
            channel_id: topic.channel,
            sequence: topic.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        topic.sequence += 1;
        if let Err(source) = self.writer.write_to_known_channel(&header, &data) {
            self.error = Some(WriteError::Mcap {
                path: self.path.clone(),
                source,
            });
        }
    }

    /// The transforms of one row: body, camera mount and targets.
    fn transforms(&self, time_ns: u64, row: &TelemetryRow) -> FrameTransforms<'_> {
        let timestamp = Time::of(time_ns);
        let mut transforms = vec![
            FrameTransform::new(timestamp, WORLD_FRAME, BODY_FRAME, &planar(row.pose)),
            FrameTransform::new(timestamp, BODY_FRAME, CAMERA_FRAME, &self.T_body_cam),
        ];
        for (frame, pose) in self.target_frames.iter().zip(&self.targets) {
            transforms.push(FrameTransform::new(
                timestamp,
                WORLD_FRAME,
                frame,
                &planar(*pose),
            ));
        }
        FrameTransforms { transforms }
    }

    /// Writes one JPEG frame, unless `frames_every` skips it.
    fn frame(&mut self, time_ns: u64, frame_time_ns: u64, image: &GrayImage) {
        self.frames_seen += 1;
        if self.error.is_some()
            || !(self.frames_seen - 1).is_multiple_of(self.settings.frames_every)
        {
            return;
        }
        let mut jpeg = Vec::new();
        let encoder = image::codecs::jpeg::JpegEncoder::new_with_quality(
            &mut jpeg,
            self.settings.jpeg_quality,
        );
        if let Err(source) = image.write_with_encoder(encoder) {
            self.error = Some(WriteError::Image {
                path: self.path.clone(),
                source,
            });
            return;
        }
        let message = CompressedImage {
            timestamp: Time::of(frame_time_ns),
            frame_id: CAMERA_FRAME,
            data: base64::engine::general_purpose::STANDARD.encode(&jpeg),
            format: "jpeg",
        };
        self.write(Which::Image, time_ns, &message);
    }
}

impl TelemetrySink for McapLog {
    fn row(&mut self, row: TelemetryRow) {
        let time_ns = nanos(row.time_s);
        let timestamp = Time::of(time_ns);
        let tf = serde_json::to_vec(&self.transforms(time_ns, &row));
        self.write_data(Which::Tf, time_ns, tf);
        let pose = PoseInFrame::world(timestamp, row.pose);
        self.write(Which::Pose, time_ns, &pose);
        let estimate = PoseInFrame::world(timestamp, row.pose_estimate);
        self.write(Which::PoseEstimate, time_ns, &estimate);
        self.write(Which::Commands, time_ns, &Commands::of(timestamp, &row));
        self.write(Which::Errors, time_ns, &Errors::of(timestamp, &row));
    }

    fn event(&mut self, event: &Event) {
        let time_ns = nanos(event.time_s);
        self.write(Which::Events, time_ns, &Log::of(time_ns, event));
    }

    fn targets(&mut self, _time_ns: u64, poses: &[[f64; 3]]) {
        self.targets.clear();
        self.targets.extend_from_slice(poses);
    }

    fn sighting(&mut self, sighting: &TagSighting) {
        let message = annotations(sighting);
        self.write(Which::Annotations, sighting.time_ns, &message);
    }

    fn camera_frame(&mut self, time_ns: u64, frame_time_ns: u64, image: &GrayImage) {
        self.frame(time_ns, frame_time_ns, image);
    }
}

/// Simulated seconds as integer nanoseconds (the run loop's times are whole nanoseconds).
fn nanos(time_s: f64) -> u64 {
    (time_s * 1e9).round().max(0.0) as u64
}

/// A topic of [`Topics`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Which {
    Tf,
    Pose,
    PoseEstimate,
    Scene,
    Calibration,
    Image,
    Annotations,
    Commands,
    Errors,
    Events,
}

impl Topics {
    fn get(&mut self, which: Which) -> &mut Topic {
        match which {
            Which::Tf => &mut self.tf,
            Which::Pose => &mut self.pose,
            Which::PoseEstimate => &mut self.pose_estimate,
            Which::Scene => &mut self.scene,
            Which::Calibration => &mut self.calibration,
            Which::Image => &mut self.image,
            Which::Annotations => &mut self.annotations,
            Which::Commands => &mut self.commands,
            Which::Errors => &mut self.errors,
            Which::Events => &mut self.events,
        }
    }
}

/// Registers every schema and channel, in the module table's order.
fn register_topics(w: &mut mcap::Writer<BufWriter<File>>) -> mcap::McapResult<Topics> {
    let mut schemas: BTreeMap<&'static str, u16> = BTreeMap::new();
    let mut topic = |topic: &str, name: &'static str| -> mcap::McapResult<Topic> {
        let schema = match schemas.get(name) {
            Some(id) => *id,
            None => {
                let text = serde_json::to_vec(&schema(name)).unwrap_or_default();
                let id = w.add_schema(name, "jsonschema", &text)?;
                schemas.insert(name, id);
                id
            }
        };
        let channel = w.add_channel(schema, topic, "json", &BTreeMap::new())?;
        Ok(Topic {
            channel,
            sequence: 0,
        })
    };
    Ok(Topics {
        tf: topic("/tf", "foxglove.FrameTransforms")?,
        pose: topic("/body/pose", "foxglove.PoseInFrame")?,
        pose_estimate: topic("/body/pose_estimate", "foxglove.PoseInFrame")?,
        scene: topic("/scene", "foxglove.SceneUpdate")?,
        calibration: topic("/camera/calibration", "foxglove.CameraCalibration")?,
        image: topic("/camera/image/compressed", "foxglove.CompressedImage")?,
        annotations: topic("/camera/annotations", "foxglove.ImageAnnotations")?,
        commands: topic("/commands", "quadboat.Commands")?,
        errors: topic("/errors", "quadboat.Errors")?,
        events: topic("/events", "foxglove.Log")?,
    })
}

// ---- Messages -------------------------------------------------------------------------

/// A time stamp as Foxglove's JSON encodings write it.
#[derive(Debug, Clone, Copy, Serialize)]
struct Time {
    sec: u64,
    nsec: u32,
}

impl Time {
    fn of(ns: u64) -> Self {
        Self {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

#[derive(Debug, Clone, Copy, Serialize)]
struct Vector3Msg {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Debug, Clone, Copy, Serialize)]
struct QuaternionMsg {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(Debug, Clone, Copy, Serialize)]
struct PoseMsg {
    position: Vector3Msg,
    orientation: QuaternionMsg,
}

impl PoseMsg {
    fn of(iso: &Isometry3<f64>) -> Self {
        let (t, q) = (iso.translation.vector, iso.rotation);
        Self {
            position: Vector3Msg {
                x: t.x,
                y: t.y,
                z: t.z,
            },
            orientation: QuaternionMsg {
                x: q.i,
                y: q.j,
                z: q.k,
                w: q.w,
            },
        }
    }
}

/// A planar pose `[x, y, psi]` as an isometry on the water plane.
fn planar(pose: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Vector3::new(pose[0], pose[1], 0.0).into(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), pose[2]),
    )
}

#[derive(Debug, Serialize)]
struct FrameTransform<'a> {
    timestamp: Time,
    parent_frame_id: &'a str,
    child_frame_id: &'a str,
    translation: Vector3Msg,
    rotation: QuaternionMsg,
}

impl<'a> FrameTransform<'a> {
    /// `T_parent_child` at `timestamp`.
    fn new(timestamp: Time, parent: &'a str, child: &'a str, iso: &Isometry3<f64>) -> Self {
        let pose = PoseMsg::of(iso);
        Self {
            timestamp,
            parent_frame_id: parent,
            child_frame_id: child,
            translation: pose.position,
            rotation: pose.orientation,
        }
    }
}

#[derive(Debug, Serialize)]
struct FrameTransforms<'a> {
    transforms: Vec<FrameTransform<'a>>,
}

#[derive(Debug, Serialize)]
struct PoseInFrame {
    timestamp: Time,
    frame_id: &'static str,
    pose: PoseMsg,
}

impl PoseInFrame {
    fn world(timestamp: Time, pose: [f64; 3]) -> Self {
        Self {
            timestamp,
            frame_id: WORLD_FRAME,
            pose: PoseMsg::of(&planar(pose)),
        }
    }
}

#[derive(Debug, Serialize)]
struct CompressedImage {
    timestamp: Time,
    frame_id: &'static str,
    /// Base64, as Foxglove's JSON encoding of `bytes` fields.
    data: String,
    format: &'static str,
}

#[derive(Debug, Serialize)]
#[allow(non_snake_case)]
struct CameraCalibration {
    timestamp: Time,
    frame_id: &'static str,
    width: u32,
    height: u32,
    distortion_model: &'static str,
    D: [f64; 5],
    K: [f64; 9],
    R: [f64; 9],
    P: [f64; 12],
}

/// The camera model as a calibration message (OpenCV's plumb-bob distortion).
fn calibration(c: &CameraModel) -> CameraCalibration {
    CameraCalibration {
        timestamp: Time::of(0),
        frame_id: CAMERA_FRAME,
        width: c.width,
        height: c.height,
        distortion_model: "plumb_bob",
        D: c.distortion.as_array(),
        K: [c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0],
        R: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        P: [
            c.fx, 0.0, c.cx, 0.0, 0.0, c.fy, c.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
        ],
    }
}

#[derive(Debug, Clone, Copy, Serialize)]
struct Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

const fn color(r: f64, g: f64, b: f64) -> Color {
    Color { r, g, b, a: 1.0 }
}

const CLEAR: Color = Color {
    r: 0.0,
    g: 0.0,
    b: 0.0,
    a: 0.0,
};

#[derive(Debug, Clone, Copy, Serialize)]
struct Point2 {
    x: f64,
    y: f64,
}

/// No entries of a list this file never fills.
const NONE: [u8; 0] = [];

/// `PointsAnnotation.type` LINE_LOOP.
const POINTS_LINE_LOOP: u8 = 2;

#[derive(Debug, Serialize)]
struct PointsAnnotation {
    timestamp: Time,
    #[serde(rename = "type")]
    kind: u8,
    points: Vec<Point2>,
    outline_color: Color,
    outline_colors: [u8; 0],
    fill_color: Color,
    thickness: f64,
}

#[derive(Debug, Serialize)]
struct TextAnnotation {
    timestamp: Time,
    position: Point2,
    text: String,
    font_size: f64,
    text_color: Color,
    background_color: Color,
}

#[derive(Debug, Serialize)]
struct ImageAnnotations {
    circles: [u8; 0],
    points: Vec<PointsAnnotation>,
    texts: Vec<TextAnnotation>,
}

/// A sighting as the tag's outline and its id at its centre.
fn annotations(s: &TagSighting) -> ImageAnnotations {
    let timestamp = Time::of(s.frame_time_ns);
    let points: Vec<Point2> = s
        .corners_px
        .iter()
        .map(|c| Point2 { x: c[0], y: c[1] })
        .collect();
    let centre = Point2 {
        x: points.iter().map(|p| p.x).sum::<f64>() / 4.0,
        y: points.iter().map(|p| p.y).sum::<f64>() / 4.0,
    };
    ImageAnnotations {
        circles: NONE,
        points: vec![PointsAnnotation {
            timestamp,
            kind: POINTS_LINE_LOOP,
            points,
            outline_color: color(0.1, 0.9, 0.2),
            outline_colors: NONE,
            fill_color: CLEAR,
            thickness: 2.0,
        }],
        texts: vec![TextAnnotation {
            timestamp,
            position: centre,
            text: format!("tag {}", s.id),
            font_size: 14.0,
            text_color: color(0.1, 0.9, 0.2),
            background_color: CLEAR,
        }],
    }
}

/// `LinePrimitive.type` LINE_LOOP.
const LINE_LOOP: u8 = 1;

#[derive(Debug, Serialize)]
struct LinePrimitive {
    #[serde(rename = "type")]
    kind: u8,
    pose: PoseMsg,
    thickness: f64,
    scale_invariant: bool,
    points: Vec<Vector3Msg>,
    color: Color,
    colors: [u8; 0],
    indices: [u8; 0],
}

#[derive(Debug, Serialize)]
struct CylinderPrimitive {
    pose: PoseMsg,
    size: Vector3Msg,
    bottom_scale: f64,
    top_scale: f64,
    color: Color,
}

#[derive(Debug, Serialize)]
struct SceneEntity {
    timestamp: Time,
    frame_id: String,
    id: String,
    /// Zero: the entity stays.
    lifetime: Time,
    frame_locked: bool,
    metadata: [u8; 0],
    arrows: [u8; 0],
    cubes: [u8; 0],
    spheres: [u8; 0],
    cylinders: Vec<CylinderPrimitive>,
    lines: Vec<LinePrimitive>,
    triangles: [u8; 0],
    texts: [u8; 0],
    models: [u8; 0],
}

impl SceneEntity {
    fn new(frame_id: &str, id: &str) -> Self {
        Self {
            timestamp: Time::of(0),
            frame_id: frame_id.to_string(),
            id: id.to_string(),
            lifetime: Time::of(0),
            frame_locked: true,
            metadata: NONE,
            arrows: NONE,
            cubes: NONE,
            spheres: NONE,
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: NONE,
            texts: NONE,
            models: NONE,
        }
    }
}

#[derive(Debug, Serialize)]
struct SceneUpdate {
    deletions: [u8; 0],
    entities: Vec<SceneEntity>,
}

/// A closed outline on the water plane, in `world`.
fn outline(id: &str, corners: &[[f64; 2]], c: Color) -> SceneEntity {
    let mut e = SceneEntity::new(WORLD_FRAME, id);
    e.lines.push(LinePrimitive {
        kind: LINE_LOOP,
        pose: PoseMsg::of(&Isometry3::identity()),
        thickness: 0.02,
        scale_invariant: false,
        points: corners
            .iter()
            .map(|p| Vector3Msg {
                x: p[0],
                y: p[1],
                z: 0.0,
            })
            .collect(),
        color: c,
        colors: NONE,
        indices: NONE,
    });
    e
}

/// The scene: the pool's walls, each polygon (the shore green, obstacles red) and each
/// target as a cylinder in its own frame.
fn scene_update(scene: &Scene, target_frames: &[String]) -> SceneUpdate {
    let mut entities = Vec::new();
    if let Some([x0, y0, x1, y1]) = scene.pool {
        let walls = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
        entities.push(outline("pool", &walls, color(0.6, 0.6, 0.6)));
    }
    for (label, corners) in &scene.polygons {
        let c = if label == "shore" {
            color(0.2, 0.7, 0.3)
        } else {
            color(0.9, 0.2, 0.2)
        };
        entities.push(outline(label, corners, c));
    }
    for ((label, _, radius_m), frame) in scene.discs.iter().zip(target_frames) {
        let mut e = SceneEntity::new(frame, label);
        e.cylinders.push(CylinderPrimitive {
            pose: PoseMsg::of(&Isometry3::identity()),
            size: Vector3Msg {
                x: 2.0 * radius_m,
                y: 2.0 * radius_m,
                z: TARGET_HEIGHT_M,
            },
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: color(1.0, 0.5, 0.0),
        });
        entities.push(e);
    }
    SceneUpdate {
        deletions: NONE,
        entities,
    }
}

/// A body velocity `[u, v, r]`.
#[derive(Debug, Serialize)]
struct BodyVelocity {
    u_mps: f64,
    v_mps: f64,
    r_radps: f64,
}

/// A planar error `[x, y, psi]`.
#[derive(Debug, Serialize)]
struct PlanarError {
    x_m: f64,
    y_m: f64,
    psi_rad: f64,
}

impl PlanarError {
    fn of(e: Option<[f64; 3]>) -> Option<Self> {
        e.map(|[x_m, y_m, psi_rad]| Self { x_m, y_m, psi_rad })
    }
}

#[derive(Debug, Serialize)]
struct Commands {
    timestamp: Time,
    velocity_command: BodyVelocity,
    thrust_n: [f64; 4],
    duty_pct: [f64; 4],
}

impl Commands {
    fn of(timestamp: Time, row: &TelemetryRow) -> Self {
        let [u_mps, v_mps, r_radps] = row.velocity_command;
        Self {
            timestamp,
            velocity_command: BodyVelocity {
                u_mps,
                v_mps,
                r_radps,
            },
            thrust_n: row.thrust_n,
            duty_pct: row.duty_pct,
        }
    }
}

#[derive(Debug, Serialize)]
struct Errors {
    timestamp: Time,
    error_body: Option<PlanarError>,
    target_error_body: Option<PlanarError>,
    tag_detected: bool,
    target_tracked: bool,
}

impl Errors {
    fn of(timestamp: Time, row: &TelemetryRow) -> Self {
        Self {
            timestamp,
            error_body: PlanarError::of(row.error_body),
            target_error_body: PlanarError::of(row.target_error_body),
            tag_detected: row.tag_detected,
            target_tracked: row.target_tracked,
        }
    }
}

#[derive(Debug, Serialize)]
struct Log<'a> {
    timestamp: Time,
    level: u8,
    message: String,
    name: Cow<'a, str>,
    file: &'static str,
    line: u32,
}

impl<'a> Log<'a> {
    fn of(time_ns: u64, e: &'a Event) -> Self {
        let message = if e.detail.is_empty() {
            e.kind.to_string()
        } else {
            format!("{}: {}", e.kind, e.detail)
        };
        Self {
            timestamp: Time::of(time_ns),
            level: log_level(e.kind),
            message,
            name: e
                .step
                .as_deref()
                .map_or(Cow::Borrowed("mission"), Cow::Borrowed),
            file: "",
            line: 0,
        }
    }
}

/// `foxglove.Log` levels: INFO 2, WARNING 3, ERROR 4.
fn log_level(kind: EventKind) -> u8 {
    match kind {
        EventKind::StepFailed | EventKind::MpcError | EventKind::Collision => 4,
        EventKind::Retry
        | EventKind::TagLost
        | EventKind::MpcFallback
        | EventKind::TargetBumped
        | EventKind::FailsafeEntered => 3,
        _ => 2,
    }
}

// ---- Schemas --------------------------------------------------------------------------

fn object(properties: Value) -> Value {
    json!({"type": "object", "properties": properties})
}

fn number() -> Value {
    json!({"type": "number"})
}

fn integer() -> Value {
    json!({"type": "integer", "minimum": 0})
}

fn string() -> Value {
    json!({"type": "string"})
}

fn array(items: Value) -> Value {
    json!({"type": "array", "items": items})
}

fn time_schema() -> Value {
    object(json!({"sec": integer(), "nsec": integer()}))
}

fn vector3_schema() -> Value {
    object(json!({"x": number(), "y": number(), "z": number()}))
}

fn pose_schema() -> Value {
    let q = object(json!({"x": number(), "y": number(), "z": number(), "w": number()}));
    object(json!({"position": vector3_schema(), "orientation": q}))
}

fn color_schema() -> Value {
    object(json!({"r": number(), "g": number(), "b": number(), "a": number()}))
}

fn point2_schema() -> Value {
    object(json!({"x": number(), "y": number()}))
}

fn frame_transform_schema() -> Value {
    let q = object(json!({"x": number(), "y": number(), "z": number(), "w": number()}));
    object(json!({
        "timestamp": time_schema(),
        "parent_frame_id": string(),
        "child_frame_id": string(),
        "translation": vector3_schema(),
        "rotation": q,
    }))
}

fn points_annotation_schema() -> Value {
    object(json!({
        "timestamp": time_schema(),
        "type": integer(),
        "points": array(point2_schema()),
        "outline_color": color_schema(),
        "outline_colors": array(color_schema()),
        "fill_color": color_schema(),
        "thickness": number(),
    }))
}

fn text_annotation_schema() -> Value {
    object(json!({
        "timestamp": time_schema(),
        "position": point2_schema(),
        "text": string(),
        "font_size": number(),
        "text_color": color_schema(),
        "background_color": color_schema(),
    }))
}

fn scene_entity_schema() -> Value {
    let line = object(json!({
        "type": integer(),
        "pose": pose_schema(),
        "thickness": number(),
        "scale_invariant": {"type": "boolean"},
        "points": array(vector3_schema()),
        "color": color_schema(),
        "colors": array(color_schema()),
        "indices": array(integer()),
    }));
    let cylinder = object(json!({
        "pose": pose_schema(),
        "size": vector3_schema(),
        "bottom_scale": number(),
        "top_scale": number(),
        "color": color_schema(),
    }));
    object(json!({
        "timestamp": time_schema(),
        "frame_id": string(),
        "id": string(),
        "lifetime": time_schema(),
        "frame_locked": {"type": "boolean"},
        "metadata": array(object(json!({"key": string(), "value": string()}))),
        "arrows": array(object(json!({}))),
        "cubes": array(object(json!({}))),
        "spheres": array(object(json!({}))),
        "cylinders": array(cylinder),
        "lines": array(line),
        "triangles": array(object(json!({}))),
        "texts": array(object(json!({}))),
        "models": array(object(json!({}))),
    }))
}

fn planar_error_schema() -> Value {
    json!({
        "type": ["object", "null"],
        "properties": {"x_m": number(), "y_m": number(), "psi_rad": number()},
    })
}

/// The JSON Schema of `name`, titled with the name.
fn schema(name: &str) -> Value {
    let mut s = match name {
        "foxglove.FrameTransforms" => {
            object(json!({"transforms": array(frame_transform_schema())}))
        }
        "foxglove.PoseInFrame" => object(json!({
            "timestamp": time_schema(),
            "frame_id": string(),
            "pose": pose_schema(),
        })),
        "foxglove.SceneUpdate" => object(json!({
            "deletions": array(object(json!({}))),
            "entities": array(scene_entity_schema()),
        })),
        "foxglove.CameraCalibration" => object(json!({
            "timestamp": time_schema(),
            "frame_id": string(),
            "width": integer(),
            "height": integer(),
            "distortion_model": string(),
            "D": array(number()),
            "K": array(number()),
            "R": array(number()),
            "P": array(number()),
        })),
        "foxglove.CompressedImage" => object(json!({
            "timestamp": time_schema(),
            "frame_id": string(),
            "data": {"type": "string", "contentEncoding": "base64"},
            "format": string(),
        })),
        "foxglove.ImageAnnotations" => object(json!({
            "circles": array(object(json!({}))),
            "points": array(points_annotation_schema()),
            "texts": array(text_annotation_schema()),
        })),
        "quadboat.Commands" => object(json!({
            "timestamp": time_schema(),
            "velocity_command": object(json!({
                "u_mps": number(), "v_mps": number(), "r_radps": number(),
            })),
            "thrust_n": array(number()),
            "duty_pct": array(number()),
        })),
        "quadboat.Errors" => object(json!({
            "timestamp": time_schema(),
            "error_body": planar_error_schema(),
            "target_error_body": planar_error_schema(),
            "tag_detected": {"type": "boolean"},
            "target_tracked": {"type": "boolean"},
        })),
        "foxglove.Log" => object(json!({
            "timestamp": time_schema(),
            "level": integer(),
            "message": string(),
            "name": string(),
            "file": string(),
            "line": integer(),
        })),
        _ => object(json!({})),
    };
    s["title"] = Value::String(name.to_string());
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_reject_zero_rate_and_bad_quality() {
        assert!(McapSettings::new(0, 90)
            .unwrap_err()
            .to_string()
            .contains("frames_every"));
        assert!(McapSettings::new(1, 0)
            .unwrap_err()
            .to_string()
            .contains("jpeg_quality"));
        assert_eq!(McapSettings::new(3, 80).unwrap().frames_every, 3);
    }

    #[test]
    fn a_log_that_cannot_be_created_names_its_file() {
        let tmp = tempfile::tempdir().unwrap();
        let missing = tmp.path().join("no-such-dir");
        let scene = Scene::default();
        let camera = CameraModel::pinhole(640, 480, 500.0, 500.0, 319.5, 239.5);
        let setup = McapSetup {
            scene: &scene,
            camera: &camera,
            T_body_cam: Isometry3::identity(),
            settings: McapSettings::default(),
        };
        let e = McapLog::create(&missing, &setup).unwrap_err().to_string();
        assert!(e.contains("no-such-dir/run.mcap"), "{e}");
    }

    #[test]
    fn nanos_round_trip_the_run_loop_times() {
        for ns in [0u64, 20_000_000, 68_620_000_000, 400_000_000_000] {
            assert_eq!(nanos(ns as f64 / 1e9), ns);
        }
        let t = Time::of(68_620_000_001);
        assert_eq!((t.sec, t.nsec), (68, 620_000_001));
    }

    #[test]
    fn a_planar_pose_turns_about_z() {
        let p = PoseMsg::of(&planar([1.0, 2.0, std::f64::consts::FRAC_PI_2]));
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert_eq!((p.position.x, p.position.y, p.position.z), (1.0, 2.0, 0.0));
        assert!((p.orientation.z - h).abs() < 1e-15 && (p.orientation.w - h).abs() < 1e-15);
    }
}
