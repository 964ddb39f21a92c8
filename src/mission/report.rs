//! A run's report: `summary.json` (outcome, steps, metrics), `telemetry.csv`,
//! `events.jsonl`, the paper's plots and `report.html` (all of it on one page), written into
//! the run's output directory. The steps' and settle steps' tables are built here once, for
//! the terminal (`quadboat run`) and the page alike.

use crate::mission::metrics::SettleMetrics;
pub use crate::mission::metrics::StepMetrics;
use crate::mission::runner::{FailureReason, MpcRunStats, Outcome, RunOutput};
use crate::report::run::write_run_page;
use crate::telemetry::plot::{plot_effort, plot_errors, plot_joints, plot_top_view, PlotError};
use crate::telemetry::plot_leg::plot_leg_end;
use crate::telemetry::plot_vision::{plot_camera_errors, plot_detection, SettleBand};
use crate::telemetry::table::{Align, Table};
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
    let page = write_run_page(&dir, &summary, &out.events, &plots)?;
    for p in plots {
        files.push(p.png);
        files.push(p.svg);
    }
    files.push(page);
    Ok((summary, files))
}

/// The steps' table as `quadboat run` prints it: step, kind, outcome, time, retries, the
/// tracking error's mean and largest distance (a leg step's leg-end error) and heading MAE.
pub fn steps_table(summary: &Summary) -> Table {
    let mut t = Table::new(&[
        ("step", Align::Left),
        ("kind", Align::Left),
        ("outcome", Align::Left),
        ("time s", Align::Right),
        ("retries", Align::Right),
        ("dist MAE mm", Align::Right),
        ("dist max mm", Align::Right),
        ("heading MAE rad", Align::Right),
    ]);
    for s in &summary.steps {
        let tr = s.metrics.tracking.as_ref();
        let leg = s.metrics.leg_tracking_error_m.as_ref();
        t.row([
            s.name.clone(),
            s.kind.clone(),
            s.outcome.as_str().to_string(),
            format!("{:.1}", s.duration_s),
            s.retries.to_string(),
            tr.map(|x| x.distance_mae_m)
                .or(leg.map(|l| l.mean))
                .map_or(String::new(), |v| format!("{:.2}", v * 1000.0)),
            tr.map(|x| x.distance_error_m.max)
                .or(leg.map(|l| l.max))
                .map_or(String::new(), |v| format!("{:.2}", v * 1000.0)),
            tr.map_or(String::new(), |x| format!("{:.4}", x.heading_mae_rad)),
        ]);
    }
    t
}

/// The settle metrics of each settle step that finished: one row per axis with its mean
/// absolute error and settling time (empty when no step has them).
pub fn settle_table(summary: &Summary) -> Table {
    let mut t = Table::new(&[
        ("step", Align::Left),
        ("axis", Align::Left),
        ("MAE", Align::Right),
        ("settling time s", Align::Right),
    ]);
    for s in &summary.steps {
        if let Some(m) = &s.metrics.settle {
            for (axis, unit, mae, settled) in settle_axes(m) {
                t.row([
                    s.name.clone(),
                    axis.to_string(),
                    format!("{mae:.4} {unit}"),
                    settled.map_or("not settled".to_string(), |v| format!("{v:.2}")),
                ]);
            }
        }
    }
    t
}

/// The axes of a settle step's metrics, by name: `(axis, unit, MAE, settling time s)`. The one
/// place that knows how [`SettleMetrics`] holds its axes.
fn settle_axes(m: &SettleMetrics) -> [(&'static str, &'static str, f64, Option<f64>); 3] {
    let [mae_x, mae_y, mae_psi] = m.mae.to_array();
    let [settle_x, settle_y, settle_psi] = m.settling_time_s.to_array();
    [
        ("x", "m", mae_x, settle_x),
        ("y", "m", mae_y, settle_y),
        ("psi", "rad", mae_psi, settle_psi),
    ]
}
