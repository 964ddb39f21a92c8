//! Rerunning one trial of a finished (or running) campaign alone: the trial's mission is
//! rebuilt from the campaign file and the trial's point and index, written out resolved (its
//! seed and vehicle in it, so `quadboat run` takes it as it is), run with its full report, and
//! its record compared byte for byte with the line `trials.jsonl` holds for it.
//!
//! The campaign must be the one the output folder was run from: its hash
//! ([`Campaign::hash`]) is checked against the folder's `meta.json` before anything runs.

use crate::eval::record::TrialRecord;
use crate::eval::runner::{
    plan_trial, read_meta, read_trials, trial_record, EvalError, Meta, TrialPlan, TRIALS_FILE,
};
use crate::eval::spec::Campaign;
use crate::mission::report::{write_report, Summary};
use crate::sim::scenario::{run_mission, SimMission};
use crate::telemetry::TelemetryRow;
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// Name of the resolved mission a rerun (and a kept campaign run) writes.
pub const MISSION_FILE: &str = "mission.yaml";

/// Which trial to rerun, as `N` (trial index; point 0) or `pP-tN` (the name of its folder
/// under `--keep-runs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrialRef {
    /// Sweep point, when given.
    pub point: Option<usize>,
    /// Trial index within the point.
    pub index: u64,
}

impl std::str::FromStr for TrialRef {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!("`{s}` is not a trial: give its index (`17`) or `p<point>-t<index>` (`p2-t17`), as trials.jsonl and runs/ name them")
        };
        if let Some(rest) = s.strip_prefix('p') {
            let (point, index) = rest.split_once("-t").ok_or_else(bad)?;
            return Ok(Self {
                point: Some(point.parse().map_err(|_| bad())?),
                index: index.parse().map_err(|_| bad())?,
            });
        }
        Ok(Self {
            point: None,
            index: s.parse().map_err(|_| bad())?,
        })
    }
}

/// What a rerun did.
#[derive(Debug, Clone)]
pub struct RerunOutcome {
    /// The rerun's record.
    pub record: TrialRecord,
    /// The record as `trials.jsonl` holds it: its 1-based line and text (without the line
    /// end), or `None` when the campaign has not run the trial.
    pub recorded: Option<(usize, String)>,
    /// The rerun's record as `trials.jsonl` would hold it.
    pub line: String,
    /// The resolved mission written.
    pub mission_file: PathBuf,
    /// The run's summary (its report is in `out_dir`).
    pub summary: Summary,
}

impl RerunOutcome {
    /// Whether the rerun's record is the recorded one, byte for byte (`None`: nothing to
    /// compare).
    pub fn reproduces(&self) -> Option<bool> {
        self.recorded.as_ref().map(|(_, text)| *text == self.line)
    }

    /// The first byte at which the rerun's record departs from the recorded one, with a
    /// stretch of each around it, when they differ.
    pub fn first_difference(&self) -> Option<(usize, String, String)> {
        let (_, recorded) = self.recorded.as_ref()?;
        let (a, b) = (recorded.as_bytes(), self.line.as_bytes());
        let at = a
            .iter()
            .zip(b)
            .position(|(x, y)| x != y)
            .or_else(|| (a.len() != b.len()).then_some(a.len().min(b.len())))?;
        let around = |s: &[u8]| {
            let from = at.saturating_sub(40);
            String::from_utf8_lossy(&s[from.min(s.len())..(at + 40).min(s.len())]).into_owned()
        };
        Some((at, around(a), around(b)))
    }
}

/// Reruns trial `trial` of the campaign whose output is `campaign_dir` into `out_dir`.
/// `campaign_file` replaces the file `meta.json` names (when it has moved).
///
/// # Errors
/// [`EvalError::Mismatch`] when the campaign file is not the one the folder was run from,
/// or the trial is outside the campaign; read, trial and report errors.
pub fn rerun_trial(
    campaign_dir: &Path,
    campaign_file: Option<&Path>,
    trial: TrialRef,
    out_dir: &Path,
) -> Result<RerunOutcome, EvalError> {
    let meta = read_meta(campaign_dir)?;
    let campaign = Campaign::load(campaign_file.unwrap_or(&meta.campaign_file))?;
    check_campaign(campaign_dir, &meta, &campaign, campaign_file.is_some())?;
    let point = trial_point(campaign_dir, &meta, trial)?;
    let plan = plan_trial(&campaign, &campaign.sweep_points(), point, trial.index)?;
    let recorded = recorded_line(&campaign_dir.join(TRIALS_FILE), point, trial.index)?;
    let mission_file = write_resolved_mission(out_dir, &campaign, &plan)?;
    // The run starts from the file just written, so the file is proven to be the trial.
    let mission = SimMission::load(&mission_file).map_err(|e| EvalError::Mismatch {
        dir: out_dir.to_path_buf(),
        message: format!("the resolved mission does not read back: {e}"),
    })?;
    let mut rows: Vec<TelemetryRow> = Vec::new();
    let out = run_mission(&mission, out_dir, None, &mut rows, |_| {}).map_err(|e| {
        EvalError::Mismatch {
            dir: out_dir.to_path_buf(),
            message: format!("the trial's mission does not start: {e}"),
        }
    })?;
    let (summary, _) = write_report(out_dir, &out, &rows)
        .map_err(|e| EvalError::Report(crate::eval::report::ReportError::Run(e.to_string())))?;
    let record = trial_record(&plan, &out);
    let line = serde_json::to_string(&record).map_err(|e| EvalError::BadFile {
        path: out_dir.to_path_buf(),
        line: 0,
        message: format!("cannot encode the trial record: {e}"),
    })?;
    Ok(RerunOutcome {
        record,
        recorded,
        line,
        mission_file,
        summary,
    })
}

