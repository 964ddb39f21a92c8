//! Every tunable number of the MPC, with the paper's values as defaults.
//!
//! [`MpcSettings`] is loadable from YAML (unknown fields are errors) and range-checked by
//! [`Validate`] when the controller is built.

use crate::config::{check_non_negative, check_positive, RangeError, Validate};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::PathBuf;

/// What the controller commands when a solve does not give a usable solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FallbackMode {
    /// Apply the next input of the last good plan while it lasts, then stop (zero velocity).
    PreviousPlanThenStop,
    /// Stop (zero velocity) at once.
    Stop,
}

/// How the QP data reach the solver each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UpdateMode {
    /// Overwrite `A` and `b` of the solver built once (the normal mode).
    InPlace,
    /// Build a fresh solver every step from the same data: the reference that tests and
    /// benchmarks compare the in-place update against.
    Rebuild,
}

/// Which bounds share one slack variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SlackGrouping {
    /// One slack per stage `k`, shared by the six bounds of `eta_e[k]`: the stage pays for its
    /// largest violation (m and rad counted alike). `N` slacks and `N` sign rows.
    PerStage,
    /// One slack per stage and component, shared by its lower and upper bound. `3N` slacks and
    /// `3N` sign rows.
    PerComponent,
}

/// Soft box bounds on the error state `eta_e[k]`, `k = 1..N`, enforced through non-negative
/// slacks: `eta_min - s <= eta_e <= eta_max + s`, one slack per stage or per stage and
/// component ([`SlackGrouping`]).
///
/// The slack cost is `l1 * s + l2 * s^2`. An L1 term makes the penalty exact: when the bounds
/// can be met and `l1` exceeds the Lagrange multipliers of the bounds sharing the slack (their
/// sum, for a shared slack), the optimum has `s = 0` and is the hard-constrained optimum; an
/// infeasible start (a measured error beyond the box) still gives a solution instead of an
/// infeasible QP. The small quadratic term penalises large violations more. `eta_e[0]` is the
/// measurement and is not bounded: no input could change it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SoftStateBounds {
    /// Lower bound `[x_e, y_e, psi_e]` in m, m, rad.
    pub eta_e_min: [f64; 3],
    /// Upper bound `[x_e, y_e, psi_e]` in m, m, rad.
    pub eta_e_max: [f64; 3],
    /// Linear slack weight per unit of violation (cost per m, or per rad).
    pub slack_l1_weight: f64,
    /// Quadratic slack weight (cost per m^2, or per rad^2).
    pub slack_l2_weight: f64,
    /// Which bounds share a slack. One per stage (the default) gives the smaller QP (`N`
    /// slacks instead of `3N`); BENCHMARKS.md compares the two.
    pub slack_grouping: SlackGrouping,
}

impl Default for SoftStateBounds {
    fn default() -> Self {
        Self {
            eta_e_min: [-5.0, -5.0, -PI],
            eta_e_max: [5.0, 5.0, PI],
            slack_l1_weight: 1e5,
            slack_l2_weight: 1e3,
            slack_grouping: SlackGrouping::PerStage,
        }
    }
}

impl Validate for SoftStateBounds {
    fn validate(&self) -> Result<(), RangeError> {
        for i in 0..3 {
            let lo = self.eta_e_min[i];
            let hi = self.eta_e_max[i];
            if !lo.is_finite() {
                return Err(RangeError::new(
                    format!("eta_e_min[{i}]"),
                    lo,
                    "a finite number",
                ));
            }
            if !(hi.is_finite() && hi > lo) {
                return Err(RangeError::new(
                    format!("eta_e_max[{i}]"),
                    hi,
                    format!("a finite number > eta_e_min[{i}] = {lo}"),
                ));
            }
        }
        check_non_negative("slack_l1_weight", self.slack_l1_weight)?;
        check_non_negative("slack_l2_weight", self.slack_l2_weight)?;
        if self.slack_l1_weight == 0.0 && self.slack_l2_weight == 0.0 {
            // A free slack would remove the bound altogether.
            return Err(RangeError::new(
                "slack_l1_weight",
                0.0,
                "a number > 0 when slack_l2_weight is 0",
            ));
        }
        Ok(())
    }
}

