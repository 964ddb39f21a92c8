//! A campaign's reports, computed from its trial records sorted by trial: `summary.json`
//! (overall and per sweep point: trials, successes, success rate, Wilson 95 % interval,
//! completion times, failure causes), the plots (success rate against the swept parameter
//! with its interval band and each point's trial count, the completion-time histogram, the
//! failure causes) as PNG and SVG, and the same tables twice: `report.md` for terminals and
//! diffs, `report.html` with the plots inline. Each table is built once, as a [`Table`], and
//! rendered as Markdown and as HTML.

use crate::eval::record::{StepOutcome, TrialRecord};
use crate::eval::sample::Distribution;
use crate::eval::spec::{resolve_alias, Campaign};
use crate::eval::stats::{wilson_interval, TimeStats, Z95};
use crate::mission::runner::FailureReason;
use crate::report::campaign::write_campaign_page;
use crate::telemetry::plot::{
    draw_legend, padded, render, text, tick_decimals, tick_label, Figure, PlotError, PlotFiles,
    PlotSize, FONT, LABEL_PX, MARGIN_PX, SERIES, TITLE_PX, X_LABEL_AREA_PX, Y_LABEL_AREA_PX,
};
use crate::telemetry::table::{Align, Table};
use crate::telemetry::writer::{write_json, write_text, WriteError};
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
    /// Failed trials by [`failure_cause`] (reports only; not in `summary.json`).
    #[serde(skip)]
    pub causes: BTreeMap<String, u64>,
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
        let mut causes = BTreeMap::new();
        for r in records.iter().filter(|r| !r.success()) {
            *causes.entry(failure_cause(r)).or_insert(0) += 1;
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
            causes,
            steps,
        }
    }
}

/// What ended a failed trial, for the reports: its failure reason, except that for
/// `step_failed` the word the failed step's message starts with (`capture_missed`,
/// `tag_lost`, `tag_not_found`, `failsafe`, ...) is shown instead, and the step that ended
/// the mission follows in parentheses: `capture_missed (lift)`, `step_timeout (approach)`.
pub fn failure_cause(r: &TrialRecord) -> String {
    let reason = r.failure_reason.map_or("unknown", |f| f.as_str());
    let detail = r.failure_detail.as_deref().unwrap_or_default();
    // The detail of a step's failure is `step <name>: <message>`; the longest step name
    // that fits is the step's (a name may itself hold `: `).
    let ended = r
        .steps
        .iter()
        .filter_map(|s| {
            let message = detail.strip_prefix(&format!("step {}: ", s.name))?;
            Some((s.name.as_str(), message))
        })
        .max_by_key(|(name, _)| name.len());
    let step = ended.map(|(name, _)| name).or_else(|| {
        r.steps
            .iter()
            .find(|s| s.outcome == StepOutcome::Failure)
            .map(|s| s.name.as_str())
    });
    let word = ended
        .filter(|_| r.failure_reason == Some(FailureReason::StepFailed))
        .and_then(|(_, message)| message.split_once(':'))
        .map(|(w, _)| w)
        .filter(|w| !w.is_empty() && w.chars().all(|c| c.is_ascii_lowercase() || c == '_'));
    let cause = word.unwrap_or(reason);
    step.map_or(cause.to_string(), |s| format!("{cause} ({s})"))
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
            let files = render(dir, "success_rate", PlotSize::default(), &figure)?;
            plots.push(("Success rate against the swept parameter", files));
        }
    }
    let times: Vec<f64> = records
        .iter()
        .filter(|r| r.success())
        .map(|r| r.duration_s)
        .collect();
    if !times.is_empty() {
        let figure = Histogram { samples: times };
        let files = render(dir, "completion_time", PlotSize::default(), &figure)?;
        plots.push(("Completion time of the successful trials", files));
    }
    if !summary.overall.causes.is_empty() {
        let bars = Bars {
            bars: summary
                .overall
                .causes
                .iter()
                .map(|(k, v)| (k.clone(), *v as f64))
                .collect(),
        };
        let files = render(dir, "failures", PlotSize::default(), &bars)?;
        plots.push(("Failure causes", files));
    }
    write_text(dir, "report.md", &markdown(&summary, campaign, &plots))?;
    write_campaign_page(dir, &summary, campaign, &plots)?;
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

