//! The closed loop's perception pipeline: from what the camera delivered (a frame of pixels
//! or the tags a camera found) to the tracked tag's detection, its pose, the body-frame error
//! to the target and the filtered target estimate.
//!
//! It owns the engine's half of the camera: the detector with its tracking window (search a
//! window around the previous frame's tag first, the whole frame on a miss) and its search
//! cadence while the tag is not tracked, the pose ambiguity rule, the camera-to-body error and
//! the target filter. The camera itself (a real one, or the simulator's renderer or corner
//! model) lives behind the [`crate::plant::Plant`]; this module also holds the camera's
//! settings ([`CameraSpec`]) and the perception settings of a mission ([`PerceptionSpec`]).
//!
//! The filter runs in the frame chosen by [`FilterFrame`]: `inertial` places each measured
//! error with the vehicle's estimated pose and filters the target where it floats (a floating
//! target barely moves in the water, while in the body frame it moves with every manoeuvre);
//! `body` filters the body-frame error itself, for recordings without a vehicle pose.

use crate::config::{check_positive, check_range, RangeError, Validate};
use crate::model::{wrap_angle, Pose2, SimTime};
use crate::perception::apriltag::{
    Detector, DetectorBuilder, DetectorSettings, RegionOfInterest, TagDetection, TagFamily,
};
use crate::perception::error::{target_error, CameraMount, TargetError};
use crate::perception::estimator::{EstimatorSettings, TargetEstimate, TargetEstimator};
use crate::perception::pose::{
    choose_pose, estimate_tag_pose, AmbiguitySettings, PoseCandidates, TagPose,
};
use crate::perception::render::Glare;
use crate::plant::{CameraFrame, CameraObservation};
use nalgebra::{Isometry3, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::time::Duration;

/// The camera: intrinsics, mount, rate and (for a simulated camera) image effects.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSpec {
    /// Frame rate, Hz.
    pub rate_hz: f64,
    /// Image width, px.
    pub width_px: u32,
    /// Image height, px.
    pub height_px: u32,
    /// Focal length, px.
    pub focal_px: f64,
    /// Mount: distance ahead of the body centre, m (the paper's `l_cb` = 0.42 m).
    pub forward_m: f64,
    /// Mount: height above the body origin (the leg-base plane), m (0.185 m, the body top).
    pub height_m: f64,
    /// Sensor noise, grey levels (rendered mode).
    pub noise_sigma: f64,
    /// Exposure factor (rendered mode).
    pub exposure: f64,
    /// Specular sun glare `{center_px, radius_px, peak_grey}` (rendered mode).
    pub glare: Option<Glare>,
}

impl Default for CameraSpec {
    fn default() -> Self {
        Self {
            rate_hz: 15.0,
            width_px: 640,
            height_px: 480,
            focal_px: 500.0,
            forward_m: crate::perception::error::L_CB_M,
            height_m: crate::perception::error::CAMERA_HEIGHT_M,
            noise_sigma: 2.0,
            exposure: 1.0,
            glare: None,
        }
    }
}

impl CameraSpec {
    /// The camera's mount on the body, looking straight down.
    pub fn mount(&self) -> CameraMount {
        CameraMount::looking_down(self.forward_m, self.height_m)
    }
}

/// What the camera delivers to the engine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PerceptionMode {
    /// Frames of pixels, through the detector.
    Rendered,
    /// Tag corners (the simulator's projected corners with a noise and detection model, or a
    /// camera that detects tags itself).
    #[default]
    Model,
}

/// How the target filter sees the measured errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FilterFrame {
    /// Filter the target's inertial pose, placed with the vehicle's estimated pose.
    #[default]
    Inertial,
    /// Filter the body-frame error as measured.
    Body,
}

