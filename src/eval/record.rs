//! What a campaign keeps of each trial: one [`TrialRecord`] per line of `trials.jsonl`,
//! written by the runner and read by the report (and by `--resume` and `eval merge`).

use crate::mission::runner::{FailureReason, Outcome};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How a step of a trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepOutcome {
    /// Its last run succeeded.
    Success,
    /// Its last run failed.
    Failure,
    /// The mission ended before it.
    NotRun,
}

/// One step of a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialStep {
    /// Step name.
    pub name: String,
    /// How its last run ended, or `not_run`.
    pub outcome: StepOutcome,
    /// Time spent in it, s.
    pub duration_s: f64,
    /// Retries.
    pub retries: u32,
}

/// Key metrics of a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialMetrics {
    /// MPC solves.
    pub mpc_solves: u64,
    /// MPC fallbacks.
    pub mpc_fallbacks: u64,
    /// Collisions recorded.
    pub collisions: usize,
}

/// One line of `trials.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialRecord {
    /// Sweep point (0 without a sweep).
    pub point: usize,
    /// Trial index within the point.
    pub index: u64,
    /// The trial's seed (also the mission's).
    pub seed: u64,
    /// Every drawn or swept value, by parameter name as written in the campaign.
    pub parameters: BTreeMap<String, serde_json::Value>,
    /// `success` or `failure`.
    pub outcome: Outcome,
    /// Why it failed (the mission's failure reason).
    pub failure_reason: Option<FailureReason>,
    /// Detail of the failure.
    pub failure_detail: Option<String>,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// The steps in mission order.
    pub steps: Vec<TrialStep>,
    /// Key metrics.
    pub metrics: TrialMetrics,
}

impl TrialRecord {
    /// The trial succeeded.
    pub fn success(&self) -> bool {
        self.outcome == Outcome::Success
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_read_back_as_written_with_the_same_words() {
        let line = r#"{"point":1,"index":7,"seed":9,"parameters":{"wind":3.0},"outcome":"failure","failure_reason":"geofence_breach","failure_detail":"left","duration_s":12.5,"steps":[{"name":"a","outcome":"success","duration_s":2.0,"retries":0},{"name":"b","outcome":"not_run","duration_s":0.0,"retries":0}],"metrics":{"mpc_solves":3,"mpc_fallbacks":0,"collisions":0}}"#;
        let r: TrialRecord = serde_json::from_str(line).unwrap();
        assert_eq!(r.outcome, Outcome::Failure);
        assert_eq!(r.failure_reason, Some(FailureReason::GeofenceBreach));
        assert_eq!(r.steps[1].outcome, StepOutcome::NotRun);
        assert!(!r.success());
        assert_eq!(serde_json::to_string(&r).unwrap(), line);
        let bad = line.replace("\"not_run\"", "\"skipped\"");
        assert!(serde_json::from_str::<TrialRecord>(&bad).is_err());
    }
}
