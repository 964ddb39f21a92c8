//! A campaign's reports, computed from its trial records sorted by trial: `summary.json`
//! (overall and per sweep point: trials, successes, success rate, Wilson 95 % interval,
//! completion times, failure causes), `report.md` with the tables, and the plots (success rate
//! against the swept parameter with its interval band, the completion-time histogram, the
//! failure causes) as PNG and SVG.

use crate::eval::record::{StepOutcome, TrialRecord};
use crate::eval::spec::Campaign;
use crate::eval::stats::{wilson_interval, TimeStats, Z95};
use crate::telemetry::plot::{
    padded, render, text, tick_decimals, tick_label, Figure, PlotError, PlotSize, FONT, LABEL_PX,
    MARGIN_PX, SERIES, TITLE_PX, X_LABEL_AREA_PX, Y_LABEL_AREA_PX,
};
use crate::telemetry::writer::{write_json, WriteError};
use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// An error writing a campaign's reports.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A data file could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A trial's own run report (`--keep-runs`) could not be written.
    #[error("cannot write a trial's run report: {0}")]
    Run(String),
}

/// Time statistics of one step over the trials that ran it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepTimes {
    /// Step name.
    pub name: String,
    /// Trials that ran the step.
    pub trials: u64,
    /// Trials in which it failed.
    pub failures: u64,
    /// Time spent in it, s.
    pub duration_s: Option<TimeStats>,
}

/// Statistics of a set of trials.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialStats {
    /// Trials.
    pub trials: u64,
    /// Successes.
    pub successes: u64,
    /// `successes / trials` (`null` without trials).
    pub success_rate: Option<f64>,
    /// Wilson score 95 % interval of the success rate.
    pub ci95: [f64; 2],
    /// Mission duration of the successful trials, s.
    pub completion_time_s: Option<TimeStats>,
    /// Failed trials by failure reason.
    pub failures: BTreeMap<String, u64>,
    /// Failed trials by the step that ended them (the first failed step in mission order).
    pub failed_steps: BTreeMap<String, u64>,
    /// Per-step times, in mission order.
    pub steps: Vec<StepTimes>,
}

impl TrialStats {
    /// The statistics of `records`.
    pub fn of<'a>(records: impl IntoIterator<Item = &'a TrialRecord>) -> Self {
        let records: Vec<&TrialRecord> = records.into_iter().collect();
        let trials = records.len() as u64;
        let successes = records.iter().filter(|r| r.success()).count() as u64;
        let times: Vec<f64> = records
            .iter()
            .filter(|r| r.success())
            .map(|r| r.duration_s)
            .collect();
        let mut failures = BTreeMap::new();
        let mut failed_steps = BTreeMap::new();
        for r in records.iter().filter(|r| !r.success()) {
            let reason = r
                .failure_reason
                .map_or("unknown", |f| f.as_str())
                .to_string();
            *failures.entry(reason).or_insert(0) += 1;
            // The first failed step in mission order: with retries, a later step's failed
            // run sent the mission back to it, and it ended the mission.
            if let Some(s) = r.steps.iter().find(|s| s.outcome == StepOutcome::Failure) {
                *failed_steps.entry(s.name.clone()).or_insert(0) += 1;
            }
        }
        let mut order: Vec<String> = Vec::new();
        let mut listed: std::collections::HashSet<&str> = std::collections::HashSet::new();
        for r in &records {
            for s in &r.steps {
                if listed.insert(&s.name) {
                    order.push(s.name.clone());
                }
            }
        }
        let steps = order
            .into_iter()
            .map(|name| {
                let runs: Vec<_> = records
                    .iter()
                    .filter_map(|r| {
                        r.steps
                            .iter()
                            .find(|s| s.name == name && s.outcome != StepOutcome::NotRun)
                    })
                    .collect();
                let durations: Vec<f64> = runs.iter().map(|s| s.duration_s).collect();
                StepTimes {
                    trials: runs.len() as u64,
                    failures: runs
                        .iter()
                        .filter(|s| s.outcome == StepOutcome::Failure)
                        .count() as u64,
                    duration_s: TimeStats::of(&durations),
                    name,
                }
            })
            .collect();
        Self {
            trials,
            successes,
            success_rate: (trials > 0).then(|| successes as f64 / trials as f64),
            ci95: wilson_interval(successes, trials, Z95),
            completion_time_s: TimeStats::of(&times),
            failures,
            failed_steps,
            steps,
        }
    }
}

