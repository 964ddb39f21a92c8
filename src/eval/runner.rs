//! Running a campaign: the trial plan, parallel trials on a local rayon pool, `trials.jsonl`
//! written as trials finish, resumption, shards and merging shard outputs.
//!
//! An output directory holds `meta.json` (which campaign, its hash, the trial count and the
//! shard), `trials.jsonl` (one [`TrialRecord`] per finished trial, appended and flushed by a
//! single writer as each trial ends, in completion order), and the reports written from the
//! records sorted by trial: `summary.json`, `report.md`, `report.html` and the plots. Because
//! the summary is computed from sorted records only, it is the same bytes whatever the job
//! count, order, sharding or resumption.

use crate::config::{worker_count, RangeError};
use crate::eval::lock::{LockError, OutputLock};
use crate::eval::report::{
    write_partial_reports, write_reports, CampaignSummary, Partial, ReportError,
};
use crate::eval::sample::{parameter_rng, trial_seed};
use crate::eval::spec::{
    mission_from_value, resolve_alias, set_path, Campaign, CampaignError, MAX_TRIALS,
};
use crate::mission::report::{write_report, Summary};
use crate::mission::runner::{Outcome, RunOutput};
use crate::sim::scenario::{run_mission, SimMission};
use crate::telemetry::{Discard, TelemetryRow, TelemetrySink};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::Mutex;

/// Name of the per-trial results file.
pub const TRIALS_FILE: &str = "trials.jsonl";
/// Name of the output's description file.
pub const META_FILE: &str = "meta.json";

pub use crate::eval::record::{StepOutcome, TrialMetrics, TrialRecord, TrialStep};

/// `--shard K/N`: this process runs the trials whose running number is `K` modulo `N`
/// (`K` counts from 0, as Slurm's `--array=0-(N-1)` does). Trials are numbered trial index
/// first, sweep point second ([`Shard::runs`]), so a resume with more trials per point keeps
/// every trial in the shard that ran it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Shard {
    /// Whether this shard runs trial `index` of sweep point `point` of `points`.
    pub fn runs(&self, point: usize, index: u64, points: usize) -> bool {
        (index * points as u64 + point as u64) % self.count == self.index
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let parsed = s
            .split_once('/')
            .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)));
        match parsed {
            Some((index, count)) if count > 0 && index < count => Ok(Self { index, count }),
            Some((index, count)) => Err(format!(
                "shard {index}/{count}: need N >= 1 and K in 0..N (K counts from 0)"
            )),
            None => Err(format!("`{s}` is not K/N, for example 0/4")),
        }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// `meta.json`: which campaign an output directory holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    /// Campaign name.
    pub campaign: String,
    /// [`Campaign::hash`]: outputs merge or resume only with the same hash.
    pub campaign_hash: String,
    /// The campaign file, as given.
    pub campaign_file: PathBuf,
    /// Trials per sweep point.
    pub trials: u64,
    /// Sweep points.
    pub points: usize,
    /// The shard run here, if any.
    pub shard: Option<Shard>,
}

/// How to run a campaign.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Trials per point instead of the campaign's.
    pub trials: Option<u64>,
    /// Worker threads (0: one per core).
    pub jobs: usize,
    /// Skip the trials already in the output's `trials.jsonl`.
    pub resume: bool,
    /// Run one shard only.
    pub shard: Option<Shard>,
    /// Also write each trial's full run report into `runs/p<point>-t<index>/`.
    pub keep_runs: bool,
    /// Without `resume`, start afresh in a folder holding another run's trials (its
    /// `trials.jsonl` is replaced) instead of refusing it.
    pub force: bool,
}

/// Progress after each finished trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CampaignProgress {
    /// Trials finished, including those resumed from the file.
    pub done: usize,
    /// Trials to finish in this run (this shard), including resumed ones.
    pub total: usize,
    /// Successes among the finished.
    pub successes: usize,
    /// Trials that were already in the file.
    pub resumed: usize,
}

