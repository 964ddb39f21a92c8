//! Replay: every frame of a [`Dataset`] through detection, tag pose, camera-to-body error and
//! the target estimator, with the results scored against the ground truth when it has any.
//!
//! Frames are taken in batches; each batch is decoded and detected in parallel (one detector
//! per worker thread, each single-threaded, so the detections do not depend on the thread
//! count), then walked in frame order through the closed loop's own stage from detections on
//! ([`TagTracker`]: the choice between the two pose candidates, where the previous pose breaks
//! the tie, the camera-to-body error and the estimator), and the statistics.
//!
//! The estimator filters the body-frame error `[x_e, y_e, psi_e]` directly
//! ([`FilterFrame::Body`]: a recording has no vehicle pose to place it in the world), so its
//! rates are body-frame error rates.
//!
//! Ground-truth scores, for the tracked tag in frames whose truth lists it:
//! - corner error: the distance of each detected corner to its true position, px;
//! - pose error: `|t - t_true|` (m) and the angle of `R_true^T R` (rad) of `T_cam_tag`;
//! - body error: measured minus true `[x_e, y_e, psi_e]`, the true one from the true tag pose;
//! - detection rate: detected frames over frames whose truth lists the tag (without truth,
//!   over all frames).

use super::{Dataset, Frame, FrameItem, FrameTruth, RawFrame, Skip, SkipReason};
use crate::perception::apriltag::{
    AprilTagError, Detector, DetectorBuilder, DetectorSettings, TagDetection,
};
use crate::perception::error::{target_error, TargetError};
use crate::perception::estimator::{EstimatorError, EstimatorSettings, TargetEstimate};
use crate::perception::pipeline::{FilterFrame, PipelineError, TagTracker};
use crate::perception::pose::{estimate_tag_pose, AmbiguitySettings, TagPose};
use crate::telemetry::stats::{quantile, ErrorStats};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How a replay runs.
#[derive(Debug, Clone)]
pub struct ReplaySettings {
    /// Detector quad decimation (1 = full resolution).
    pub decimate: f32,
    /// Use every `every`-th frame (1 = all).
    pub every: usize,
    /// Worker threads for decoding and detection (0 = one per core).
    pub threads: usize,
    /// Frames per parallel batch.
    pub batch: usize,
    /// The target estimator.
    pub estimator: EstimatorSettings,
    /// Pose ambiguity resolution.
    pub ambiguity: AmbiguitySettings,
}

impl Default for ReplaySettings {
    fn default() -> Self {
        Self {
            decimate: 2.0,
            every: 1,
            threads: 0,
            batch: 64,
            estimator: EstimatorSettings::default(),
            ambiguity: AmbiguitySettings::default(),
        }
    }
}

/// An error that stops a replay.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The detector could not be built.
    #[error("detector: {0}")]
    Detector(#[from] AprilTagError),
    /// The estimator settings are invalid.
    #[error("estimator: {0}")]
    Estimator(#[from] EstimatorError),
    /// A bad setting.
    #[error("{0}")]
    Settings(String),
    /// The worker pool could not start.
    #[error("thread pool: {0}")]
    Pool(String),
    /// The frame sink failed (writing outputs).
    #[error("{0}")]
    Sink(String),
}

/// One detection with its chosen pose.
#[derive(Debug, Clone)]
pub struct DetectionRecord {
    /// The detection (id, corners, centre, margin).
    pub detection: TagDetection,
    /// The chosen `T_cam_tag`, when the tag's size is known and the pose solved.
    pub pose: Option<TagPose>,
}

/// What replay made of one frame.
#[derive(Debug, Clone)]
pub struct FrameRecord {
    /// Position in the source.
    pub index: usize,
    /// Capture time, ns.
    pub timestamp_ns: u64,
    /// Where it came from.
    pub place: String,
    /// Every detection of the dataset's family.
    pub detections: Vec<DetectionRecord>,
    /// The tracked tag was detected.
    pub target_detected: bool,
    /// Its measured body-frame error, when its pose resolved.
    pub error: Option<TargetError>,
    /// The estimator after this frame (not lost), when started.
    pub estimate: Option<TargetEstimate>,
    /// Ground truth, when the dataset has it.
    pub truth: Option<FrameTruth>,
    /// The true body-frame error of the tracked tag, from its true pose.
    pub true_error: Option<TargetError>,
    /// Wall time of decoding and detecting this frame, s.
    pub process_time_s: f64,
}

/// Statistics of one error series: [`ErrorStats`] and the 95th percentile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SeriesStats {
    /// Mean, sd, min, median, max, iqr, count.
    #[serde(flatten)]
    pub stats: ErrorStats,
    /// 95th percentile (type 7).
    pub p95: f64,
}