/// One sweep point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointSummary {
    /// Index of the point (row-major over the grid).
    pub point: usize,
    /// The swept values, by parameter name.
    pub values: BTreeMap<String, serde_json::Value>,
    /// Its statistics.
    #[serde(flatten)]
    pub stats: TrialStats,
}

/// The sweep part of the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepSummary {
    /// The swept parameters, in campaign order.
    pub parameters: Vec<String>,
    /// The points.
    pub points: Vec<PointSummary>,
}

/// What a merge allowed to be incomplete (`eval merge --partial`) lacks.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Partial {
    /// Trials of the campaign without a record in the merged outputs.
    pub missing_trials: u64,
    /// Of the campaign's trials in all.
    pub of_trials: u64,
    /// The shards (`K/N`) that none of the merged outputs ran.
    pub missing_shards: Vec<String>,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CampaignSummary {
    /// Campaign name.
    pub campaign: String,
    /// Base mission name.
    pub mission: String,
    /// Campaign seed.
    pub seed: u64,
    /// Perception mode of the trials.
    pub perception: String,
    /// All trials together.
    #[serde(flatten)]
    pub overall: TrialStats,
    /// Per sweep point (absent without a sweep).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sweep: Option<SweepSummary>,
    /// Present when the summary is of an incomplete merge: what it lacks.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub partial: Option<Partial>,
}

impl CampaignSummary {
    /// The summary of `records` (sorted by trial) of `campaign`.
    pub fn of(campaign: &Campaign, records: &[TrialRecord]) -> Self {
        let text_of = |path: &str| {
            let mut node = &campaign.base;
            for key in path.split('.') {
                node = &node[key];
            }
            node.as_str().unwrap_or_default().to_string()
        };
        let sweep = (!campaign.spec.sweep.is_empty()).then(|| {
            let names: Vec<String> = campaign.spec.sweep.iter().map(|s| s.path.clone()).collect();
            SweepSummary {
                points: campaign
                    .sweep_points()
                    .iter()
                    .enumerate()
                    .map(|(point, values)| PointSummary {
                        point,
                        values: names
                            .iter()
                            .cloned()
                            .zip(values.iter().map(|v| {
                                serde_json::to_value(v).unwrap_or(serde_json::Value::Null)
                            }))
                            .collect(),
                        stats: TrialStats::of(records.iter().filter(|r| r.point == point)),
                    })
                    .collect(),
                parameters: names,
            }
        });
        let perception = text_of("perception.mode");
        Self {
            campaign: campaign.spec.name.clone(),
            mission: text_of("name"),
            seed: campaign.spec.seed,
            perception: if perception.is_empty() {
                "model".into()
            } else {
                perception
            },
            overall: TrialStats::of(records),
            sweep,
            partial: None,
        }
    }
}

/// Writes `summary.json` first, then `report.md` and the plots, so a plotting failure loses
/// no numbers. Returns the summary.
///
/// # Errors
/// [`ReportError`] naming the file.
pub fn write_reports(
    dir: &Path,
    campaign: &Campaign,
    records: &[TrialRecord],
) -> Result<CampaignSummary, ReportError> {
    write_partial_reports(dir, campaign, records, None)
}

