//! A mission's settle/pickup decision run open loop on recorded camera errors: when would each
//! `settle` step have declared the target settled, and so when would the pickup that follows
//! it have started. The decision is the mission's own [`SettleMonitor`]; the errors are the
//! replay's filtered body-frame estimate (the vehicle did what it did in the recording, so only
//! the decision is replayed, not the control).
//!
//! Each settle step is evaluated from the first frame; its `timeout_s` counts from there too.

use crate::mission::settle::{BodyError, SettleMonitor, SettleState};
use crate::mission::spec::MissionSpec;
use crate::mission::spec::StepAction;
use nalgebra::Vector3;
use serde::Serialize;

/// One frame of the replay as the decision sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecisionSample {
    /// Frame time, ns.
    pub timestamp_ns: u64,
    /// The tracked (not lost) body-frame estimate `[x_e, y_e, psi_e]`, m and rad.
    pub estimate: Option<Vector3<f64>>,
}

/// What one settle step would have decided.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SettleDecision {
    /// The step's name.
    pub step: String,
    /// Tolerance on each axis, m.
    pub tolerance_m: f64,
    /// Heading tolerance, rad.
    pub tolerance_rad: f64,
    /// Dwell, s.
    pub dwell_s: f64,
    /// Seconds from the first frame to the settle decision.
    pub settled_after_s: Option<f64>,
    /// The frame time of the decision, ns.
    pub settled_timestamp_ns: Option<u64>,
    /// The step's timeout passed before it settled.
    pub timed_out: bool,
    /// The longest continuous time within tolerance, s.
    pub longest_hold_s: f64,
    /// Frames in which the target was not tracked.
    pub frames_not_tracked: usize,
    /// The next step, when it is a pickup: it would have started at the settle decision.
    pub pickup_step: Option<String>,
    /// Seconds from the first frame to the pickup's start.
    pub pickup_attempt_after_s: Option<f64>,
}

/// Runs every settle step of `mission` over `samples` (in time order).
pub fn settle_decisions(mission: &MissionSpec, samples: &[DecisionSample]) -> Vec<SettleDecision> {
    let t0 = samples.first().map_or(0, |s| s.timestamp_ns);
    let mut out = Vec::new();
    for (i, step) in mission.steps.iter().enumerate() {
        let StepAction::Settle(settle) = &step.action else {
            continue;
        };
        let mut monitor = SettleMonitor::new(settle);
        let mut decision = SettleDecision {
            step: step.name.clone(),
            tolerance_m: settle.tolerance_m,
            tolerance_rad: settle.tolerance_rad,
            dwell_s: settle.dwell_s,
            settled_after_s: None,
            settled_timestamp_ns: None,
            timed_out: false,
            longest_hold_s: 0.0,
            frames_not_tracked: 0,
            pickup_step: mission
                .steps
                .get(i + 1)
                .filter(|s| matches!(s.action, StepAction::Pickup(_)))
                .map(|s| s.name.clone()),
            pickup_attempt_after_s: None,
        };
        for s in samples {
            let t_s = s.timestamp_ns.saturating_sub(t0) as f64 / 1e9;
            if step.timeout_s.is_some_and(|limit| t_s > limit) {
                decision.timed_out = true;
                break;
            }
            let state = match &s.estimate {
                Some(e) => monitor.update(t_s, BodyError::from(*e), true),
                None => {
                    decision.frames_not_tracked += 1;
                    monitor.update(t_s, BodyError::from(Vector3::zeros()), false)
                }
            };
            match state {
                SettleState::Holding { held_s } => {
                    decision.longest_hold_s = decision.longest_hold_s.max(held_s);
                }
                SettleState::Settled => {
                    decision.longest_hold_s = decision.longest_hold_s.max(settle.dwell_s);
                    decision.settled_after_s = Some(t_s);
                    decision.settled_timestamp_ns = Some(s.timestamp_ns);
                    if decision.pickup_step.is_some() {
                        decision.pickup_attempt_after_s = Some(t_s);
                    }
                    break;
                }
                SettleState::NotDetected | SettleState::Outside => {}
            }
        }
        out.push(decision);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mission(dwell_s: f64, timeout_s: f64) -> MissionSpec {
        let yaml = format!(
            "name: m\nworld:\n  targets:\n    - name: buoy\n      position_m: [1.0, 0.0]\n      mass_kg: 1.0\n      diameter_m: 0.14\n      \
             tags: [{{family: tag36h11, id: 0, size_m: 0.12}}]\nsteps:\n  - name: settle\n    \
             settle: {{target: buoy, tolerance_m: 0.02, tolerance_deg: 3, dwell_s: {dwell_s}}}\n    \
             timeout_s: {timeout_s}\n  - name: grab\n    pickup: {{target: buoy}}\n"
        );
        serde_yaml::from_str(&yaml).unwrap()
    }

    /// x_e decays as `0.42 + 0.1 exp(-t / 2)` (sampled at 10 Hz from t = 1 s): inside the
    /// 0.02 m tolerance once `0.1 exp(-t / 2) <= 0.02`, i.e. `t >= 2 ln 5 = 3.219 s`, so the
    /// first inside sample is 3.3 s and settling `dwell` later.
    #[test]
    fn settles_dwell_after_entering_the_tolerance() {
        let samples: Vec<_> = (10..200)
            .map(|k| {
                let t = f64::from(k) / 10.0;
                DecisionSample {
                    timestamp_ns: k as u64 * 100_000_000,
                    estimate: Some(Vector3::new(0.42 + 0.1 * (-t / 2.0).exp(), 0.0, 0.0)),
                }
            })
            .collect();
        let d = &settle_decisions(&mission(4.0, 60.0), &samples)[0];
        // From the first frame (1.0 s): inside at 3.3 s, settled at 7.3 s -> 6.3 s after.
        assert!((d.settled_after_s.unwrap() - 6.3).abs() < 1e-9, "{d:?}");
        assert_eq!(d.settled_timestamp_ns, Some(7_300_000_000));
        assert_eq!(d.pickup_step.as_deref(), Some("grab"));
        assert_eq!(d.pickup_attempt_after_s, d.settled_after_s);
        assert!(!d.timed_out);
        // A timeout before that: no decision.
        let d = &settle_decisions(&mission(4.0, 5.0), &samples)[0];
        assert!(d.timed_out && d.settled_after_s.is_none());
        assert!((d.longest_hold_s - 2.7).abs() < 1e-9, "{d:?}");
    }

    #[test]
    fn a_tracking_gap_restarts_the_dwell() {
        let samples: Vec<_> = (0..100u64)
            .map(|k| DecisionSample {
                timestamp_ns: k * 100_000_000,
                estimate: (k != 30).then(|| Vector3::new(0.42, 0.0, 0.0)),
            })
            .collect();
        let d = &settle_decisions(&mission(4.0, 60.0), &samples)[0];
        // Inside from 0 s, a gap at 3.0 s, inside again from 3.1 s: settled at 7.1 s.
        assert!((d.settled_after_s.unwrap() - 7.1).abs() < 1e-9, "{d:?}");
        assert_eq!(d.frames_not_tracked, 1);
    }
}
