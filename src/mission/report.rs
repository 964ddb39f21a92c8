//! A run's report: `summary.json` (outcome, steps, metrics), `telemetry.csv`,
//! `events.jsonl` and the paper's plots, written into the run's output directory.

pub use crate::mission::metrics::StepMetrics;
use crate::mission::runner::{FailureReason, MpcRunStats, Outcome, RunOutput};
use crate::telemetry::plot::{plot_effort, plot_errors, plot_joints, plot_top_view, PlotError};
use crate::telemetry::plot_leg::plot_leg_end;
use crate::telemetry::plot_vision::{plot_camera_errors, plot_detection, SettleBand};
use crate::telemetry::writer::{write_json, RunRecorder, WriteError};
use crate::telemetry::TelemetryRow;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One step in the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepSummary {
    /// Name.
    pub name: String,
    /// Kind.
    pub kind: String,
    /// Outcome of its last run.
    pub outcome: Outcome,
    /// Time spent in it, s.
    pub duration_s: f64,
    /// Retries.
    pub retries: u32,
    /// Why it failed.
    pub failure: Option<String>,
    /// Its metrics.
    pub metrics: StepMetrics,
}

/// Whole-run metrics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunMetrics {
    /// MPC solves, fallbacks and iterations.
    pub mpc: MpcRunStats,
    /// Collisions recorded.
    pub collisions: usize,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Mission name.
    pub mission: String,
    /// Seed used.
    pub seed: u64,
    /// `success` or `failure`.
    pub outcome: Outcome,
    /// Why it failed.
    pub failure_reason: Option<FailureReason>,
    /// Detail of the failure.
    pub failure_detail: Option<String>,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Steps in mission order.
    pub steps: Vec<StepSummary>,
    /// Whole-run metrics.
    pub metrics: RunMetrics,
}

impl Summary {
    /// The summary of a run.
    pub fn of(out: &RunOutput) -> Self {
        Self {
            mission: out.mission.clone(),
            seed: out.seed,
            outcome: out.outcome,
            failure_reason: out.failure_reason,
            failure_detail: out.failure_detail.clone(),
            duration_s: out.duration_s,
            steps: out
                .steps
                .iter()
                .map(|s| StepSummary {
                    name: s.name.clone(),
                    kind: s.kind.clone(),
                    outcome: s.outcome,
                    duration_s: s.duration_s,
                    retries: s.retries,
                    failure: s.detail.clone(),
                    metrics: s.metrics.clone(),
                })
                .collect(),
            metrics: RunMetrics {
                mpc: out.mpc,
                collisions: out.events.iter().filter(|e| e.kind == "collision").count(),
            },
        }
    }
}

/// An error writing a report.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A data file could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// Writes the report of a run whose rows were kept in memory (`rows`, as the run's sink
/// received them): the data files first (telemetry, events, summary), then the plots, so a
/// plotting failure loses no data. Returns the summary and the files written.
///
/// # Errors
/// [`ReportError`] naming the file that could not be written.
pub fn write_report(
    dir: &Path,
    out: &RunOutput,
    rows: &[TelemetryRow],
) -> Result<(Summary, Vec<PathBuf>), ReportError> {
    let mut recorder = RunRecorder::create(dir)?;
    for row in rows {
        recorder.record(row.clone())?;
    }
    for e in &out.events {
        recorder.event(e.clone())?;
    }
    finish_report(recorder, out)
}

/// Each finished settle step's band and settling marks for the camera-error plot.
fn settle_bands(out: &RunOutput) -> Vec<SettleBand> {
    out.settle
        .iter()
        .map(|(step, m)| SettleBand {
            step: step.clone(),
            started_s: m.started_s,
            wanted: m.offset.to_array(),
            tolerance: m.tolerance.to_array(),
            settling_time_s: m.settling_time_s.to_array(),
        })
        .collect()
}

/// Completes the report of a run that streamed into `recorder` (its sink): flushes the
/// telemetry and events, then writes the summary and the plots. Returns the summary and the
/// files written.
///
/// # Errors
/// [`ReportError`] naming the file that could not be written, the first failed write of the
/// run among them.
pub fn finish_report(
    mut recorder: RunRecorder,
    out: &RunOutput,
) -> Result<(Summary, Vec<PathBuf>), ReportError> {
    let streamed = recorder.take_sink_error();
    let flushed = recorder.finish();
    if let Some(e) = streamed {
        return Err(e.into());
    }
    flushed?;
    let dir = recorder.dir().to_path_buf();
    let rows = recorder.rows();
    let summary = Summary::of(out);
    let mut files = vec![write_json(&dir, "summary.json", &summary)?];
    files.push(dir.join("telemetry.csv"));
    files.push(dir.join("events.jsonl"));
    let mut plots = vec![
        plot_top_view(&dir, &out.scene, rows, &out.events)?,
        plot_errors(&dir, rows)?,
        plot_effort(&dir, rows)?,
    ];
    let legs_moved = rows.first().is_some_and(|a| {
        rows.iter().any(|r| {
            r.joints_rad
                .iter()
                .flatten()
                .zip(a.joints_rad.iter().flatten())
                .any(|(x, y)| (x - y).abs() > 1e-6)
        })
    });
    if legs_moved {
        plots.push(plot_joints(&dir, rows)?);
    }
    if let Some(p) = plot_leg_end(&dir, rows)? {
        plots.push(p);
    }
    if rows.iter().any(|r| r.target_error_body.is_some()) {
        plots.push(plot_camera_errors(&dir, rows, &settle_bands(out))?);
    }
    if rows.iter().any(|r| r.tag_detected || r.target_tracked) {
        plots.push(plot_detection(&dir, rows)?);
    }
    for p in plots {
        files.push(p.png);
        files.push(p.svg);
    }
    Ok((summary, files))
}