/// [`write_reports`] of an incomplete merge: the summary says what it lacks.
///
/// # Errors
/// [`ReportError`] naming the file.
pub fn write_partial_reports(
    dir: &Path,
    campaign: &Campaign,
    records: &[TrialRecord],
    partial: Option<Partial>,
) -> Result<CampaignSummary, ReportError> {
    let summary = CampaignSummary {
        partial,
        ..CampaignSummary::of(campaign, records)
    };
    write_json(dir, "summary.json", &summary)?;
    let mut plots = Vec::new();
    if let Some(sweep) = &summary.sweep {
        if let Some(figure) = SuccessCurve::new(campaign, sweep) {
            render(dir, "success_rate", PlotSize::default(), &figure)?;
            plots.push(("Success rate against the swept parameter", "success_rate"));
        }
    }
    let times: Vec<f64> = records
        .iter()
        .filter(|r| r.success())
        .map(|r| r.duration_s)
        .collect();
    if !times.is_empty() {
        render(
            dir,
            "completion_time",
            PlotSize::default(),
            &Histogram { samples: times },
        )?;
        plots.push((
            "Completion time of the successful trials",
            "completion_time",
        ));
    }
    if !summary.overall.failures.is_empty() {
        let bars = Bars {
            bars: summary
                .overall
                .failures
                .iter()
                .map(|(k, v)| (k.clone(), *v as f64))
                .collect(),
        };
        render(dir, "failures", PlotSize::default(), &bars)?;
        plots.push(("Failure causes", "failures"));
    }
    let md = markdown(&summary, &plots);
    let path = dir.join("report.md");
    std::fs::write(&path, md).map_err(|source| WriteError::Io { path, source })?;
    Ok(summary)
}

fn pct(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{:.1} %", 100.0 * v))
}

fn ci(c: [f64; 2]) -> String {
    format!("{:.1}-{:.1} %", 100.0 * c[0], 100.0 * c[1])
}

fn times(t: Option<TimeStats>) -> [String; 3] {
    t.map_or(["-".into(), "-".into(), "-".into()], |t| {
        [
            format!("{:.1}", t.mean),
            format!("{:.1}", t.median),
            format!("{:.1}", t.p90),
        ]
    })
}

fn markdown(s: &CampaignSummary, plots: &[(&str, &str)]) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Campaign `{}`\n", s.campaign);
    let _ = writeln!(
        md,
        "Mission `{}`, perception `{}`, campaign seed {}. Intervals are Wilson score 95 %.\n",
        s.mission, s.perception, s.seed
    );
    if let Some(p) = &s.partial {
        partial_note(&mut md, p);
    }
    let _ = writeln!(md, "## Overall\n");
    let _ = writeln!(
        md,
        "| trials | successes | success rate | 95 % CI | mean time s | median s | p90 s |"
    );
    let _ = writeln!(md, "|---:|---:|---:|---:|---:|---:|---:|");
    let o = &s.overall;
    let [mean, median, p90] = times(o.completion_time_s);
    let _ = writeln!(
        md,
        "| {} | {} | {} | {} | {mean} | {median} | {p90} |\n",
        o.trials,
        o.successes,
        pct(o.success_rate),
        ci(o.ci95)
    );
    if let Some(sweep) = &s.sweep {
        sweep_table(&mut md, sweep);
    }
    failure_tables(&mut md, o);
    let _ = writeln!(md, "## Steps\n");
    let _ = writeln!(
        md,
        "| step | trials | failures | mean s | median s | p90 s |\n|---|---:|---:|---:|---:|---:|"
    );
    for st in &o.steps {
        let [mean, median, p90] = times(st.duration_s);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {mean} | {median} | {p90} |",
            st.name, st.trials, st.failures
        );
    }
    let _ = writeln!(md);
    if !plots.is_empty() {
        let _ = writeln!(md, "## Plots\n");
        for (title, stem) in plots {
            let _ = writeln!(md, "![{title}]({stem}.png) ([SVG]({stem}.svg))\n");
        }
    }
    md
}

/// The note of a partial merge: how many trials are missing, and which shards.
fn partial_note(md: &mut String, p: &Partial) {
    let shards = if p.missing_shards.is_empty() {
        String::new()
    } else {
        format!(" (shards {} not merged)", p.missing_shards.join(", "))
    };
    let _ = writeln!(
        md,
        "**Partial:** {} of the campaign's {} trials are missing{shards}; every figure \
         below is of the trials present.\n",
        p.missing_trials, p.of_trials
    );
}