/// An error running a campaign; anything already finished stays in `trials.jsonl`.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The campaign could not be loaded.
    #[error(transparent)]
    Campaign(#[from] CampaignError),
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// A line of `trials.jsonl` or a `meta.json` is not what this version writes.
    #[error("{}:{line}: {message}", path.display())]
    BadFile {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The output directory already holds results and `--resume` was not given.
    #[error("{} already holds trial results: pass --resume to continue them, --force to start afresh (they are replaced), or choose another --out", dir.display())]
    Existing {
        /// The directory.
        dir: PathBuf,
    },
    /// The output directory holds results of a different campaign (or campaign version).
    #[error("{}: {message}", dir.display())]
    Mismatch {
        /// The directory.
        dir: PathBuf,
        /// What differs and what to do.
        message: String,
    },
    /// A trial could not start (its drawn parameters make an invalid mission, or the vehicle
    /// cannot be built).
    #[error("{}: trial {index} of point {point} (parameters {parameters}): {message}", file.display())]
    Trial {
        /// The campaign file.
        file: PathBuf,
        /// Sweep point.
        point: usize,
        /// Trial index.
        index: u64,
        /// The drawn values, as JSON.
        parameters: String,
        /// What the mission rejected.
        message: String,
    },
    /// A run option is out of its range (checked before anything is written).
    #[error(transparent)]
    Options(RangeError),
    /// The thread pool could not be built.
    #[error("cannot start {jobs} worker threads: {message}")]
    Pool {
        /// Requested threads.
        jobs: usize,
        /// The error.
        message: String,
    },
    /// The reports could not be written (the trial records are kept).
    #[error(transparent)]
    Report(#[from] ReportError),
    /// Another process writes the output folder (or a folder to merge), or its lock failed.
    #[error(transparent)]
    Lock(#[from] LockError),
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> EvalError + '_ {
    move |source| EvalError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// One trial to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct TrialId {
    point: usize,
    index: u64,
}

/// The mission tree of a trial and the values it got, by parameter name.
///
/// # Errors
/// A message when a value does not fit the mission's tree.
pub fn trial_mission(
    campaign: &Campaign,
    point: &[serde_yaml::Value],
    seed: u64,
) -> Result<(serde_yaml::Value, BTreeMap<String, serde_json::Value>), String> {
    let mut tree = campaign.base.clone();
    let mut values = BTreeMap::new();
    let mut rng = parameter_rng(seed);
    for (s, v) in campaign.spec.sweep.iter().zip(point) {
        set_path(&mut tree, resolve_alias(&s.path), v.clone())?;
        values.insert(s.path.clone(), yaml_to_json(v));
    }
    for (p, d) in campaign.spec.parameters.iter().zip(&campaign.distributions) {
        let v = d.sample(&mut rng);
        set_path(&mut tree, resolve_alias(&p.path), v.clone())?;
        values.insert(p.path.clone(), yaml_to_json(&v));
    }
    Ok((tree, values))
}

fn yaml_to_json(v: &serde_yaml::Value) -> serde_json::Value {
    serde_json::to_value(v).unwrap_or(serde_json::Value::Null)
}

/// One trial made ready to run: its seed, the mission tree with its values written in, the
/// values by parameter name, and the checked mission.
#[derive(Debug, Clone)]
pub struct TrialPlan {
    /// Sweep point.
    pub point: usize,
    /// Trial index within the point.
    pub index: u64,
    /// The trial's seed (the mission's seed for this trial).
    pub seed: u64,
    /// The base mission's tree with the sweep values and draws written in.
    pub tree: serde_yaml::Value,
    /// Every drawn or swept value, by parameter name as written in the campaign.
    pub parameters: BTreeMap<String, serde_json::Value>,
    /// The tree read and checked as a mission and scenario.
    pub mission: SimMission,
}

/// Builds trial `index` of sweep point `point` (of `points`, [`Campaign::sweep_points`]).
///
/// # Errors
/// [`EvalError::Trial`] when a value does not fit the mission's tree or the mission rejects
/// the drawn values.
pub fn plan_trial(
    campaign: &Campaign,
    points: &[Vec<serde_yaml::Value>],
    point: usize,
    index: u64,
) -> Result<TrialPlan, EvalError> {
    let seed = trial_seed(campaign.spec.seed, index);
    let (tree, parameters) = trial_mission(campaign, &points[point], seed)
        .map_err(|m| trial_error(campaign, point, index, &BTreeMap::new(), m))?;
    let mission = mission_from_value(&tree).map_err(|m| {
        trial_error(
            campaign,
            point,
            index,
            &parameters,
            format!(
                "the mission rejects the drawn values: {m}; keep the draws inside the \
                 field's range (truncate a normal with `min`/`max`, or narrow the bounds)"
            ),
        )
    })?;
    Ok(TrialPlan {
        point,
        index,
        seed,
        tree,
        parameters,
        mission,
    })
}

/// [`EvalError::Trial`] for trial `index` of point `point` with the values it got.
fn trial_error(
    campaign: &Campaign,
    point: usize,
    index: u64,
    parameters: &BTreeMap<String, serde_json::Value>,
    message: String,
) -> EvalError {
    EvalError::Trial {
        file: campaign.file.clone(),
        point,
        index,
        parameters: serde_json::to_string(parameters).unwrap_or_default(),
        message,
    }
}

/// Runs one trial to its record.
fn run_trial(
    campaign: &Campaign,
    points: &[Vec<serde_yaml::Value>],
    id: TrialId,
    keep_runs: Option<&Path>,
) -> Result<TrialRecord, EvalError> {
    let plan = plan_trial(campaign, points, id.point, id.index)?;
    // Rows are kept only for a run whose report is kept; the metrics need none of them.
    let mut rows: Vec<TelemetryRow> = Vec::new();
    let sink: &mut dyn TelemetrySink = if keep_runs.is_some() {
        &mut rows
    } else {
        &mut Discard
    };
    let out = run_mission(
        &plan.mission,
        &campaign.mission_dir,
        Some(plan.seed),
        sink,
        |_| {},
    )
    .map_err(|e| {
        trial_error(
            campaign,
            id.point,
            id.index,
            &plan.parameters,
            e.to_string(),
        )
    })?;
    if let Some(dir) = keep_runs {
        let dir = dir.join(format!("p{}-t{}", id.point, id.index));
        write_report(&dir, &out, &rows)
            .map_err(|e| EvalError::Report(ReportError::Run(e.to_string())))?;
        crate::eval::rerun::write_resolved_mission(&dir, campaign, &plan)?;
    }
    Ok(trial_record(&plan, &out))
}

/// The record of a trial that ran as `plan` to `out`.
pub fn trial_record(plan: &TrialPlan, out: &RunOutput) -> TrialRecord {
    let summary = Summary::of(out);
    TrialRecord {
        point: plan.point,
        index: plan.index,
        seed: plan.seed,
        parameters: plan.parameters.clone(),
        outcome: out.outcome,
        failure_reason: out.failure_reason,
        failure_detail: out.failure_detail.clone(),
        duration_s: out.duration_s,
        steps: out
            .steps
            .iter()
            .map(|s| TrialStep {
                name: s.name.clone(),
                // The runner marks a step it never reached as failed without a detail.
                outcome: match (s.outcome, &s.detail) {
                    (Outcome::Success, _) => StepOutcome::Success,
                    (Outcome::Failure, Some(_)) => StepOutcome::Failure,
                    (Outcome::Failure, None) => StepOutcome::NotRun,
                },
                duration_s: s.duration_s,
                retries: s.retries,
            })
            .collect(),
        metrics: TrialMetrics {
            mpc_solves: out.mpc.solves,
            mpc_fallbacks: out.mpc.fallbacks,
            collisions: summary.metrics.collisions,
        },
    }
}

/// The longest line `trials.jsonl` may have: a record of a mission of 100,000 steps is
/// about 10 MB.
pub const MAX_RECORD_LINE_BYTES: u64 = 64 << 20;

/// Reads `trials.jsonl`, a line at a time (at most [`MAX_RECORD_LINE_BYTES`] each). A last line
/// without its newline is a write cut short by a kill and is dropped (and cut from the file
/// when `repair`); any other bad line is an error.
///
/// # Errors
/// [`EvalError::BadFile`] with the line, or [`EvalError::Io`].
pub fn read_trials(path: &Path, repair: bool) -> Result<Vec<TrialRecord>, EvalError> {
    use std::io::{BufRead, Read};
    let file = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(io_err(path)(e)),
    };
    let bad = |line: usize, message: String| EvalError::BadFile {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut reader = std::io::BufReader::new(file);
    let mut records = Vec::new();
    let mut good_bytes = 0u64;
    let mut total_bytes = 0u64;
    let mut line = Vec::new();
    for k in 1.. {
        line.clear();
        let n = (&mut reader)
            .take(MAX_RECORD_LINE_BYTES + 1)
            .read_until(b'\n', &mut line)
            .map_err(io_err(path))? as u64;
        if n == 0 {
            break;
        }
        total_bytes += n;
        let whole = line.ends_with(b"\n");
        if !whole && n > MAX_RECORD_LINE_BYTES {
            return Err(bad(
                k,
                format!(
                    "longer than the {} a trial record may be: not a trial record; run the \
                     campaign into a fresh --out",
                    crate::config::byte_size(MAX_RECORD_LINE_BYTES)
                ),
            ));
        }
        if line.iter().all(u8::is_ascii_whitespace) {
            good_bytes += n;
            continue;
        }
        match serde_json::from_slice::<TrialRecord>(&line) {
            Ok(r) if whole => {
                records.push(r);
                good_bytes += n;
            }
            Err(e) if whole => {
                return Err(bad(
                    k,
                    format!(
                        "not a trial record ({e}); remove the line, or run the campaign into a \
                         fresh --out"
                    ),
                ))
            }
            // The cut-off last line (no newline, so the end of the file): dropped, its trial
            // runs again.
            _ => {}
        }
    }
    if repair && good_bytes < total_bytes {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(io_err(path))?;
        file.set_len(good_bytes).map_err(io_err(path))?;
    }
    Ok(records)
}

/// Reads an output's `meta.json`.
///
/// # Errors
/// [`EvalError::Io`] or [`EvalError::BadFile`].
pub fn read_meta(dir: &Path) -> Result<Meta, EvalError> {
    let path = dir.join(META_FILE);
    let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
    serde_json::from_str(&text).map_err(|e| EvalError::BadFile {
        path: path.clone(),
        line: e.line(),
        message: format!("not a campaign meta file: {e}"),
    })
}

fn write_meta(dir: &Path, meta: &Meta) -> Result<(), EvalError> {
    let path = dir.join(META_FILE);
    let text = serde_json::to_string_pretty(meta).unwrap_or_default() + "\n";
    std::fs::write(&path, text).map_err(io_err(&path))
}

/// Sorted by trial, one record per trial (the first written wins if a trial appears twice).
fn sorted_unique(mut records: Vec<TrialRecord>) -> Vec<TrialRecord> {
    records.sort_by_key(|r| (r.point, r.index));
    records.dedup_by_key(|r| (r.point, r.index));
    records
}

/// What a campaign run left.
#[derive(Debug, Clone)]
pub struct CampaignOutcome {
    /// Every finished trial of this output, sorted.
    pub records: Vec<TrialRecord>,
    /// The summary written to `summary.json`.
    pub summary: CampaignSummary,
    /// Trials run now (not resumed).
    pub ran: usize,
    /// The writer named by the output folder's lock file, when that writer had died without
    /// releasing it (a killed run) and this run took the folder over.
    pub taken_over: Option<String>,
}

/// Checks the options a run is given beside its campaign file, before any work: the trial
/// count as the file's own is checked, and the worker count against the machine.
fn check_options(options: &RunOptions, trials: u64, points: u64) -> Result<(), EvalError> {
    if !(1..=MAX_TRIALS).contains(&trials) {
        return Err(EvalError::Options(RangeError::new(
            "--trials",
            trials,
            format!("1 to {MAX_TRIALS} trials per point, as the campaign file's `trials`"),
        )));
    }
    crate::eval::spec::check_total(points, trials)
        .map_err(|e| EvalError::Options(RangeError::new("--trials", trials, e.expected.clone())))?;
    worker_count("--jobs", options.jobs, usize::MAX)
        .map(|_| ())
        .map_err(EvalError::Options)
}

/// The trials an output folder already holds, to skip: none for a fresh folder.
///
/// # Errors
/// [`EvalError::Existing`] when it holds results and `resume` is off;
/// [`EvalError::Mismatch`] when resuming another campaign, fewer trials per point than it
/// holds, or another shard; read errors.
fn finished_trials(
    out_dir: &Path,
    meta: &Meta,
    options: &RunOptions,
) -> Result<Vec<TrialRecord>, EvalError> {
    let trials_path = out_dir.join(TRIALS_FILE);
    if !trials_path.exists() {
        return Ok(Vec::new());
    }
    if !options.resume {
        if options.force {
            std::fs::remove_file(&trials_path).map_err(io_err(&trials_path))?;
            return Ok(Vec::new());
        }
        if read_trials(&trials_path, false)?.is_empty() {
            return Ok(Vec::new());
        }
        return Err(EvalError::Existing {
            dir: out_dir.to_path_buf(),
        });
    }
    let old = read_meta(out_dir)?;
    let mismatch = |message: String| EvalError::Mismatch {
        dir: out_dir.to_path_buf(),
        message,
    };
    if old.campaign_hash != meta.campaign_hash {
        return Err(mismatch(format!(
            "holds campaign `{}` (hash {}), not `{}` as now written (hash {}): the campaign or \
             its mission changed; run into a fresh --out",
            old.campaign, old.campaign_hash, meta.campaign, meta.campaign_hash
        )));
    }
    if meta.trials < old.trials {
        return Err(mismatch(format!(
            "holds {} trials per point; resuming with --trials {} would leave the rest out of \
             its summary: resume with --trials {} or more (more extends it), or run into a \
             fresh --out",
            old.trials, meta.trials, old.trials
        )));
    }
    if old.shard != meta.shard {
        return Err(mismatch(format!(
            "was run as shard {}, not {}: resume with the same --shard",
            old.shard.map_or("(none)".into(), |s| s.to_string()),
            meta.shard.map_or("(none)".into(), |s| s.to_string())
        )));
    }
    read_trials(&trials_path, true)
}

/// Runs a campaign (or one shard of it) into `out_dir` and writes its reports.
/// `progress` is called after each finished trial, from the writer.
///
/// # Errors
/// [`EvalError`]; trials finished before the error stay in `trials.jsonl`.
pub fn run_campaign(
    campaign: &Campaign,
    out_dir: &Path,
    options: &RunOptions,
    progress: &(dyn Fn(&CampaignProgress) + Sync),
) -> Result<CampaignOutcome, EvalError> {
    let trials = options.trials.unwrap_or(campaign.spec.trials);
    check_options(options, trials, campaign.spec.sweep_point_count())?;
    let lock = OutputLock::acquire(out_dir)?;
    let points = campaign.sweep_points();
    let meta = Meta {
        campaign: campaign.spec.name.clone(),
        campaign_hash: campaign.hash(),
        campaign_file: campaign.file.clone(),
        trials,
        points: points.len(),
        shard: options.shard,
    };
    let trials_path = out_dir.join(TRIALS_FILE);
    let mut done = finished_trials(out_dir, &meta, options)?;
    std::fs::create_dir_all(out_dir).map_err(io_err(out_dir))?;
    write_meta(out_dir, &meta)?;

    let all: Vec<TrialId> = (0..points.len())
        .flat_map(|point| (0..trials).map(move |index| TrialId { point, index }))
        .filter(|id| {
            options
                .shard
                .is_none_or(|s| s.runs(id.point, id.index, points.len()))
        })
        .collect();
    let planned: BTreeSet<TrialId> = all.iter().copied().collect();
    // A record outside this plan (an edited file) is kept in the file but not counted here.
    done.retain(|r| {
        planned.contains(&TrialId {
            point: r.point,
            index: r.index,
        })
    });
    let done = sorted_unique(done);
    let finished: BTreeSet<TrialId> = done
        .iter()
        .map(|r| TrialId {
            point: r.point,
            index: r.index,
        })
        .collect();
    let todo: Vec<TrialId> = all
        .into_iter()
        .filter(|id| !finished.contains(id))
        .collect();

    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&trials_path)
        .map_err(io_err(&trials_path))?;
    let state = Mutex::new(Writer {
        file,
        progress: CampaignProgress {
            done: done.len(),
            total: planned.len(),
            successes: done.iter().filter(|r| r.success()).count(),
            resumed: done.len(),
        },
        records: done,
    });
    let keep_runs = options.keep_runs.then(|| out_dir.join("runs"));
    let jobs = worker_count("--jobs", options.jobs, todo.len()).map_err(EvalError::Options)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| EvalError::Pool {
            jobs,
            message: e.to_string(),
        })?;
    let result = pool.install(|| {
        use rayon::prelude::*;
        todo.par_iter().try_for_each(|id| {
            let record = run_trial(campaign, &points, *id, keep_runs.as_deref())?;
            let mut w = state
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            w.append(&record, &trials_path)?;
            progress(&w.progress);
            Ok::<(), EvalError>(())
        })
    });
    let w = state
        .into_inner()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    result?;
    let records = sorted_unique(w.records);
    let summary = write_reports(out_dir, campaign, &records)?;
    Ok(CampaignOutcome {
        records,
        summary,
        ran: todo.len(),
        taken_over: lock.taken_over().map(str::to_string),
    })
}

/// The single writer of `trials.jsonl`.
struct Writer {
    file: std::fs::File,
    progress: CampaignProgress,
    records: Vec<TrialRecord>,
}

impl Writer {
    fn append(&mut self, record: &TrialRecord, path: &Path) -> Result<(), EvalError> {
        let mut line = serde_json::to_string(record).map_err(|e| EvalError::BadFile {
            path: path.to_path_buf(),
            line: 0,
            message: format!("cannot encode a trial record: {e}"),
        })?;
        line.push('\n');
        // One write of the whole line, then a flush: a kill leaves at most one partial line.
        self.file
            .write_all(line.as_bytes())
            .and_then(|()| self.file.flush())
            .map_err(io_err(path))?;
        self.progress.done += 1;
        self.progress.successes += usize::from(record.success());
        self.records.push(record.clone());
        Ok(())
    }
}

/// Merges the outputs of shards (or any runs) of one campaign into `out_dir`: their trial
/// records, deduplicated and sorted, into one `trials.jsonl`, and the reports.
///
/// The outputs must cover the campaign: every shard of one sharding once (or a whole run),
/// every trial of every point present, no record outside the campaign's points and trials.
/// With `partial` an incomplete set is merged and its summary says what is missing.
///
/// # Errors
/// [`EvalError::Mismatch`] when the outputs come from different campaigns or trial counts,
/// the campaign file no longer matches them, a shard is given twice or the shards are of
/// different shardings, or (without `partial`) trials are missing; [`EvalError::BadFile`]
/// for a record outside the campaign; I/O and report errors.
pub fn merge_outputs(
    dirs: &[PathBuf],
    out_dir: &Path,
    campaign_file: Option<&Path>,
    partial: bool,
    replace: bool,
) -> Result<CampaignOutcome, EvalError> {
    let metas = merge_metas(dirs, out_dir, replace)?;
    let (first_dir, first) = metas[0].clone();
    let file = campaign_file.map_or_else(|| first.campaign_file.clone(), Path::to_path_buf);
    let campaign = Campaign::load(&file)?;
    if campaign.hash() != first.campaign_hash {
        return Err(EvalError::Mismatch {
            dir: first_dir.clone(),
            message: format!(
                "was made by a different version of {} (hash {}, now {}): merge with the \
                 campaign file that made it (--campaign)",
                file.display(),
                first.campaign_hash,
                campaign.hash()
            ),
        });
    }
    let missing_shards = missing_shards(&metas)?;
    let records = merge_records(&metas, &first)?;
    let partial = coverage(&first, records.len(), missing_shards, partial, out_dir)?;
    let lock = OutputLock::acquire(out_dir)?;
    write_meta(
        out_dir,
        &Meta {
            shard: None,
            ..first.clone()
        },
    )?;
    let trials_path = out_dir.join(TRIALS_FILE);
    let mut text = String::new();
    for r in &records {
        text.push_str(&serde_json::to_string(r).unwrap_or_default());
        text.push('\n');
    }
    std::fs::write(&trials_path, text).map_err(io_err(&trials_path))?;
    let summary = write_partial_reports(out_dir, &campaign, &records, partial)?;
    Ok(CampaignOutcome {
        records,
        summary,
        ran: 0,
        taken_over: lock.taken_over().map(str::to_string),
    })
}

/// The metas of the outputs to merge, which must be free (no writer) and of one campaign
/// and trial count; at least one.
///
/// # Errors
/// [`EvalError::Lock`] for an output being written, [`EvalError::Mismatch`] for none or for
/// outputs of different campaigns; read errors.
fn merge_metas<'a>(
    dirs: &'a [PathBuf],
    out_dir: &Path,
    replace: bool,
) -> Result<Vec<(&'a PathBuf, Meta)>, EvalError> {
    let refuse = |message: &str| {
        Err(EvalError::Mismatch {
            dir: out_dir.to_path_buf(),
            message: message.into(),
        })
    };
    let same = |d: &PathBuf| match (d.canonicalize(), out_dir.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => d == out_dir,
    };
    if dirs.iter().any(same) {
        return refuse("is one of the outputs being merged: merge into a new --out");
    }
    if !replace && (out_dir.join(TRIALS_FILE).exists() || out_dir.join(META_FILE).exists()) {
        return refuse(
            "already holds campaign results (trials.jsonl or meta.json), which a merge would \
             replace: merge into a new --out, or pass --force to replace them",
        );
    }
    let mut metas = Vec::new();
    for d in dirs {
        OutputLock::check_free(d)?;
        metas.push((d, read_meta(d)?));
    }
    let Some((first_dir, first)) = metas.first() else {
        return Err(EvalError::Mismatch {
            dir: out_dir.to_path_buf(),
            message: "no output directories to merge".into(),
        });
    };
    for (d, m) in &metas[1..] {
        if m.campaign_hash != first.campaign_hash || m.trials != first.trials {
            return Err(EvalError::Mismatch {
                dir: (*d).clone(),
                message: format!(
                    "holds campaign `{}` (hash {}, {} trials per point), but {} holds `{}` \
                     (hash {}, {} trials per point): only outputs of the same campaign merge",
                    m.campaign,
                    m.campaign_hash,
                    m.trials,
                    first_dir.display(),
                    first.campaign,
                    first.campaign_hash,
                    first.trials
                ),
            });
        }
    }
    Ok(metas)
}

