//! A run's `report.html`: the outcome, the steps' and settle tables, every plot the run drew
//! (inline SVG) and the events timeline, under the tool version and commit.

use super::html::{svg_element, Page};
use super::REPORT_HTML;
use crate::mission::report::{settle_table, steps_table, Summary};
use crate::telemetry::plot::PlotFiles;
use crate::telemetry::record::Event;
use crate::telemetry::table::{Align, Table};
use crate::telemetry::writer::WriteError;
use std::path::{Path, PathBuf};

/// Writes `dir/report.html` for a run with this summary and events, inlining the SVG file of
/// each of `plots` in order. Returns the path.
///
/// # Errors
/// [`WriteError::Io`] naming a plot that cannot be read or the page that cannot be written.
pub fn write_run_page(
    dir: &Path,
    summary: &Summary,
    events: &[Event],
    plots: &[PlotFiles],
) -> Result<PathBuf, WriteError> {
    let figures = plots
        .iter()
        .map(|p| Ok((plot_caption(&p.svg), svg_element(&p.svg)?)))
        .collect::<Result<Vec<_>, WriteError>>()?;
    run_page(summary, events, &figures).write(dir, REPORT_HTML)
}

/// The page of a run: `figures` are `(caption, SVG element)`.
pub fn run_page(summary: &Summary, events: &[Event], figures: &[(String, String)]) -> Page {
    let mut page = Page::new(&format!("Run of mission {}", summary.mission));
    page.paragraph(
        Some("meta"),
        &format!("quadboat {}, seed {}", crate::VERSION_LINE, summary.seed),
    );
    page.heading(2, "Outcome").table(&outcome_table(summary));
    page.heading(2, "Steps").table(&steps_table(summary));
    let settle = settle_table(summary);
    if !settle.is_empty() {
        page.heading(2, "Settling").table(&settle);
    }
    if !figures.is_empty() {
        page.heading(2, "Plots");
        for (caption, svg) in figures {
            page.figure(caption, svg);
        }
    }
    page.heading(2, "Events");
    if events.is_empty() {
        page.paragraph(None, "No events were recorded.");
    } else {
        page.table(&events_table(events));
    }
    page
}

/// The run's outcome, failure, duration and whole-run metrics, one per row.
fn outcome_table(s: &Summary) -> Table {
    let mut t = Table::new(&[("what", Align::Left), ("value", Align::Left)]);
    t.row(["mission", s.mission.as_str()]);
    t.row(["outcome", s.outcome.as_str()]);
    if let Some(reason) = s.failure_reason {
        t.row(["failure reason", reason.as_str()]);
    }
    if let Some(detail) = &s.failure_detail {
        t.row(["failure detail", detail.as_str()]);
    }
    t.row([
        "simulated duration".to_string(),
        format!("{:.1} s", s.duration_s),
    ]);
    let mpc = &s.metrics.mpc;
    t.row([
        "MPC".to_string(),
        format!(
            "{} solves ({} without an active bound), {} fallbacks, {:.1} iterations on average, \
             {} at most",
            mpc.solves, mpc.equality_solves, mpc.fallbacks, mpc.mean_iterations, mpc.max_iterations
        ),
    ]);
    t.row(["collisions".to_string(), s.metrics.collisions.to_string()]);
    t
}

/// The events as `events.jsonl` holds them: time, kind, step, detail.
fn events_table(events: &[Event]) -> Table {
    let mut t = Table::new(&[
        ("time s", Align::Right),
        ("kind", Align::Left),
        ("step", Align::Left),
        ("detail", Align::Left),
    ]);
    for e in events {
        t.row([
            format!("{:.3}", e.time_s),
            e.kind.as_str().to_string(),
            e.step.clone().unwrap_or_default(),
            e.detail.clone(),
        ]);
    }
    t
}

/// A plot's caption: its file name without the extension, underscores as spaces.
fn plot_caption(svg: &Path) -> String {
    svg.file_stem()
        .map_or(String::new(), |s| s.to_string_lossy().replace('_', " "))
}