/// The table of sweep points: the swept values, then each point's statistics.
fn sweep_table(md: &mut String, sweep: &SweepSummary) {
    let _ = writeln!(md, "## Per sweep point\n");
    let head: String = sweep
        .parameters
        .iter()
        .map(|p| format!("| `{p}` "))
        .collect();
    let _ = writeln!(
        md,
        "{head}| trials | successes | success rate | 95 % CI | mean time s | median s | p90 s |"
    );
    let _ = writeln!(
        md,
        "{}|---:|---:|---:|---:|---:|---:|---:|",
        "|---:".repeat(sweep.parameters.len())
    );
    for p in &sweep.points {
        let vals: String = sweep
            .parameters
            .iter()
            .map(|k| {
                format!(
                    "| {} ",
                    p.values.get(k).map_or(String::new(), |v| v.to_string())
                )
            })
            .collect();
        let [mean, median, p90] = times(p.stats.completion_time_s);
        let _ = writeln!(
            md,
            "{vals}| {} | {} | {} | {} | {mean} | {median} | {p90} |",
            p.stats.trials,
            p.stats.successes,
            pct(p.stats.success_rate),
            ci(p.stats.ci95)
        );
    }
    let _ = writeln!(md);
}

/// The failure causes and the steps that failed.
fn failure_tables(md: &mut String, o: &TrialStats) {
    let failed = o.trials - o.successes;
    let _ = writeln!(md, "## Failure causes\n");
    if o.failures.is_empty() {
        let _ = writeln!(md, "No trial failed.\n");
        return;
    }
    let _ = writeln!(md, "| reason | trials | share of failures |");
    let _ = writeln!(md, "|---|---:|---:|");
    for (k, v) in &o.failures {
        let _ = writeln!(
            md,
            "| {k} | {v} | {:.1} % |",
            100.0 * *v as f64 / failed.max(1) as f64
        );
    }
    let _ = writeln!(md, "\n| failed step | trials |\n|---|---:|");
    for (k, v) in &o.failed_steps {
        let _ = writeln!(md, "| {k} | {v} |");
    }
    let _ = writeln!(md);
}

/// `(x, rate, lo, hi)` of one sweep point.
type CurvePoint = (f64, f64, f64, f64);

/// Success rate with its Wilson band against the first swept parameter; one curve per value
/// of the second. Grid values that are not numbers are placed at their index.
struct SuccessCurve {
    x_label: String,
    /// `(label, points)`.
    curves: Vec<(String, Vec<CurvePoint>)>,
}

impl SuccessCurve {
    fn new(campaign: &Campaign, sweep: &SweepSummary) -> Option<Self> {
        let first = campaign.spec.sweep.first()?;
        let xs: Vec<f64> = first
            .values
            .iter()
            .enumerate()
            .map(|(k, v)| v.as_f64().unwrap_or(k as f64))
            .collect();
        let inner = campaign.spec.sweep.get(1).map_or(1, |s| s.values.len());
        let curves = (0..inner)
            .map(|j| {
                let label = campaign.spec.sweep.get(1).map_or(String::new(), |s| {
                    format!(
                        "{} = {}",
                        s.path,
                        serde_json::to_string(&s.values[j]).unwrap_or_default()
                    )
                });
                let pts = xs
                    .iter()
                    .enumerate()
                    .filter_map(|(i, x)| {
                        let p = &sweep.points.get(i * inner + j)?.stats;
                        Some((*x, p.success_rate?, p.ci95[0], p.ci95[1]))
                    })
                    .collect();
                (label, pts)
            })
            .collect();
        Some(Self {
            x_label: first.path.clone(),
            curves,
        })
    }
}