/// The trial records of `dirs`, deduplicated and sorted; each must lie inside `meta`'s points
/// and trials.
///
/// # Errors
/// [`EvalError::BadFile`] naming the file with a record outside the campaign; read errors.
fn merge_records(metas: &[(&PathBuf, Meta)], meta: &Meta) -> Result<Vec<TrialRecord>, EvalError> {
    let mut records = Vec::new();
    for (d, own) in metas {
        let path = d.join(TRIALS_FILE);
        let read = read_trials(&path, false)?;
        let foreign = |r: &TrialRecord| {
            if r.point >= meta.points || r.index >= meta.trials {
                return Some(format!(
                    "outside the campaign's {} points of {} trials",
                    meta.points, meta.trials
                ));
            }
            own.shard
                .filter(|s| !s.runs(r.point, r.index, meta.points))
                .map(|s| format!("which shard {s} does not run"))
        };
        if let Some((k, r, why)) = read
            .iter()
            .enumerate()
            .find_map(|(k, r)| foreign(r).map(|why| (k, r, why)))
        {
            return Err(EvalError::BadFile {
                path,
                // One record a line.
                line: k + 1,
                message: format!(
                    "a record of trial {} of point {}, {why}: this file was edited or comes \
                     from another campaign",
                    r.index, r.point
                ),
            });
        }
        records.extend(read);
    }
    Ok(sorted_unique(records))
}