impl SeriesStats {
    /// `None` for no samples (or non-finite ones, which are not produced here).
    pub fn of(what: &'static str, samples: &[f64]) -> Option<Self> {
        let stats = ErrorStats::from_samples(what, samples).ok()?;
        Some(Self {
            stats,
            p95: quantile(samples, 0.95).ok()?,
        })
    }
}

/// Skipped entries: count by reason, and each one.
#[derive(Debug, Clone, Default, Serialize)]
pub struct SkipSummary {
    /// All skipped entries.
    pub total: usize,
    /// Count by reason.
    pub by_reason: BTreeMap<String, usize>,
    /// Each skipped entry, in order.
    pub entries: Vec<Skip>,
}

/// Scores against ground truth.
#[derive(Debug, Clone, Default, Serialize)]
pub struct TruthSummary {
    /// Frames with ground truth.
    pub frames_with_truth: usize,
    /// Frames whose truth lists the tracked tag.
    pub frames_target_in_truth: usize,
    /// Of those, frames where it was detected.
    pub frames_target_detected: usize,
    /// Detections of ids that the frame's truth does not list: false positives, or a tag
    /// only partly in the image (the truth lists whole tags only).
    pub detections_not_in_truth: usize,
    /// Corner error of the tracked tag, px.
    pub corner_error_px: Option<SeriesStats>,
    /// Translation error of `T_cam_tag`, m.
    pub translation_error_m: Option<SeriesStats>,
    /// Rotation error of `T_cam_tag`, rad.
    pub rotation_error_rad: Option<SeriesStats>,
    /// |measured - true| `x_e`, m.
    pub x_e_error_m: Option<SeriesStats>,
    /// |measured - true| `y_e`, m.
    pub y_e_error_m: Option<SeriesStats>,
    /// |measured - true| `psi_e` (wrapped), rad.
    pub psi_e_error_rad: Option<SeriesStats>,
}

/// What `summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct ReplaySummary {
    /// The dataset path.
    pub dataset: String,
    /// `euroc`, `mcap` or `video`.
    pub kind: String,
    /// The tracked tag.
    pub target_id: Option<u32>,
    /// Detector decimation used.
    pub decimate: f32,
    /// Every how many frames were used.
    pub every: usize,
    /// Frames read and decoded.
    pub frames_read: usize,
    /// Frames left out by `every`.
    pub frames_not_selected: usize,
    /// Entries skipped, with reasons.
    pub skipped: SkipSummary,
    /// Frames in which the tracked tag was detected.
    pub frames_target_detected: usize,
    /// Detected frames over frames with the tag in the truth, or over all frames read.
    pub detection_rate: Option<f64>,
    /// All detections.
    pub detections: usize,
    /// Frames whose tracked tag gave a body-frame error.
    pub frames_with_error: usize,
    /// Ground-truth scores, when there is truth.
    pub truth: Option<TruthSummary>,
    /// Decode and detection time per frame (one worker), ms.
    pub process_time_ms: Option<SeriesStats>,
    /// Wall time of the whole replay, s.
    pub wall_time_s: f64,
    /// Frames read per wall second.
    pub frames_per_s: f64,
}