/// Settings of the error-model MPC. Defaults are the paper's (section "Movement Control").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MpcSettings {
    /// Prediction horizon `N`, in steps.
    pub horizon_steps: usize,
    /// Sampling time `Ts` of the Euler discretisation and of the control loop, in s.
    pub ts_s: f64,
    /// Stage state weight `diag(Q)` on `[x_e, y_e, psi_e]` (cost per m^2, m^2, rad^2).
    pub q: [f64; 3],
    /// Input weight `diag(Qv)` on `[u, v, omega]` (cost per (m/s)^2, (m/s)^2, (rad/s)^2).
    pub qv: [f64; 3],
    /// Terminal state weight `diag(QN)` (units as `q`).
    pub qn: [f64; 3],
    /// Lower hard bound on `[u, v, omega]` in m/s, m/s, rad/s.
    pub v_min: [f64; 3],
    /// Upper hard bound on `[u, v, omega]` in m/s, m/s, rad/s.
    pub v_max: [f64; 3],
    /// Soft bounds on the error state; `None` leaves the state unbounded.
    pub state_bounds: Option<SoftStateBounds>,
    /// Interior-point iteration limit per step (the caller's iteration budget).
    pub max_iter: u32,
    /// Solver time limit per step in s. Infinite by default: a finite limit makes results
    /// depend on the machine.
    pub time_limit_s: f64,
    /// Absolute duality-gap tolerance of the solver (cost units).
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance of the solver (dimensionless).
    pub tol_gap_rel: f64,
    /// Primal and dual feasibility tolerance of the solver (dimensionless, scaled residual).
    pub tol_feas: f64,
    /// Whether the solver equilibrates (rescales) the QP at build time. In-place updates
    /// reuse the scaling computed at build. Off by default: without it Clarabel needs 5
    /// instead of 6 iterations on this QP at `N = 20` (BENCHMARKS.md), at unchanged
    /// tolerances, and its plans agree with the equilibrated solve to 1e-7 (tests).
    pub equilibrate_enable: bool,
    /// Fraction of the step to the cone boundary the interior-point method takes, in (0, 1)
    /// (Clarabel's `max_step_fraction`). 0.999 rather than Clarabel's 0.99 saves one to two
    /// of about ten iterations on this QP at unchanged tolerances.
    pub max_step_fraction: f64,
    /// Whether each linear solve of the solver is followed by iterative refinement. Off by
    /// default: on this small, well-scaled KKT system refinement costs about a third of the
    /// step time and changes no iteration count; convergence is still judged on the true
    /// residuals, so the tolerances above hold either way.
    pub iterative_refinement: bool,
    /// Whether a reduced-accuracy solution (`AlmostSolved`) is applied rather than treated
    /// as a failure.
    pub accept_almost_solved: bool,
    /// What to command when a solve fails.
    pub fallback: FallbackMode,
    /// How QP data reach the solver each step.
    pub update_mode: UpdateMode,
    /// Whether each step first solves the QP without its inequalities (a Riccati recursion,
    /// exact) and applies that plan when it meets every bound, which makes it the QP's
    /// optimum; Clarabel runs only when a bound is violated. On by default; off, every step
    /// calls Clarabel (the reference the fast path is tested and benchmarked against).
    pub equality_first: bool,
    /// Directory where the QP of a failed solve is written as JSON (Clarabel's format);
    /// `None` (the default) writes nothing.
    pub dump_failed_qp_dir: Option<PathBuf>,
}

impl Default for MpcSettings {
    fn default() -> Self {
        Self {
            horizon_steps: 20,
            ts_s: 0.1,
            q: [4000.0, 4000.0, 1000.0],
            qv: [0.01, 0.01, 0.01],
            qn: [4000.0, 4000.0, 1000.0],
            v_min: [-0.8, -0.8, -PI / 3.0],
            v_max: [0.8, 0.8, PI / 3.0],
            state_bounds: Some(SoftStateBounds::default()),
            max_iter: 50,
            time_limit_s: f64::INFINITY,
            tol_gap_abs: 1e-8,
            tol_gap_rel: 1e-8,
            tol_feas: 1e-8,
            equilibrate_enable: false,
            max_step_fraction: 0.999,
            iterative_refinement: false,
            accept_almost_solved: true,
            fallback: FallbackMode::PreviousPlanThenStop,
            update_mode: UpdateMode::InPlace,
            equality_first: true,
            dump_failed_qp_dir: None,
        }
    }
}

/// Largest horizon accepted: 100 s at the default 0.1 s step, far beyond any use.
pub const MAX_HORIZON_STEPS: usize = 1000;