/// Perception settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PerceptionSpec {
    /// `rendered` or `model` (what the simulated camera delivers).
    pub mode: PerceptionMode,
    /// Detector decimation (rendered mode).
    pub decimate: f32,
    /// Corner noise of the simulated corner model, px (model mode).
    pub model_corner_noise_px: f64,
    /// Probability that the simulated corner model detects a visible tag (model mode).
    pub model_detection_probability: f64,
    /// The target estimator.
    pub estimator: EstimatorSettings,
    /// Rendered mode: search a window around the tag of the previous frame first (its
    /// corners' extent plus `roi_margin_px` on each side), and the full frame only when the
    /// window misses it or there was no tag in the previous frame.
    pub roi_tracking: bool,
    /// Margin of the tracking window around the previous frame's tag, px.
    pub roi_margin_px: f64,
    /// Rendered mode: while the tag is not being tracked (not seen in the previous frame),
    /// read and search only every this many frames (1: every frame). A full-frame search of
    /// empty water costs several times a tracked frame; at 15 Hz and 3, a tag coming into view
    /// is found at most two frames (0.13 s) later.
    pub search_every_frames: u32,
    /// Place each camera observation with the vehicle's estimated pose at its exposure time
    /// (from the engine's pose history) rather than the pose when it arrives. A frame that
    /// arrives 60 ms late while the boat turns at 0.5 rad/s is otherwise placed 1.7 degrees
    /// off (and at 0.42 m ahead, 1.3 cm to the side). `false` is the paper's method.
    pub place_at_exposure: bool,
}

impl Default for PerceptionSpec {
    fn default() -> Self {
        Self {
            mode: PerceptionMode::Model,
            decimate: 2.0,
            model_corner_noise_px: 0.15,
            model_detection_probability: 0.98,
            estimator: EstimatorSettings::default(),
            roi_tracking: true,
            roi_margin_px: 48.0,
            search_every_frames: 3,
            place_at_exposure: true,
        }
    }
}

impl Validate for CameraSpec {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("rate_hz", self.rate_hz, 0.5, 120.0)?;
        check_range("width_px", f64::from(self.width_px), 64.0, 4096.0)?;
        check_range("height_px", f64::from(self.height_px), 64.0, 4096.0)?;
        check_range("focal_px", self.focal_px, 50.0, 10_000.0)?;
        check_range("forward_m", self.forward_m, -2.0, 2.0)?;
        check_range("height_m", self.height_m, -1.0, 2.0)?;
        check_range("noise_sigma", self.noise_sigma, 0.0, 100.0)?;
        check_positive("exposure", self.exposure)
    }
}

impl Validate for PerceptionSpec {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("decimate", f64::from(self.decimate), 1.0, 8.0)?;
        check_range(
            "model_corner_noise_px",
            self.model_corner_noise_px,
            0.0,
            20.0,
        )?;
        check_range(
            "model_detection_probability",
            self.model_detection_probability,
            0.0,
            1.0,
        )?;
        check_range("roi_margin_px", self.roi_margin_px, 8.0, 4096.0)?;
        check_range(
            "search_every_frames",
            f64::from(self.search_every_frames),
            1.0,
            1000.0,
        )
    }
}

/// The tag the pipeline tracks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedTag {
    /// Its family.
    pub family: TagFamily,
    /// Its id.
    pub id: u32,
    /// Its size (outer black border edge), m.
    pub size_m: f64,
}

/// An error setting up the pipeline.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The detector could not be built.
    #[error("detector: {0}")]
    Detector(#[from] crate::perception::apriltag::AprilTagError),
    /// The estimator could not be built.
    #[error("estimator: {0}")]
    Estimator(#[from] crate::perception::estimator::EstimatorError),
}

/// What one camera observation gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameResult {
    /// The exposure's time.
    pub time: SimTime,
    /// The tracked tag was detected.
    pub detected: bool,
    /// The detected tag's id and corners `p0..p3` in AprilTag's order and pixel convention
    /// (origin at the top-left corner of the top-left pixel), when detected.
    pub corners_px: Option<(u32, [[f64; 2]; 4])>,
    /// Its body-frame error, when detected and its pose resolved.
    pub error: Option<TargetError>,
}