/// A plot of the campaign: its caption and files.
pub type CampaignPlot = (&'static str, PlotFiles);

/// The line under the title: mission, perception, seed, campaign hash and tool version.
pub fn campaign_facts(s: &CampaignSummary, campaign: &Campaign) -> String {
    format!(
        "Mission {}, perception {}, campaign seed {}, campaign hash {}; quadboat {}. \
         Intervals are Wilson score 95 %.",
        s.mission,
        s.perception,
        s.seed,
        campaign.hash(),
        crate::VERSION_LINE
    )
}

/// The note of a partial merge, after its `Partial:` label: how many trials are missing,
/// and which shards.
pub fn partial_text(p: &Partial) -> String {
    let shards = if p.missing_shards.is_empty() {
        String::new()
    } else {
        format!(" (shards {} not merged)", p.missing_shards.join(", "))
    };
    format!(
        "{} of the campaign's {} trials are missing{shards}; every figure below is of the \
         trials present.",
        p.missing_trials, p.of_trials
    )
}

/// The varied parameters: each drawn parameter with its distribution, then each swept one
/// with its grid values.
pub fn parameters_table(campaign: &Campaign) -> Table {
    let mut t = Table::new(&[
        ("parameter", Align::Left),
        ("mission path", Align::Left),
        ("varied by", Align::Left),
    ]);
    for (p, d) in campaign.spec.parameters.iter().zip(&campaign.distributions) {
        t.row([
            p.path.clone(),
            resolve_alias(&p.path).to_string(),
            describe(d),
        ]);
    }
    for s in &campaign.spec.sweep {
        let values: Vec<String> = s.values.iter().map(value_text).collect();
        t.row([
            s.path.clone(),
            resolve_alias(&s.path).to_string(),
            format!("sweep over {}", values.join(", ")),
        ]);
    }
    t
}

/// A YAML value as compact JSON text.
fn value_text(v: &serde_yaml::Value) -> String {
    serde_json::to_string(v).unwrap_or_default()
}

/// A distribution in words.
fn describe(d: &Distribution) -> String {
    match d {
        Distribution::Fixed(v) => format!("fixed at {}", value_text(v)),
        Distribution::Uniform { low, high } => format!("uniform on [{low}, {high}]"),
        Distribution::Normal { mean, sd, min, max } => {
            let bounds = match (min, max) {
                (None, None) => String::new(),
                (lo, hi) => format!(
                    ", truncated to [{}, {}]",
                    lo.map_or("-inf".to_string(), |v| v.to_string()),
                    hi.map_or("inf".to_string(), |v| v.to_string())
                ),
            };
            format!("normal, mean {mean}, sd {sd}{bounds}")
        }
        Distribution::Choice { values, weights } => {
            let values: Vec<String> = values.iter().map(value_text).collect();
            let weights = weights
                .as_ref()
                .map_or(" (equal weights)".to_string(), |w| {
                    let w: Vec<String> = w.iter().map(f64::to_string).collect();
                    format!(" weighted {}", w.join(", "))
                });
            format!("choice of {}{weights}", values.join(", "))
        }
    }
}

/// The statistics columns shared by the overall and the per-point tables.
const STATS_COLUMNS: [(&str, Align); 7] = [
    ("trials", Align::Right),
    ("successes", Align::Right),
    ("success rate", Align::Right),
    ("95 % CI", Align::Right),
    ("mean time s", Align::Right),
    ("median s", Align::Right),
    ("p90 s", Align::Right),
];

/// The cells of [`STATS_COLUMNS`] for `o`.
fn stats_cells(o: &TrialStats) -> Vec<String> {
    let [mean, median, p90] = times(o.completion_time_s);
    vec![
        o.trials.to_string(),
        o.successes.to_string(),
        pct(o.success_rate),
        ci(o.ci95),
        mean,
        median,
        p90,
    ]
}

/// Failed trials by cause, most first (ties by name): `capture_missed (lift) 3, ...`.
fn causes_text(causes: &BTreeMap<String, u64>) -> String {
    let mut v: Vec<(&String, &u64)> = causes.iter().collect();
    v.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
    v.iter()
        .map(|(k, n)| format!("{k} {n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The whole campaign's row, labelled as pooled over the sweep points when there are some.
pub fn overall_table(s: &CampaignSummary) -> Table {
    let mut columns = vec![("trials of", Align::Left)];
    columns.extend(STATS_COLUMNS);
    columns.push(("failures by cause", Align::Left));
    let mut t = Table::new(&columns);
    let label = match &s.sweep {
        Some(sweep) => format!("all, pooled over the {} sweep points", sweep.points.len()),
        None => "all".to_string(),
    };
    let mut row = vec![label];
    row.extend(stats_cells(&s.overall));
    row.push(causes_text(&s.overall.causes));
    t.row(row);
    t
}

/// The sweep points: the swept values, then each point's statistics and its failures by
/// cause.
pub fn sweep_table(sweep: &SweepSummary) -> Table {
    let mut columns: Vec<(&str, Align)> = sweep
        .parameters
        .iter()
        .map(|p| (p.as_str(), Align::Right))
        .collect();
    columns.extend(STATS_COLUMNS);
    columns.push(("failures by cause", Align::Left));
    let mut t = Table::new(&columns);
    for p in &sweep.points {
        let mut row: Vec<String> = sweep
            .parameters
            .iter()
            .map(|k| p.values.get(k).map_or(String::new(), |v| v.to_string()))
            .collect();
        row.extend(stats_cells(&p.stats));
        row.push(causes_text(&p.stats.causes));
        t.row(row);
    }
    t
}

/// The failed trials by cause (see [`failure_cause`]) with their share of the failures.
pub fn causes_table(o: &TrialStats) -> Table {
    let failed = o.trials - o.successes;
    let mut t = Table::new(&[
        ("cause (step)", Align::Left),
        ("trials", Align::Right),
        ("share of failures", Align::Right),
    ]);
    for (k, v) in &o.causes {
        t.row([
            k.clone(),
            v.to_string(),
            format!("{:.1} %", 100.0 * *v as f64 / failed.max(1) as f64),
        ]);
    }
    t
}

/// The failed trials by failure reason, as `summary.json` counts them.
pub fn reasons_table(o: &TrialStats) -> Table {
    let mut t = Table::new(&[("reason", Align::Left), ("trials", Align::Right)]);
    for (k, v) in &o.failures {
        t.row([k.clone(), v.to_string()]);
    }
    t
}

/// Each step's trials, failures and times.
pub fn step_times_table(o: &TrialStats) -> Table {
    let mut t = Table::new(&[
        ("step", Align::Left),
        ("trials", Align::Right),
        ("failures", Align::Right),
        ("mean s", Align::Right),
        ("median s", Align::Right),
        ("p90 s", Align::Right),
    ]);
    for st in &o.steps {
        let [mean, median, p90] = times(st.duration_s);
        t.row([
            st.name.clone(),
            st.trials.to_string(),
            st.failures.to_string(),
            mean,
            median,
            p90,
        ]);
    }
    t
}

/// `report.md`: the same sections and tables as `report.html`, plots linked.
fn markdown(s: &CampaignSummary, campaign: &Campaign, plots: &[CampaignPlot]) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Campaign `{}`\n", s.campaign);
    let _ = writeln!(md, "{}\n", campaign_facts(s, campaign));
    if let Some(p) = &s.partial {
        let _ = writeln!(md, "**Partial:** {}\n", partial_text(p));
    }
    let parameters = parameters_table(campaign);
    if !parameters.is_empty() {
        let _ = writeln!(md, "## Varied parameters\n\n{}", parameters.markdown());
    }
    let _ = writeln!(md, "## Overall\n\n{}", overall_table(s).markdown());
    if let Some(sweep) = &s.sweep {
        let _ = writeln!(
            md,
            "## Per sweep point\n\n{}",
            sweep_table(sweep).markdown()
        );
    }
    let _ = writeln!(md, "## Failure causes\n");
    if s.overall.causes.is_empty() {
        let _ = writeln!(md, "No trial failed.\n");
    } else {
        let _ = writeln!(md, "{}", causes_table(&s.overall).markdown());
        let _ = writeln!(md, "{}", reasons_table(&s.overall).markdown());
    }
    let _ = writeln!(
        md,
        "## Steps\n\n{}",
        step_times_table(&s.overall).markdown()
    );
    if !plots.is_empty() {
        let _ = writeln!(md, "## Plots\n");
        for (title, files) in plots {
            let name = |p: &Path| {
                p.file_name()
                    .map_or(String::new(), |n| n.to_string_lossy().into_owned())
            };
            let _ = writeln!(
                md,
                "![{title}]({}) ([SVG]({}))\n",
                name(&files.png),
                name(&files.svg)
            );
        }
    }
    md
}

/// Most points labelled with their trial count on the success plot.
const MAX_LABELLED_POINTS: usize = 200;
/// Most points a curve of the success plot has markers for.
const MAX_MARKED_POINTS: usize = 30;
/// Most curves the success plot has a legend for.
const MAX_LEGEND_CURVES: usize = 12;

/// `(x, rate, lo, hi, trials)` of one sweep point.
type CurvePoint = (f64, f64, f64, f64, u64);

/// Success rate with its Wilson band against the first swept parameter; one curve per value
/// of the second. The trials behind each point are shown: as `n = N per point` in the title
/// when every point has the same count, otherwise as an `n=` label beside each point (up to
/// [`MAX_LABELLED_POINTS`] points). Markers are drawn up to [`MAX_MARKED_POINTS`] points a
/// curve and the legend up to [`MAX_LEGEND_CURVES`] curves, so that a large grid stays a plot
/// of a few hundred kilobytes. Grid values that are not numbers are placed at their index.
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
                        Some((*x, p.success_rate?, p.ci95[0], p.ci95[1], p.trials))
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
        let counts: Vec<u64> = self
            .curves
            .iter()
            .flat_map(|(_, p)| p.iter().map(|q| q.4))
            .collect();
        let same_n = counts.first().filter(|n| counts.iter().all(|m| m == *n));
        let caption = same_n.map_or("Success rate (Wilson 95 % band)".to_string(), |n| {
            format!("Success rate (Wilson 95 % band), n = {n} per point")
        });
        let label_points = same_n.is_none() && counts.len() <= MAX_LABELLED_POINTS;
        let xs = self.curves.iter().flat_map(|(_, p)| p.iter().map(|q| q.0));
        let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
        let (x0, x1) = padded(lo, hi);
        let xd = tick_decimals(x1 - x0);
        let x_fmt = move |v: &f64| tick_label(*v, xd);
        let mut chart = ChartBuilder::on(root)
            .caption(caption, (FONT, TITLE_PX))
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
            let marked = if pts.len() <= MAX_MARKED_POINTS {
                pts.as_slice()
            } else {
                &[]
            };
            chart
                .draw_series(
                    marked
                        .iter()
                        .map(|p| Circle::new((p.0, p.1), 4, color.filled())),
                )
                .map_err(text)?;
            let labelled = if label_points { pts.as_slice() } else { &[] };
            chart
                .draw_series(labelled.iter().map(|p| {
                    // Beside the point, clear of its marker and of the line.
                    EmptyElement::at((p.0, p.1))
                        + Text::new(
                            format!("n={}", p.4),
                            (6, 4),
                            (FONT, LABEL_PX).into_font().color(&color),
                        )
                }))
                .map_err(text)?;
            let series = chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|p| (p.0, p.1)),
                    color.stroke_width(2),
                ))
                .map_err(text)?;
            if !label.is_empty() && self.curves.len() <= MAX_LEGEND_CURVES {
                series.label(label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            }
        }
        if (2..=MAX_LEGEND_CURVES).contains(&self.curves.len()) {
            draw_legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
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
    fn the_success_plot_shows_the_trials_behind_each_point() {
        let dir = tempfile::tempdir().unwrap();
        let svg = |curves: Vec<(String, Vec<CurvePoint>)>| {
            let figure = SuccessCurve {
                x_label: "speed".into(),
                curves,
            };
            let files = render(dir.path(), "s", PlotSize::default(), &figure).unwrap();
            std::fs::read_to_string(files.svg).unwrap()
        };
        // The same count everywhere: once, in the title.
        let same = svg(vec![(
            String::new(),
            vec![(0.1, 0.5, 0.2, 0.8, 4), (0.2, 1.0, 0.5, 1.0, 4)],
        )]);
        assert!(same.contains("n = 4 per point"), "{same}");
        assert!(!same.contains("\nn=4\n"), "{same}");
        // Counts that differ (a partial merge): beside each point.
        let differ = svg(vec![(
            String::new(),
            vec![(0.1, 0.5, 0.2, 0.8, 4), (0.2, 1.0, 0.5, 1.0, 3)],
        )]);
        assert!(!differ.contains("per point"), "{differ}");
        assert!(
            differ.contains("\nn=4\n") && differ.contains("\nn=3\n"),
            "{differ}"
        );
    }

    #[test]
    fn a_failed_steps_cause_is_the_word_its_message_starts_with() {
        let failed = |reason, detail: &str, outcomes: [StepOutcome; 2]| {
            let mut r = trial(
                0,
                1.0,
                vec![
                    step("approach", outcomes[0], 1.0),
                    step("lift: 2", outcomes[1], 1.0),
                ],
                Some(reason),
            );
            r.failure_detail = Some(detail.to_string());
            failure_cause(&r)
        };
        use StepOutcome::{Failure, NotRun, Success};
        assert_eq!(
            failed(
                FailureReason::StepFailed,
                "step lift: 2: capture_missed: the payload switch did not close within 2 s \
                 of the lift (after 1 retries)",
                [Success, Failure],
            ),
            "capture_missed (lift: 2)"
        );
        assert_eq!(
            failed(
                FailureReason::StepTimeout,
                "step approach: timed out after 6 s",
                [Failure, NotRun],
            ),
            "step_timeout (approach)"
        );
        // A message without a leading word keeps the reason.
        assert_eq!(
            failed(
                FailureReason::StepFailed,
                "step approach: leg 1 target unreachable: out of reach",
                [Failure, NotRun],
            ),
            "step_failed (approach)"
        );
        // Not a step's failure: the reason, and the step that failed if any.
        assert_eq!(
            failed(
                FailureReason::Collision,
                "the bump sensor of hull 1 closed",
                [Success, NotRun],
            ),
            "collision"
        );
        let mut r = trial(0, 1.0, vec![], Some(FailureReason::GeofenceBreach));
        r.outcome = Outcome::Failure;
        assert_eq!(failure_cause(&r), "geofence_breach");
        let s = TrialStats::of(&[r]);
        assert_eq!(s.causes, BTreeMap::from([("geofence_breach".into(), 1)]));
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