/// Progress of a running replay.
#[derive(Debug, Clone, Copy)]
pub struct ReplayProgress {
    /// Entries handled (frames and skips).
    pub done: usize,
    /// Frames read so far.
    pub frames: usize,
    /// Wall time so far, s.
    pub elapsed_s: f64,
}

struct Workers {
    pool: rayon::ThreadPool,
    detectors: Vec<Mutex<Detector>>,
}

impl Workers {
    fn new(dataset: &Dataset, settings: &ReplaySettings) -> Result<Self, ReplayError> {
        let items = dataset.expected_entries.unwrap_or(usize::MAX);
        let threads = crate::config::worker_count("--threads", settings.threads, items)
            .map_err(|e| ReplayError::Pool(e.to_string()))?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| ReplayError::Pool(e.to_string()))?;
        let detectors = (0..pool.current_num_threads())
            .map(|_| {
                DetectorBuilder::new()
                    .family(dataset.spec.tag_family, 2)
                    .settings(DetectorSettings {
                        quad_decimate: settings.decimate,
                        nthreads: 1,
                        ..DetectorSettings::default()
                    })
                    .build()
                    .map(Mutex::new)
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { pool, detectors })
    }
}

/// The parallel part of one frame.
struct Detected {
    frame: Frame,
    detections: Vec<(
        TagDetection,
        Option<crate::perception::pose::PoseCandidates>,
    )>,
    time_s: f64,
}

fn detect_one(
    raw: RawFrame,
    workers: &Workers,
    dataset_camera: &crate::perception::camera::CameraModel,
    spec: &super::DatasetSpec,
) -> Result<Detected, Skip> {
    let start = Instant::now();
    let frame = raw.decode()?;
    let (w, h) = frame.image.dimensions();
    if (w, h) != (dataset_camera.width, dataset_camera.height) {
        return Err(Skip {
            index: Some(frame.index),
            timestamp_ns: Some(frame.timestamp_ns),
            place: frame.place,
            reason: SkipReason::CorruptImage,
            detail: format!(
                "{w}x{h} px, but the camera is {}x{}: a frame of another camera or a \
                 wrong calibration",
                dataset_camera.width, dataset_camera.height
            ),
        });
    }
    let slot = rayon::current_thread_index().unwrap_or(0) % workers.detectors.len().max(1);
    let detections = match workers.detectors[slot].lock() {
        Ok(mut d) => d.detect(&frame.image),
        Err(poisoned) => poisoned.into_inner().detect(&frame.image),
    };
    let detections = detections
        .into_iter()
        .map(|d| {
            let candidates = spec
                .size_m(d.id)
                .and_then(|s| estimate_tag_pose(&d, dataset_camera, s).ok());
            (d, candidates)
        })
        .collect();
    Ok(Detected {
        frame,
        detections,
        time_s: start.elapsed().as_secs_f64(),
    })
}

/// The sequential state: pose tie-breaking, the estimator and the statistics.
struct Walker {
    tracker: TagTracker,
    corner_px: Vec<f64>,
    translation_m: Vec<f64>,
    rotation_rad: Vec<f64>,
    x_e_m: Vec<f64>,
    y_e_m: Vec<f64>,
    psi_e_rad: Vec<f64>,
    truth: TruthSummary,
    any_truth: bool,
    process_ms: Vec<f64>,
    frames_target_detected: usize,
    frames_with_error: usize,
    detections: usize,
}