impl Validate for MpcSettings {
    fn validate(&self) -> Result<(), RangeError> {
        if !(1..=MAX_HORIZON_STEPS).contains(&self.horizon_steps) {
            return Err(RangeError::new(
                "horizon_steps",
                self.horizon_steps,
                format!("an integer in [1, {MAX_HORIZON_STEPS}]"),
            ));
        }
        check_positive("ts_s", self.ts_s)?;
        for i in 0..3 {
            check_non_negative(&format!("q[{i}]"), self.q[i])?;
            // Qv > 0 keeps the QP strictly convex in the inputs (a unique command).
            check_positive(&format!("qv[{i}]"), self.qv[i])?;
            check_non_negative(&format!("qn[{i}]"), self.qn[i])?;
            // Zero velocity must be admissible: it is the stop command of the fallback.
            let lo = self.v_min[i];
            let hi = self.v_max[i];
            if !(lo.is_finite() && lo <= 0.0) {
                return Err(RangeError::new(
                    format!("v_min[{i}]"),
                    lo,
                    "a finite number <= 0",
                ));
            }
            if !(hi.is_finite() && hi >= 0.0 && hi > lo) {
                return Err(RangeError::new(
                    format!("v_max[{i}]"),
                    hi,
                    format!("a finite number >= 0 and > v_min[{i}] = {lo}"),
                ));
            }
        }
        if let Some(bounds) = &self.state_bounds {
            bounds.validate().map_err(|e| e.within("state_bounds"))?;
        }
        if self.max_iter == 0 {
            return Err(RangeError::new("max_iter", 0, "an integer >= 1"));
        }
        if self.time_limit_s.is_nan() || self.time_limit_s <= 0.0 {
            return Err(RangeError::new(
                "time_limit_s",
                self.time_limit_s,
                "a number > 0 (or .inf)",
            ));
        }
        check_positive("tol_gap_abs", self.tol_gap_abs)?;
        check_positive("tol_gap_rel", self.tol_gap_rel)?;
        check_positive("tol_feas", self.tol_feas)?;
        if !(self.max_step_fraction > 0.0 && self.max_step_fraction < 1.0) {
            return Err(RangeError::new(
                "max_step_fraction",
                self.max_step_fraction,
                "a number in (0, 1)",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::parse_yaml;
    use std::path::Path;

    #[test]
    fn defaults_are_the_papers_and_valid() {
        let s = MpcSettings::default();
        assert_eq!(s.q, [4000.0, 4000.0, 1000.0]);
        assert_eq!(s.qn, s.q);
        assert_eq!(s.qv, [0.01; 3]);
        assert_eq!(s.v_max[2], PI / 3.0);
        assert!(s.time_limit_s.is_infinite());
        assert_eq!(s.validate(), Ok(()));
    }

    #[test]
    fn yaml_round_trip_and_unknown_fields() {
        let text = "horizon_steps: 10\nstate_bounds:\n  slack_l2_weight: 2.0\n";
        let s: MpcSettings = parse_yaml(text, Path::new("mpc.yml")).unwrap();
        assert_eq!(s.horizon_steps, 10);
        assert_eq!(s.state_bounds.as_ref().unwrap().slack_l2_weight, 2.0);
        assert_eq!(s.ts_s, 0.1);
        let back: MpcSettings = serde_yaml::from_str(&serde_yaml::to_string(&s).unwrap()).unwrap();
        assert_eq!(back, s);
        let text = "iterative_refinement: true\nstate_bounds:\n  slack_grouping: per_component\n";
        let s: MpcSettings = parse_yaml(text, Path::new("mpc.yml")).unwrap();
        assert!(s.iterative_refinement);
        assert_eq!(
            s.state_bounds.as_ref().unwrap().slack_grouping,
            SlackGrouping::PerComponent
        );
        let err = parse_yaml::<MpcSettings>("horizon: 3\n", Path::new("mpc.yml")).unwrap_err();
        assert!(err.to_string().contains("horizon"), "{err}");
    }

    #[test]
    fn validation_names_the_field() {
        type Mutation = Box<dyn Fn(&mut MpcSettings)>;
        let cases: Vec<(Mutation, &str)> = vec![
            (Box::new(|s| s.horizon_steps = 0), "horizon_steps"),
            (Box::new(|s| s.ts_s = -0.1), "ts_s"),
            (Box::new(|s| s.q[1] = -1.0), "q[1]"),
            (Box::new(|s| s.qv[2] = 0.0), "qv[2]"),
            (Box::new(|s| s.qn[0] = f64::NAN), "qn[0]"),
            (Box::new(|s| s.v_min[0] = 0.1), "v_min[0]"),
            (Box::new(|s| s.v_max[2] = -0.1), "v_max[2]"),
            (Box::new(|s| s.max_iter = 0), "max_iter"),
            (Box::new(|s| s.time_limit_s = 0.0), "time_limit_s"),
            (Box::new(|s| s.tol_feas = 0.0), "tol_feas"),
            (Box::new(|s| s.max_step_fraction = 1.0), "max_step_fraction"),
            (Box::new(|s| s.max_step_fraction = 0.0), "max_step_fraction"),
            (
                Box::new(|s| s.state_bounds.as_mut().unwrap().eta_e_max[1] = -6.0),
                "state_bounds.eta_e_max[1]",
            ),
            (
                Box::new(|s| {
                    let b = s.state_bounds.as_mut().unwrap();
                    b.slack_l1_weight = 0.0;
                    b.slack_l2_weight = 0.0;
                }),
                "state_bounds.slack_l1_weight",
            ),
        ];
        for (mutate, field) in cases {
            let mut s = MpcSettings::default();
            mutate(&mut s);
            let err = s.validate().unwrap_err();
            assert_eq!(err.field, field);
        }
    }
}