/// Frame counts of a camera pipeline.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct VisionStats {
    /// Camera observations received.
    pub frames: u64,
    /// Observations whose pixels were read and searched, or whose tags were taken (the rest
    /// skipped by `search_every_frames`).
    pub drawn: u64,
    /// Observations in which the tag was detected.
    pub detections: u64,
    /// Frames whose tag was found in the tracking window, without a full-frame search.
    pub roi_hits: u64,
}

/// What [`TagTracker::measure`] made of one exposure's detections.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// Each detection with its chosen `T_cam_tag` (when it had pose candidates).
    pub detections: Vec<(TagDetection, Option<TagPose>)>,
    /// The tracked tag was among the detections.
    pub target_detected: bool,
    /// The tracked tag's body-frame error, when its pose resolved.
    pub error: Option<TargetError>,
}

/// The shared stage from detections on, used by the closed loop and by dataset replay:
/// the pose ambiguity rule (each tag against its own previous pose), the camera-to-body
/// error of the tracked tag and the target filter in the chosen [`FilterFrame`].
pub struct TagTracker {
    mount: CameraMount,
    target_id: Option<u32>,
    ambiguity: AmbiguitySettings,
    filter_frame: FilterFrame,
    previous: BTreeMap<u32, Isometry3<f64>>,
    estimator: TargetEstimator,
}

impl TagTracker {
    /// A tracker of tag `target_id` seen by a camera on `mount`.
    ///
    /// # Errors
    /// [`PipelineError::Estimator`] for invalid estimator settings.
    pub fn new(
        mount: CameraMount,
        target_id: Option<u32>,
        ambiguity: AmbiguitySettings,
        estimator: &EstimatorSettings,
        filter_frame: FilterFrame,
    ) -> Result<Self, PipelineError> {
        Ok(Self {
            mount,
            target_id,
            ambiguity,
            filter_frame,
            previous: BTreeMap::new(),
            estimator: TargetEstimator::new(estimator.clone())?,
        })
    }

    /// The camera mount.
    pub fn mount(&self) -> &CameraMount {
        &self.mount
    }

    /// One exposure at `time`: each detection with its pose candidates (none when its size
    /// is unknown or its pose did not solve). `vehicle_pose` places the tracked tag's error in
    /// the inertial frame for that filter frame (without it the inertial filter is not
    /// updated).
    pub fn measure(
        &mut self,
        time: Duration,
        detections: Vec<(TagDetection, Option<PoseCandidates>)>,
        vehicle_pose: Option<&Pose2>,
    ) -> Measurement {
        let mut chosen = Vec::with_capacity(detections.len());
        let mut error = None;
        let mut target_detected = false;
        for (det, candidates) in detections {
            let pose = candidates.map(|c| {
                let choice = choose_pose(
                    &c,
                    self.previous.get(&det.id),
                    &self.mount.T_body_cam,
                    &self.ambiguity,
                );
                self.previous.insert(det.id, choice.pose.T_cam_tag);
                choice.pose
            });
            if Some(det.id) == self.target_id && !target_detected {
                target_detected = true;
                error = pose
                    .as_ref()
                    .and_then(|p| target_error(&self.mount, &p.T_cam_tag).ok());
            }
            chosen.push((det, pose));
        }
        if let Some(e) = &error {
            let measured = match (self.filter_frame, vehicle_pose) {
                (FilterFrame::Inertial, Some(pose)) => Some(inertial_of(e, pose)),
                (FilterFrame::Inertial, None) => None,
                (FilterFrame::Body, _) => Some(*e),
            };
            if let Some(m) = measured {
                // A measurement the filter rejects (an outlier, a non-finite value) leaves
                // the estimate as it was.
                let _ = self.estimator.update(time, &m);
            }
        }
        Measurement {
            detections: chosen,
            target_detected,
            error,
        }
    }