impl Walker {
    fn walk(&mut self, d: Detected, dataset: &Dataset) -> (FrameRecord, Frame) {
        let target = dataset.spec.target();
        let time = Duration::from_nanos(d.frame.timestamp_ns);
        let m = self.tracker.measure(time, d.detections, None);
        let records: Vec<DetectionRecord> = m
            .detections
            .into_iter()
            .map(|(detection, pose)| DetectionRecord { detection, pose })
            .collect();
        let (target_detected, error) = (m.target_detected, m.error);
        let estimate = self.tracker.estimate(time).filter(|e| !e.lost);
        self.detections += records.len();
        self.frames_target_detected += usize::from(target_detected);
        self.frames_with_error += usize::from(error.is_some());
        self.process_ms.push(d.time_s * 1e3);
        let true_error = self.score(&d.frame, &records, target, error.as_ref(), dataset);
        let record = FrameRecord {
            index: d.frame.index,
            timestamp_ns: d.frame.timestamp_ns,
            place: d.frame.place.clone(),
            detections: records,
            target_detected,
            error,
            estimate,
            truth: d.frame.truth.clone(),
            true_error,
            process_time_s: d.time_s,
        };
        (record, d.frame)
    }

    fn score(
        &mut self,
        frame: &Frame,
        records: &[DetectionRecord],
        target: Option<u32>,
        error: Option<&TargetError>,
        dataset: &Dataset,
    ) -> Option<TargetError> {
        let truth = frame.truth.as_ref()?;
        self.any_truth = true;
        self.truth.frames_with_truth += 1;
        self.truth.detections_not_in_truth += records
            .iter()
            .filter(|r| !truth.tags.iter().any(|t| t.id == r.detection.id))
            .count();
        let tag = truth.tags.iter().find(|t| Some(t.id) == target)?;
        self.truth.frames_target_in_truth += 1;
        let true_error = target_error(&dataset.mount, &tag.T_cam_tag).ok();
        let Some(rec) = records.iter().find(|r| Some(r.detection.id) == target) else {
            return true_error;
        };
        self.truth.frames_target_detected += 1;
        for (c, t) in rec.detection.corners_px.iter().zip(&tag.corners_px) {
            self.corner_px.push((c - t).norm());
        }
        if let Some(p) = &rec.pose {
            self.translation_m
                .push((p.T_cam_tag.translation.vector - tag.T_cam_tag.translation.vector).norm());
            self.rotation_rad
                .push(p.T_cam_tag.rotation.angle_to(&tag.T_cam_tag.rotation));
        }
        if let (Some(m), Some(t)) = (error, true_error.as_ref()) {
            self.x_e_m.push((m.x_e_m - t.x_e_m).abs());
            self.y_e_m.push((m.y_e_m - t.y_e_m).abs());
            self.psi_e_rad
                .push(crate::model::wrap_angle(m.psi_e_rad - t.psi_e_rad).abs());
        }
        true_error
    }
}