impl Figure for SuccessCurve {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(text)?;
        let xs = self.curves.iter().flat_map(|(_, p)| p.iter().map(|q| q.0));
        let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
        let (x0, x1) = padded(lo, hi);
        let xd = tick_decimals(x1 - x0);
        let x_fmt = move |v: &f64| tick_label(*v, xd);
        let mut chart = ChartBuilder::on(root)
            .caption("Success rate (Wilson 95 % band)", (FONT, TITLE_PX))
            .margin(MARGIN_PX)
            .x_label_area_size(X_LABEL_AREA_PX)
            .y_label_area_size(Y_LABEL_AREA_PX)
            .build_cartesian_2d(x0..x1, 0.0..1.0)
            .map_err(text)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc("success rate")
            .x_label_formatter(&x_fmt)
            .label_style((FONT, LABEL_PX))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(text)?;
        for (k, (label, pts)) in self.curves.iter().enumerate() {
            let color = SERIES[k % SERIES.len()];
            let band: Vec<(f64, f64)> = pts
                .iter()
                .map(|p| (p.0, p.3))
                .chain(pts.iter().rev().map(|p| (p.0, p.2)))
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(band, color.mix(0.2))))
                .map_err(text)?;
            chart
                .draw_series(
                    pts.iter()
                        .map(|p| Circle::new((p.0, p.1), 4, color.filled())),
                )
                .map_err(text)?;
            let series = chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|p| (p.0, p.1)),
                    color.stroke_width(2),
                ))
                .map_err(text)?;
            if !label.is_empty() {
                series.label(label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            }
        }
        if self.curves.len() > 1 {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerLeft)
                .label_font((FONT, LABEL_PX))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(120, 120, 120))
                .draw()
                .map_err(text)?;
        }
        Ok(())
    }
}

/// A count axis label: whole numbers only (a tick at 0.5 would read as a duplicate).
fn count_label(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{v:.0}")
    } else {
        String::new()
    }
}

/// A histogram of completion times; `ceil(sqrt(n))` bins, 5 to 40.
struct Histogram {
    samples: Vec<f64>,
}

impl Figure for Histogram {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(text)?;
        let lo = self.samples.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = self
            .samples
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let (x0, x1) = padded(lo, hi);
        let bins = ((self.samples.len() as f64).sqrt().ceil() as usize).clamp(5, 40);
        let width = (x1 - x0) / bins as f64;
        let mut counts = vec![0u64; bins];
        for x in &self.samples {
            let k = (((x - x0) / width) as usize).min(bins - 1);
            counts[k] += 1;
        }
        let top = counts.iter().copied().max().unwrap_or(1) as f64 * 1.1;
        let xd = tick_decimals(x1 - x0);
        let x_fmt = move |v: &f64| tick_label(*v, xd);
        let y_fmt = |v: &f64| count_label(*v);
        let mut chart = ChartBuilder::on(root)
            .caption("Completion time of successful trials", (FONT, TITLE_PX))
            .margin(MARGIN_PX)
            .x_label_area_size(X_LABEL_AREA_PX)
            .y_label_area_size(Y_LABEL_AREA_PX)
            .build_cartesian_2d(x0..x1, 0.0..top.max(1.0))
            .map_err(text)?;
        chart
            .configure_mesh()
            .x_desc("completion time (s)")
            .y_desc("trials")
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .label_style((FONT, LABEL_PX))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(text)?;
        chart
            .draw_series(counts.iter().enumerate().map(|(k, c)| {
                let a = x0 + k as f64 * width;
                Rectangle::new([(a, 0.0), (a + width, *c as f64)], SERIES[0].filled())
            }))
            .map_err(text)?;
        Ok(())
    }
}

/// A bar chart of named counts.
struct Bars {
    bars: Vec<(String, f64)>,
}