    /// The filtered estimate at `time`, if the filter has started.
    pub fn estimate(&self, time: Duration) -> Option<TargetEstimate> {
        self.estimator.estimate(time)
    }
}

/// The closed loop's pipeline for one tracked tag (module docs).
pub struct Pipeline {
    spec: PerceptionSpec,
    detector: Detector,
    tracker: TagTracker,
    tag: TrackedTag,
    /// The tag's detection in the previous frame (the tracking window).
    last_detection: Option<TagDetection>,
    /// Frames since the last full-frame search while not tracking.
    since_search: u32,
    stats: VisionStats,
}

impl Pipeline {
    /// The pipeline for `tag`, seen by a camera on `mount`.
    ///
    /// # Errors
    /// [`PipelineError`] when the detector or the estimator cannot be built.
    pub fn new(
        perception: &PerceptionSpec,
        mount: CameraMount,
        tag: TrackedTag,
        filter_frame: FilterFrame,
    ) -> Result<Self, PipelineError> {
        let detector = DetectorBuilder::new()
            .family(tag.family, 1)
            .settings(DetectorSettings {
                quad_decimate: perception.decimate,
                nthreads: 1,
                ..DetectorSettings::default()
            })
            .build()?;
        Ok(Self {
            spec: perception.clone(),
            detector,
            tracker: TagTracker::new(
                mount,
                Some(tag.id),
                AmbiguitySettings::default(),
                &perception.estimator,
                filter_frame,
            )?,
            tag,
            last_detection: None,
            since_search: 0,
            stats: VisionStats::default(),
        })
    }

    /// The tracked tag.
    pub fn tag(&self) -> &TrackedTag {
        &self.tag
    }

    /// What the pipeline did so far.
    pub fn stats(&self) -> VisionStats {
        self.stats
    }

    /// The tracking window around the previous frame's tag, its origin aligned to the
    /// detector's threshold tiles as `detect_roi` would align it.
    fn tracking_window(&mut self, width: u32, height: u32) -> Option<RegionOfInterest> {
        let align = self.detector.roi_alignment_px();
        let margin_px = self.spec.roi_margin_px;
        self.last_detection
            .take()
            .filter(|_| self.spec.roi_tracking)
            .and_then(|last| {
                let half_px = last
                    .corners_px
                    .iter()
                    .map(|c| {
                        (c.x - last.center_px.x)
                            .abs()
                            .max((c.y - last.center_px.y).abs())
                    })
                    .fold(0.0, f64::max)
                    + margin_px;
                RegionOfInterest::around(last.center_px, half_px, width, height)
            })
            .map(|roi| {
                let (x0, y0) = (roi.x0 - roi.x0 % align, roi.y0 - roi.y0 % align);
                RegionOfInterest {
                    x0,
                    y0,
                    width: roi.width + (roi.x0 - x0),
                    height: roi.height + (roi.y0 - y0),
                }
            })
    }

    /// The tracked tag in a frame of pixels: the tracking window first, the whole frame on a
    /// miss; while not tracking, only every `search_every_frames` frames.
    fn detect_in_frame(&mut self, frame: &mut dyn CameraFrame) -> Option<TagDetection> {
        if self.last_detection.is_none() {
            let due = self.since_search == 0;
            self.since_search = (self.since_search + 1) % self.spec.search_every_frames.max(1);
            if !due {
                return None;
            }
        } else {
            self.since_search = 0;
        }
        self.stats.drawn += 1;
        let id = self.tag.id;
        let (width, height) = (frame.camera().width, frame.camera().height);
        if let Some(roi) = self.tracking_window(width, height) {
            let image = frame.window(&roi).ok()?;
            let in_window = self
                .detector
                .detect_roi(image, &roi)
                .into_iter()
                .find(|d| d.id == id);
            if in_window.is_some() {
                self.stats.roi_hits += 1;
                self.last_detection.clone_from(&in_window);
                return in_window;
            }
        }
        let image = frame.whole().ok()?;
        let found = self.detector.detect(image).into_iter().find(|d| d.id == id);
        self.last_detection.clone_from(&found);
        found
    }

