//! The posture solver: a symmetric posture that meets width and height constraints (to pass
//! a narrow passage, a crossbar or a low obstacle), as close as possible to the current one.
//!
//! It searches mirror-symmetric postures ([`symmetric_posture`]) on a grid over HEE, HFE and
//! KFE, with each AEE turned with its HEE so the hulls keep their heading (the thrust
//! directions of the fully-actuated mode stay as they are), and returns the feasible posture
//! nearest the current one in joint space. With a width constraint the grid is 2.5 deg steps
//! on HEE and 40 x 20 points on HFE and KFE (under a second in release); heights alone do not
//! depend on HEE, so without one it keeps the current hip yaw and searches 120 x 60 points of
//! HFE and KFE (a few milliseconds).

use crate::control::kinematics::{linspace, posture_figures, symmetric_posture, PostureFigures};
use crate::model::{LegJoints, Posture, VehicleParams};

/// Constraints on the whole vehicle's figures; `None` leaves a figure free.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FigureConstraints {
    /// Overall width at most, m.
    pub max_width_m: Option<f64>,
    /// Body top at most, m above the water.
    pub max_body_top_m: Option<f64>,
    /// Body underside at least, m above the water.
    pub min_underside_m: Option<f64>,
}

impl FigureConstraints {
    /// True when `f` meets every constraint.
    pub fn met_by(&self, f: &PostureFigures) -> bool {
        self.max_width_m.is_none_or(|w| f.width_y_m <= w)
            && self.max_body_top_m.is_none_or(|h| f.body_top_m <= h)
            && self.min_underside_m.is_none_or(|c| f.body_underside_m >= c)
    }
}

/// No posture of the searched family meets the constraints.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("no symmetric posture meets {constraints:?} (narrowest {narrowest_m:.3} m, lowest top {lowest_top_m:.3} m, highest underside {highest_underside_m:.3} m)")]
pub struct NoPosture {
    /// The constraints asked for.
    pub constraints: FigureConstraints,
    /// The narrowest width found, m.
    pub narrowest_m: f64,
    /// The lowest body top found, m.
    pub lowest_top_m: f64,
    /// The highest underside found, m.
    pub highest_underside_m: f64,
}

/// The feasible symmetric posture nearest `current`, with its figures (`current` itself when
/// it already meets the constraints).
///
/// # Errors
/// [`NoPosture`] with the best figures reached when nothing meets the constraints.
pub fn solve_posture(
    params: &VehicleParams,
    constraints: &FigureConstraints,
    current: &Posture,
) -> Result<(Posture, PostureFigures), NoPosture> {
    let here = posture_figures(params, current);
    if constraints.met_by(&here) {
        return Ok((*current, here));
    }
    let l = &params.joint_limits;
    // Heights do not depend on HEE: without a width constraint keep the current hip yaw and
    // search the leg's flexion alone, on a finer grid.
    let (hee, hfe, kfe): (Vec<f64>, Vec<f64>, Vec<f64>) = if constraints.max_width_m.is_none() {
        (
            vec![current.legs[0].hee_rad],
            linspace(l.hfe_rad, 120).collect(),
            linspace(l.kfe_rad, 60).collect(),
        )
    } else {
        (
            linspace(l.hee_rad, 73).collect(),
            linspace(l.hfe_rad, 40).collect(),
            linspace(l.kfe_rad, 20).collect(),
        )
    };
    let mut best: Option<(f64, Posture, PostureFigures)> = None;
    let (mut narrowest, mut lowest, mut highest) = (f64::MAX, f64::MAX, f64::MIN);
    for &h in &hee {
        // Keeping the hull heading needs AEE = HEE; skip where the AEE cannot follow.
        if h < l.aee_rad[0] || h > l.aee_rad[1] {
            continue;
        }
        for &f in &hfe {
            for &k in &kfe {
                let p = symmetric_posture(&LegJoints::new(h, f, k, h));
                let fig = posture_figures(params, &p);
                narrowest = narrowest.min(fig.width_y_m);
                lowest = lowest.min(fig.body_top_m);
                highest = highest.max(fig.body_underside_m);
                if !constraints.met_by(&fig) {
                    continue;
                }
                let d: f64 = p
                    .legs
                    .iter()
                    .zip(&current.legs)
                    .map(|(a, b)| {
                        (a.hee_rad - b.hee_rad).powi(2)
                            + (a.hfe_rad - b.hfe_rad).powi(2)
                            + (a.kfe_rad - b.kfe_rad).powi(2)
                            + (a.aee_rad - b.aee_rad).powi(2)
                    })
                    .sum();
                if best.as_ref().is_none_or(|(bd, _, _)| d < *bd) {
                    best = Some((d, p, fig));
                }
            }
        }
    }
    best.map(|(_, p, f)| (p, f)).ok_or(NoPosture {
        constraints: *constraints,
        narrowest_m: narrowest,
        lowest_top_m: lowest,
        highest_underside_m: highest,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solver_meets_each_obstacle_constraint_nearest_the_start() {
        let params = VehicleParams::default();
        let start = Posture::fully_actuated();
        let zero = posture_figures(&params, &start);
        for c in [
            FigureConstraints {
                max_width_m: Some(1.05),
                ..Default::default()
            },
            FigureConstraints {
                max_body_top_m: Some(0.37),
                ..Default::default()
            },
            FigureConstraints {
                min_underside_m: Some(0.25),
                ..Default::default()
            },
        ] {
            let (p, fig) = solve_posture(&params, &c, &start).unwrap();
            assert!(c.met_by(&fig) && c.met_by(&posture_figures(&params, &p)));
            // Height constraints are met by the legs' flexion alone: nearest means HEE stays 0.
            if c.max_width_m.is_none() {
                assert!(p.legs[0].hee_rad.abs() < 1e-12, "{:?}", p.legs[0]);
            }
        }
        // The start already meets a loose constraint: it is its own answer.
        let loose = FigureConstraints {
            max_width_m: Some(zero.width_y_m + 0.01),
            ..Default::default()
        };
        let (p, _) = solve_posture(&params, &loose, &start).unwrap();
        assert_eq!(p, start);
    }

    #[test]
    fn impossible_constraints_report_the_best_reached() {
        let params = VehicleParams::default();
        let c = FigureConstraints {
            max_width_m: Some(0.2),
            ..Default::default()
        };
        let err = solve_posture(&params, &c, &Posture::fully_actuated()).unwrap_err();
        assert!(err.narrowest_m > 0.2 && err.narrowest_m < 1.29);
    }
}