/// Replays `dataset`: `sink` gets each frame's record and image in frame order (to write
/// outputs), `progress` is called after each batch.
///
/// # Errors
/// [`ReplayError`] for bad settings, a detector that cannot be built, or a failing sink.
/// Bad frames are not errors: they are counted in the summary's `skipped`.
pub fn replay(
    mut dataset: Dataset,
    settings: &ReplaySettings,
    mut sink: impl FnMut(&FrameRecord, &Frame) -> Result<(), String>,
    mut progress: impl FnMut(&ReplayProgress),
) -> Result<ReplaySummary, ReplayError> {
    if settings.every == 0 {
        return Err(ReplayError::Settings("--every must be at least 1".into()));
    }
    if !(1.0..=8.0).contains(&settings.decimate) {
        return Err(ReplayError::Settings(format!(
            "decimate {}: expected 1 to 8",
            settings.decimate
        )));
    }
    let start = Instant::now();
    let workers = Workers::new(&dataset, settings)?;
    let mut walker = Walker {
        tracker: TagTracker::new(
            dataset.mount,
            dataset.spec.target(),
            settings.ambiguity.clone(),
            &settings.estimator,
            FilterFrame::Body,
        )
        .map_err(|e| match e {
            PipelineError::Estimator(e) => ReplayError::from(e),
            PipelineError::Detector(e) => ReplayError::from(e),
        })?,
        corner_px: Vec::new(),
        translation_m: Vec::new(),
        rotation_rad: Vec::new(),
        x_e_m: Vec::new(),
        y_e_m: Vec::new(),
        psi_e_rad: Vec::new(),
        truth: TruthSummary::default(),
        any_truth: false,
        process_ms: Vec::new(),
        frames_target_detected: 0,
        frames_with_error: 0,
        detections: 0,
    };
    let mut skipped = SkipSummary::default();
    let add_skip = |s: Skip, skipped: &mut SkipSummary| {
        skipped.total += 1;
        *skipped
            .by_reason
            .entry(s.reason.name().to_string())
            .or_default() += 1;
        skipped.entries.push(s);
    };
    let mut frames_seen = 0usize;
    let mut not_selected = 0usize;
    let mut frames_read = 0usize;
    let mut done = 0usize;
    let batch_len = settings.batch.max(1);
    loop {
        // One batch in source order: frames to detect, skips kept in their place.
        let mut batch: Vec<Result<RawFrame, Skip>> = Vec::with_capacity(batch_len);
        for item in dataset.frames.by_ref() {
            match item {
                FrameItem::Frame(f) => {
                    frames_seen += 1;
                    if !(frames_seen - 1).is_multiple_of(settings.every) {
                        not_selected += 1;
                        continue;
                    }
                    batch.push(Ok(f));
                }
                FrameItem::Skip(s) => batch.push(Err(s)),
            }
            if batch.len() >= batch_len {
                break;
            }
        }
        if batch.is_empty() {
            break;
        }
        done += batch.len();
        let camera = &dataset.camera;
        let spec = &dataset.spec;
        let detected: Vec<Result<Detected, Skip>> = workers.pool.install(|| {
            batch
                .into_par_iter()
                .map(|item| item.and_then(|raw| detect_one(raw, &workers, camera, spec)))
                .collect()
        });
        for item in detected {
            match item {
                Ok(d) => {
                    frames_read += 1;
                    let (record, frame) = walker.walk(d, &dataset);
                    sink(&record, &frame).map_err(ReplayError::Sink)?;
                }
                Err(s) => add_skip(s, &mut skipped),
            }
        }
        progress(&ReplayProgress {
            done,
            frames: frames_read,
            elapsed_s: start.elapsed().as_secs_f64(),
        });
    }
    let wall = start.elapsed().as_secs_f64();
    let truth = walker.any_truth.then(|| {
        let mut t = std::mem::take(&mut walker.truth);
        t.corner_error_px = SeriesStats::of("corner error", &walker.corner_px);
        t.translation_error_m = SeriesStats::of("translation error", &walker.translation_m);
        t.rotation_error_rad = SeriesStats::of("rotation error", &walker.rotation_rad);
        t.x_e_error_m = SeriesStats::of("x_e error", &walker.x_e_m);
        t.y_e_error_m = SeriesStats::of("y_e error", &walker.y_e_m);
        t.psi_e_error_rad = SeriesStats::of("psi_e error", &walker.psi_e_rad);
        t
    });
    let detection_rate = match &truth {
        Some(t) if t.frames_target_in_truth > 0 => {
            Some(t.frames_target_detected as f64 / t.frames_target_in_truth as f64)
        }
        Some(_) => None,
        None => {
            (frames_read > 0).then(|| walker.frames_target_detected as f64 / frames_read as f64)
        }
    };
    Ok(ReplaySummary {
        dataset: dataset.path.display().to_string(),
        kind: dataset.kind.to_string(),
        target_id: dataset.spec.target(),
        decimate: settings.decimate,
        every: settings.every,
        frames_read,
        frames_not_selected: not_selected,
        skipped,
        frames_target_detected: walker.frames_target_detected,
        detection_rate,
        detections: walker.detections,
        frames_with_error: walker.frames_with_error,
        truth,
        process_time_ms: SeriesStats::of("process time", &walker.process_ms),
        wall_time_s: wall,
        frames_per_s: if wall > 0.0 {
            frames_read as f64 / wall
        } else {
            0.0
        },
    })
}