    /// Processes one camera observation. `pose` is the vehicle's estimated pose at the
    /// exposure (used by the inertial filter frame).
    pub fn observe(&mut self, observation: CameraObservation, pose: &Pose2) -> FrameResult {
        self.stats.frames += 1;
        let time = observation.time();
        let (detection, camera) = match observation {
            CameraObservation::Frame(mut frame) => {
                let found = self.detect_in_frame(frame.as_mut());
                (found, frame.camera().clone())
            }
            CameraObservation::Tags(tags) => {
                self.stats.drawn += 1;
                let id = self.tag.id;
                let family = self.tag.family;
                let found = tags
                    .detections
                    .into_iter()
                    .find(|d| d.id == id && d.family == family);
                (found, tags.camera)
            }
        };
        let Some(det) = detection else {
            return FrameResult {
                time,
                detected: false,
                corners_px: None,
                error: None,
            };
        };
        self.stats.detections += 1;
        let corners_px = Some((det.id, det.corners_px.map(|p| [p.x, p.y])));
        let candidates = estimate_tag_pose(&det, &camera, self.tag.size_m).ok();
        let m = self.tracker.measure(
            Duration::from_nanos(time.0),
            vec![(det, candidates)],
            Some(pose),
        );
        FrameResult {
            time,
            detected: true,
            corners_px,
            error: m.error,
        }
    }

    /// The filtered estimate at `now`, if the filter has started: the target's inertial
    /// pose `[x, y, psi]` (inertial frame) or its body-frame error (body frame), in the
    /// estimate's `error` field.
    pub fn estimate(&self, now: SimTime) -> Option<TargetEstimate> {
        self.tracker.estimate(Duration::from_nanos(now.0))
    }

    /// The filtered estimate at `now`, when the target is tracked (not lost).
    pub fn tracked(&self, now: SimTime) -> Option<TargetEstimate> {
        self.estimate(now).filter(|e| !e.lost)
    }
}

/// A body-frame error seen from `pose`, placed in the inertial frame: the target's inertial
/// pose `[x, y, psi]` in the error's fields.
fn inertial_of(e: &TargetError, pose: &Pose2) -> TargetError {
    let (s, c) = pose.yaw_rad.sin_cos();
    TargetError {
        x_e_m: pose.x_m + c * e.x_e_m - s * e.y_e_m,
        y_e_m: pose.y_m + s * e.x_e_m + c * e.y_e_m,
        z_m: e.z_m,
        psi_e_rad: wrap_angle(pose.yaw_rad + e.psi_e_rad),
    }
}

/// The vehicle pose that puts the target (inertial pose `[x, y, psi]`) at `offset_body`
/// (m) in the body frame, with the tag's heading along body X.
pub fn goal_pose(target: &Vector3<f64>, offset_body: [f64; 2]) -> Pose2 {
    let (s, c) = target.z.sin_cos();
    Pose2::new(
        target.x - c * offset_body[0] + s * offset_body[1],
        target.y - s * offset_body[0] - c * offset_body[1],
        target.z,
    )
}

/// The body-frame error `[x_e, y_e, psi_e]` of a target (inertial `[x, y, psi]`) seen from
/// `pose`.
pub fn body_error(target: &Vector3<f64>, pose: &Pose2) -> Vector3<f64> {
    let (s, c) = pose.yaw_rad.sin_cos();
    let dx = target.x - pose.x_m;
    let dy = target.y - pose.y_m;
    Vector3::new(
        c * dx + s * dy,
        -s * dx + c * dy,
        wrap_angle(target.z - pose.yaw_rad),
    )
}
