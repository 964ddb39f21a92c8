//! Per-step metrics, computed while the run's rows stream past to the telemetry sink: the
//! pose tracking errors of `track` steps, the camera errors of `settle` steps and the leg-end
//! errors of `leg_track` steps. Only the samples a metric needs are kept, per step; the rows
//! themselves are the sink's.
//!
//! A step's samples are the rows recorded under its own name (a phase label such as a track's
//! lead-in is not scored) during its last run: a step run again (a retry, a `goto` back)
//! starts its samples afresh, so a settle that succeeds on its retry is scored on that retry.

use crate::mission::spec::{MissionSpec, StepAction};
use crate::mission::steps::SettleTargets;
use crate::model::SimTime;
use crate::telemetry::stats::{ErrorStats, TrackingErrors, TrackingStats};
use crate::telemetry::TelemetryRow;
use serde::Serialize;

/// Settling metrics of a settle step: errors relative to the wanted offset, per body axis
/// (written labelled in `summary.json`: `mae: {x_m, y_m, psi_rad}`,
/// `settling_time_s: {x, y, psi}`), with what they were scored against.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SettleMetrics {
    /// When the scored run of the step started (a retry's start), s of mission time.
    pub started_s: f64,
    /// The wanted camera error: the tag's offset from the camera centre (`psi_rad` 0).
    pub offset: AxisValues,
    /// The tolerance on each axis around the offset.
    pub tolerance: AxisValues,
    /// Mean absolute camera error over the step.
    pub mae: AxisValues,
    /// Time from the step's start after which each axis stayed within tolerance, s (`None`:
    /// it never did).
    pub settling_time_s: AxisTimes,
}

/// A value per body axis of the camera error: `x_e`, `y_e` (m) and `psi_e` (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxisValues {
    /// Along the body's x axis (forward), m.
    pub x_m: f64,
    /// Along the body's y axis, m.
    pub y_m: f64,
    /// Heading, rad.
    pub psi_rad: f64,
}

impl AxisValues {
    /// From `[x, y, psi]`.
    pub fn from_array(a: [f64; 3]) -> Self {
        Self {
            x_m: a[0],
            y_m: a[1],
            psi_rad: a[2],
        }
    }

    /// As `[x, y, psi]` (m, m, rad), for a loop over the axes.
    pub fn to_array(self) -> [f64; 3] {
        [self.x_m, self.y_m, self.psi_rad]
    }
}

/// A time per body axis, s (`None` where there is none).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxisTimes {
    /// Of `x_e`.
    pub x: Option<f64>,
    /// Of `y_e`.
    pub y: Option<f64>,
    /// Of `psi_e`.
    pub psi: Option<f64>,
}

impl AxisTimes {
    /// From `[x, y, psi]`.
    pub fn from_array(a: [Option<f64>; 3]) -> Self {
        Self {
            x: a[0],
            y: a[1],
            psi: a[2],
        }
    }

    /// As `[x, y, psi]`, for a loop over the axes.
    pub fn to_array(self) -> [Option<f64>; 3] {
        [self.x, self.y, self.psi]
    }
}

/// Metrics of one step.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct StepMetrics {
    /// Pose tracking against the reference (track steps; the lead-in is not scored).
    pub tracking: Option<TrackingStats>,
    /// Leg-end tracking error, m (leg_track steps).
    pub leg_tracking_error_m: Option<ErrorStats>,
    /// Camera-error MAE and settling times (settle steps that finished).
    pub settle: Option<SettleMetrics>,
}

/// What a step's metric needs of its rows.
#[derive(Debug, Clone, Default)]
enum Samples {
    /// Nothing.
    #[default]
    None,
    /// The pose against the reference (track steps).
    Tracking(TrackingErrors),
    /// The tracked target's body-frame error at each time, s (settle steps).
    Camera(Vec<(f64, [f64; 3])>),
}

/// The samples of every step of a run, gathered row by row.
#[derive(Debug, Clone)]
pub struct MetricsRecorder {
    names: Vec<String>,
    samples: Vec<Samples>,
    /// When each step last started.
    starts: Vec<SimTime>,
}