/// Refuses a campaign whose hash is not the folder's.
fn check_campaign(
    dir: &Path,
    meta: &Meta,
    campaign: &Campaign,
    given: bool,
) -> Result<(), EvalError> {
    let hash = campaign.hash();
    if hash == meta.campaign_hash {
        return Ok(());
    }
    let fix = if given {
        "give the campaign file the folder was run from"
    } else {
        "the campaign, its mission or its vehicle changed since: restore them, or give the \
         original campaign file with --campaign"
    };
    Err(EvalError::Mismatch {
        dir: dir.to_path_buf(),
        message: format!(
            "was run from campaign `{}` (hash {}), but {} now has hash {hash}: {fix}",
            meta.campaign,
            meta.campaign_hash,
            campaign.file.display()
        ),
    })
}

/// The trial's sweep point, checked against the campaign's points and trial count.
fn trial_point(dir: &Path, meta: &Meta, trial: TrialRef) -> Result<usize, EvalError> {
    let mismatch = |message: String| EvalError::Mismatch {
        dir: dir.to_path_buf(),
        message,
    };
    let point = match trial.point {
        Some(p) => p,
        None if meta.points == 1 => 0,
        None => {
            return Err(mismatch(format!(
                "the campaign has {} sweep points: name the trial as p<point>-t<index>, \
                 point 0 to {}",
                meta.points,
                meta.points - 1
            )))
        }
    };
    if point >= meta.points {
        return Err(mismatch(format!(
            "the campaign has {} sweep points (0 to {}), not point {point}",
            meta.points,
            meta.points - 1
        )));
    }
    if trial.index >= meta.trials {
        return Err(mismatch(format!(
            "the campaign runs {} trials per point (0 to {}), not trial {}",
            meta.trials,
            meta.trials - 1,
            trial.index
        )));
    }
    Ok(point)
}

/// The line of `trials.jsonl` that records trial `index` of `point`, as written.
fn recorded_line(
    path: &Path,
    point: usize,
    index: u64,
) -> Result<Option<(usize, String)>, EvalError> {
    // Checks every line (and its length) first, with the file named in any error.
    if read_trials(path, false)?.is_empty() {
        return Ok(None);
    }
    let io = |source| EvalError::Io {
        path: path.to_path_buf(),
        source,
    };
    let reader = std::io::BufReader::new(std::fs::File::open(path).map_err(io)?);
    for (k, line) in reader.lines().enumerate() {
        let line = line.map_err(|source| EvalError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        if let Ok(r) = serde_json::from_str::<TrialRecord>(&line) {
            if r.point == point && r.index == index {
                return Ok(Some((k + 1, line)));
            }
        }
    }
    Ok(None)
}

/// Writes the trial's mission into `dir` as a file `quadboat run` takes alone: the drawn and
/// swept values written in, its seed, and the vehicle inline (a vehicle file's path would
/// not resolve from `dir`). Returns the file.
///
/// # Errors
/// [`EvalError::Io`] when it cannot be written; [`EvalError::Trial`] when the vehicle file
/// cannot be read.
pub fn write_resolved_mission(
    dir: &Path,
    campaign: &Campaign,
    plan: &TrialPlan,
) -> Result<PathBuf, EvalError> {
    let vehicle = plan
        .mission
        .mission
        .resolve_vehicle(&campaign.mission_dir)
        .map_err(|e| EvalError::Trial {
            file: campaign.file.clone(),
            point: plan.point,
            index: plan.index,
            parameters: serde_json::to_string(&plan.parameters).unwrap_or_default(),
            message: e.to_string(),
        })?;
    let mut tree = plan.tree.clone();
    if let serde_yaml::Value::Mapping(m) = &mut tree {
        m.remove("vehicle_file");
        m.insert("seed".into(), plan.seed.into());
        m.insert(
            "vehicle".into(),
            serde_yaml::to_value(&vehicle).unwrap_or(serde_yaml::Value::Null),
        );
    }
    let header = format!(
        "# Trial {} of sweep point {} of campaign `{}` ({}), resolved: its seed, values and\n\
         # vehicle are written in. Values: {}\n",
        plan.index,
        plan.point,
        campaign.spec.name,
        campaign.file.display(),
        serde_json::to_string(&plan.parameters).unwrap_or_default()
    );
    let text = header + &serde_yaml::to_string(&tree).unwrap_or_default();
    let path = dir.join(MISSION_FILE);
    std::fs::create_dir_all(dir)
        .and_then(|()| std::fs::write(&path, text))
        .map_err(|source| EvalError::Io {
            path: path.clone(),
            source,
        })?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trials_are_named_by_index_or_by_their_runs_folder() {
        assert_eq!(
            "17".parse::<TrialRef>(),
            Ok(TrialRef {
                point: None,
                index: 17
            })
        );
        assert_eq!(
            "p2-t5".parse::<TrialRef>(),
            Ok(TrialRef {
                point: Some(2),
                index: 5
            })
        );
        for bad in ["", "p2", "p-t1", "t5", "p1-t", "-3", "p1-tx"] {
            let e = bad.parse::<TrialRef>().unwrap_err();
            assert!(e.contains("p<point>-t<index>"), "{bad}: {e}");
        }
    }
}