/// What `present` trials of `meta`'s campaign lack: `None` when complete; with `partial`,
/// what is missing.
///
/// # Errors
/// [`EvalError::Mismatch`] when trials are missing and `partial` is off.
fn coverage(
    meta: &Meta,
    present: usize,
    missing_shards: Vec<String>,
    partial: bool,
    out_dir: &Path,
) -> Result<Option<Partial>, EvalError> {
    let expected = meta.points as u64 * meta.trials;
    let missing_trials = expected - present as u64;
    if missing_trials == 0 {
        return Ok(None);
    }
    if !partial {
        let shards = if missing_shards.is_empty() {
            String::new()
        } else {
            format!(" (shards {} are not among them)", missing_shards.join(", "))
        };
        return Err(EvalError::Mismatch {
            dir: out_dir.to_path_buf(),
            message: format!(
                "the outputs hold {present} of the campaign's {expected} trials{shards}: merge \
                 every shard, resume the unfinished ones, or pass --partial to merge what there \
                 is (its summary then says what is missing)"
            ),
        });
    }
    Ok(Some(Partial {
        missing_trials,
        of_trials: expected,
        missing_shards,
    }))
}

/// The shards of one sharding that none of `metas` ran (none when one of them is a whole
/// run).
///
/// # Errors
/// [`EvalError::Mismatch`] for a shard given twice or shards of different shardings.
fn missing_shards(metas: &[(&PathBuf, Meta)]) -> Result<Vec<String>, EvalError> {
    let mut seen: BTreeMap<u64, &PathBuf> = BTreeMap::new();
    let mut count = None;
    for (dir, meta) in metas {
        let Some(shard) = meta.shard else {
            return Ok(Vec::new());
        };
        if count.is_some_and(|c| c != shard.count) {
            return Err(EvalError::Mismatch {
                dir: (*dir).clone(),
                message: format!(
                    "ran shard {shard}, but another output ran a shard of {} shards: merge the \
                     shards of one sharding",
                    count.unwrap_or_default()
                ),
            });
        }
        count = Some(shard.count);
        if let Some(other) = seen.insert(shard.index, dir) {
            return Err(EvalError::Mismatch {
                dir: (*dir).clone(),
                message: format!(
                    "ran shard {shard}, as {} did: give each shard once",
                    other.display()
                ),
            });
        }
    }
    let count = count.unwrap_or(0);
    Ok((0..count)
        .filter(|k| !seen.contains_key(k))
        .map(|index| Shard { index, count }.to_string())
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A trials file of 100 MiB of zero bytes (sparse) is refused at its first line once
    /// 64 MiB are read, not read whole; a cut-off last line is dropped as before.
    #[test]
    fn a_line_longer_than_any_record_is_refused_without_reading_the_file_whole() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(TRIALS_FILE);
        std::fs::File::create(&path)
            .unwrap()
            .set_len(100 << 20)
            .unwrap();
        match read_trials(&path, false) {
            Err(EvalError::BadFile { line, message, .. }) => {
                assert_eq!(line, 1);
                assert!(message.contains("longer than the 64 MiB"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        std::fs::write(&path, "\n\n{\"cut\": ").unwrap();
        assert!(read_trials(&path, true).unwrap().is_empty());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "\n\n");
    }

    #[test]
    fn shards_parse_and_reject_bad_forms() {
        assert_eq!("1/4".parse::<Shard>(), Ok(Shard { index: 1, count: 4 }));
        assert!("4/4"
            .parse::<Shard>()
            .unwrap_err()
            .contains("counts from 0"));
        assert!("0/0".parse::<Shard>().is_err());
        assert!("x".parse::<Shard>().unwrap_err().contains("K/N"));
    }

    fn record(point: usize, index: u64) -> TrialRecord {
        TrialRecord {
            point,
            index,
            seed: index,
            parameters: BTreeMap::new(),
            outcome: Outcome::Success,
            failure_reason: None,
            failure_detail: None,
            duration_s: 1.5 + index as f64,
            steps: vec![],
            metrics: TrialMetrics {
                mpc_solves: 1,
                mpc_fallbacks: 0,
                collisions: 0,
            },
        }
    }

    #[test]
    fn a_cut_off_last_line_is_dropped_and_repaired() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(TRIALS_FILE);
        let a = serde_json::to_string(&record(0, 0)).unwrap();
        let b = serde_json::to_string(&record(0, 1)).unwrap();
        std::fs::write(&path, format!("{a}\n{}", &b[..b.len() / 2])).unwrap();
        let read = read_trials(&path, true).unwrap();
        assert_eq!(read, vec![record(0, 0)]);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), format!("{a}\n"));
        // A bad line in the middle is an error naming it.
        std::fs::write(&path, format!("{a}\nnot json\n{b}\n")).unwrap();
        let e = read_trials(&path, true).unwrap_err().to_string();
        assert!(e.contains(":2:"), "{e}");
    }
}