impl MetricsRecorder {
    /// An empty recorder for the steps of `spec`.
    pub fn new(spec: &MissionSpec) -> Self {
        let samples = spec
            .steps
            .iter()
            .map(|s| match s.action {
                StepAction::Track(_) => Samples::Tracking(TrackingErrors::default()),
                StepAction::Settle(_) => Samples::Camera(Vec::new()),
                _ => Samples::None,
            })
            .collect();
        Self {
            names: spec.steps.iter().map(|s| s.name.clone()).collect(),
            samples,
            starts: vec![SimTime::ZERO; spec.steps.len()],
        }
    }

    /// Step `index` starts (again) at `now`: its samples so far are dropped. An index past
    /// the mission's steps is ignored.
    pub fn started(&mut self, index: usize, now: SimTime) {
        if let Some(start) = self.starts.get_mut(index) {
            *start = now;
        }
        match self.samples.get_mut(index) {
            Some(Samples::Tracking(e)) => *e = TrackingErrors::default(),
            Some(Samples::Camera(e)) => e.clear(),
            Some(Samples::None) | None => {}
        }
    }

    /// When step `index` last started (zero before it has, or past the mission's steps).
    pub fn last_start(&self, index: usize) -> SimTime {
        self.starts.get(index).copied().unwrap_or(SimTime::ZERO)
    }

    /// Takes what step `index`'s metric needs of `row`, a row recorded while it ran.
    pub fn observe(&mut self, index: usize, row: &TelemetryRow) {
        if self.names.get(index) != Some(&row.step) {
            return;
        }
        match self.samples.get_mut(index) {
            Some(Samples::Tracking(e)) => e.push(row),
            Some(Samples::Camera(e)) => {
                if let Some(error) = row.target_error_body {
                    e.push((row.time_s, error));
                }
            }
            Some(Samples::None) | None => {}
        }
    }

    /// The settle metrics of step `index`, which started at `started` (the run that
    /// finished), against `targets`.
    pub fn settle(&self, index: usize, started: SimTime, targets: &SettleTargets) -> SettleMetrics {
        let Some(Samples::Camera(samples)) = self.samples.get(index) else {
            return settle_metrics(&[], targets, started.as_secs_f64());
        };
        let t0 = started.as_secs_f64();
        let offset = targets.offset;
        let relative: Vec<(f64, [f64; 3])> = samples
            .iter()
            .map(|(t, e)| (t - t0, [e[0] - offset[0], e[1] - offset[1], e[2]]))
            .collect();
        settle_metrics(&relative, targets, t0)
    }

    /// The tracking statistics of step `index` (track steps with a reference sample).
    pub fn tracking(&self, index: usize) -> Option<TrackingStats> {
        match self.samples.get(index) {
            Some(Samples::Tracking(e)) => TrackingStats::of(e).ok(),
            _ => None,
        }
    }
}

/// MAE and settling time of each axis of `samples` (time from the step's start at
/// `started_s`, error).
fn settle_metrics(
    samples: &[(f64, [f64; 3])],
    targets: &SettleTargets,
    started_s: f64,
) -> SettleMetrics {
    let times: Vec<f64> = samples.iter().map(|s| s.0).collect();
    let mut mae = [0.0; 3];
    let mut settling = [None; 3];
    for axis in 0..3 {
        let e: Vec<f64> = samples.iter().map(|s| s.1[axis]).collect();
        if !e.is_empty() {
            mae[axis] = e.iter().map(|x| x.abs()).sum::<f64>() / e.len() as f64;
        }
        settling[axis] = crate::telemetry::stats::settling_time_s(
            &times,
            &e,
            targets.tolerance[axis],
            targets.dwell_s,
        )
        .ok()
        .flatten();
    }
    SettleMetrics {
        started_s,
        offset: AxisValues::from_array([targets.offset[0], targets.offset[1], 0.0]),
        tolerance: AxisValues::from_array(targets.tolerance),
        mae: AxisValues::from_array(mae),
        settling_time_s: AxisTimes::from_array(settling),
    }
}