impl Figure for Bars {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(text)?;
        let n = self.bars.len();
        let top = self.bars.iter().map(|b| b.1).fold(1.0, f64::max) * 1.1;
        let names: Vec<String> = self.bars.iter().map(|b| b.0.clone()).collect();
        let x_fmt = move |v: &f64| {
            let k = v.round();
            if (v - k).abs() < 1e-6 && k >= 0.0 {
                names.get(k as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        };
        let y_fmt = |v: &f64| count_label(*v);
        let mut chart = ChartBuilder::on(root)
            .caption("Failure causes", (FONT, TITLE_PX))
            .margin(MARGIN_PX)
            .x_label_area_size(X_LABEL_AREA_PX)
            .y_label_area_size(Y_LABEL_AREA_PX)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..top)
            .map_err(text)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n.max(1) * 2 + 1)
            .y_desc("failed trials")
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .label_style((FONT, LABEL_PX))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(text)?;
        chart
            .draw_series(self.bars.iter().enumerate().map(|(k, (_, v))| {
                let x = k as f64;
                Rectangle::new([(x - 0.35, 0.0), (x + 0.35, *v)], SERIES[3].filled())
            }))
            .map_err(text)?;
        // The count above each bar, with its name: tick positions are the library's choice.
        chart
            .draw_series(self.bars.iter().enumerate().map(|(k, (name, v))| {
                Text::new(
                    format!("{name}: {v}"),
                    (k as f64 - 0.35, v + 0.06 * top),
                    (FONT, LABEL_PX),
                )
            }))
            .map_err(text)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::record::{TrialMetrics, TrialStep};
    use crate::mission::runner::{FailureReason, Outcome};

    fn step(name: &str, outcome: StepOutcome, duration_s: f64) -> TrialStep {
        TrialStep {
            name: name.into(),
            outcome,
            duration_s,
            retries: 0,
        }
    }

    fn trial(
        index: u64,
        duration_s: f64,
        steps: Vec<TrialStep>,
        reason: Option<FailureReason>,
    ) -> TrialRecord {
        TrialRecord {
            point: 0,
            index,
            seed: index,
            parameters: BTreeMap::new(),
            outcome: if reason.is_none() {
                Outcome::Success
            } else {
                Outcome::Failure
            },
            failure_reason: reason,
            failure_detail: None,
            duration_s,
            steps,
            metrics: TrialMetrics {
                mpc_solves: 0,
                mpc_fallbacks: 0,
                collisions: 0,
            },
        }
    }

    #[test]
    fn stats_count_outcomes_causes_and_steps_that_ran() {
        let records = [
            trial(
                0,
                10.0,
                vec![
                    step("a", StepOutcome::Success, 4.0),
                    step("b", StepOutcome::Success, 6.0),
                ],
                None,
            ),
            trial(
                1,
                30.0,
                vec![
                    step("a", StepOutcome::Success, 2.0),
                    step("b", StepOutcome::Success, 28.0),
                ],
                None,
            ),
            // Failed in `a` by timeout; `b` never ran.
            trial(
                2,
                9.0,
                vec![
                    step("a", StepOutcome::Failure, 9.0),
                    step("b", StepOutcome::NotRun, 0.0),
                ],
                Some(FailureReason::StepTimeout),
            ),
            // `b` failed, sent back to `a`, which then failed: `a` ended it.
            trial(
                3,
                12.0,
                vec![
                    step("a", StepOutcome::Failure, 7.0),
                    step("b", StepOutcome::Failure, 5.0),
                ],
                Some(FailureReason::StepFailed),
            ),
        ];
        let s = TrialStats::of(&records);
        assert_eq!((s.trials, s.successes), (4, 2));
        assert_eq!(s.success_rate, Some(0.5));
        assert_eq!(s.ci95, wilson_interval(2, 4, Z95));
        let t = s.completion_time_s.unwrap();
        assert_eq!((t.mean, t.median), (20.0, 20.0));
        assert_eq!(
            s.failures,
            BTreeMap::from([("step_failed".into(), 1), ("step_timeout".into(), 1)])
        );
        assert_eq!(s.failed_steps, BTreeMap::from([("a".into(), 2)]));
        let names: Vec<_> = s.steps.iter().map(|x| x.name.as_str()).collect();
        assert_eq!(names, ["a", "b"]);
        assert_eq!((s.steps[0].trials, s.steps[0].failures), (4, 2));
        assert_eq!((s.steps[1].trials, s.steps[1].failures), (3, 1));
        // b's times 6, 28, 5: the median is 6.
        assert_eq!(s.steps[1].duration_s.unwrap().median, 6.0);
        let empty = TrialStats::of(&[]);
        assert_eq!((empty.success_rate, empty.ci95), (None, [0.0, 1.0]));
    }
}
