//! A run's report: `summary.json` (outcome, steps, metrics), `telemetry.csv`,
//! `events.jsonl` and the paper's plots, written into the run's output directory.

use crate::mission::runner::{
    FailureReason, MpcRunStats, Outcome, RunOutput, SettleMetrics, StepRecord,
};
use crate::telemetry::plot::{plot_effort, plot_errors, plot_joints, plot_top_view, PlotError};
use crate::telemetry::stats::{tracking_stats, ErrorStats, TrackingStats};
use crate::telemetry::writer::{write_json, RunRecorder, WriteError};
use crate::telemetry::TelemetryRow;
use serde::Serialize;
use std::path::{Path, PathBuf};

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

fn step_metrics(out: &RunOutput, step: &StepRecord) -> StepMetrics {
    let rows: Vec<TelemetryRow> = out
        .rows
        .iter()
        .filter(|r| r.step == step.name)
        .cloned()
        .collect();
    let tracking = (step.kind == "track")
        .then(|| tracking_stats(&rows).ok())
        .flatten();
    let leg: Vec<f64> = out
        .leg_errors
        .iter()
        .filter(|(_, s, _)| *s == step.name)
        .map(|(_, _, e)| *e)
        .collect();
    StepMetrics {
        tracking,
        leg_tracking_error_m: ErrorStats::from_samples("leg error", &leg).ok(),
        settle: out
            .settle
            .iter()
            .rev()
            .find(|(s, _)| *s == step.name)
            .map(|(_, m)| *m),
    }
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
                    metrics: step_metrics(out, s),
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

/// Writes the data files first (telemetry, events, summary), then the plots, so a plotting
/// failure loses no data. Returns the summary.
///
/// # Errors
/// [`ReportError`] naming the file that could not be written.
pub fn write_report(dir: &Path, out: &RunOutput) -> Result<(Summary, Vec<PathBuf>), ReportError> {
    let mut recorder = RunRecorder::create(dir)?;
    for row in &out.rows {
        recorder.record(row.clone())?;
    }
    for e in &out.events {
        recorder.event(e.clone())?;
    }
    recorder.finish()?;
    let summary = Summary::of(out);
    let mut files = vec![write_json(dir, "summary.json", &summary)?];
    files.push(dir.join("telemetry.csv"));
    files.push(dir.join("events.jsonl"));
    let mut plots = vec![
        plot_top_view(dir, &out.scene, &out.rows)?,
        plot_errors(dir, &out.rows)?,
        plot_effort(dir, &out.rows)?,
    ];
    let legs_moved = out.rows.first().zip(out.rows.last()).is_some_and(|(a, _)| {
        out.rows.iter().any(|r| {
            r.joints_rad
                .iter()
                .flatten()
                .zip(a.joints_rad.iter().flatten())
                .any(|(x, y)| (x - y).abs() > 1e-6)
        })
    });
    if legs_moved {
        plots.push(plot_joints(dir, &out.rows)?);
    }
    for p in plots {
        files.push(p.png);
        files.push(p.svg);
    }
    Ok((summary, files))
}
