//! Leg geometry (the paper's D-H table `tab:DHparameter`), joint limits, and postures.
//!
//! Each of the four legs is a two-stage serial parallelogram with three actuated joints
//! (HEE hip yaw `theta1`, HFE `theta2`, KFE `theta4`) and a hull yaw joint (AEE `theta_a`) at
//! its end. Leg `j` (index `j - 1`) has its base frame `0^j` at `(b, -b, 0)`, `(b, b, 0)`,
//! `(-b, b, 0)`, `(-b, -b, 0)` in the body frame. The kinematics that use these numbers are in
//! [`crate::control::kinematics`].

use crate::config::{check_positive, check_range, RangeError, Validate};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The D-H parameters of one leg (identical for all four), in metres and radians, with the
/// paper's values as defaults. Names follow the table: `a1p` is `a_{1'}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LegGeometry {
    /// `b`: the leg base frames sit at `(+-b, +-b, 0)` in the body frame (0.200 m).
    pub base_offset_m: f64,
    /// `a_1` (72 mm), link 1 length; `alpha_1 = pi/2`.
    pub a1_m: f64,
    /// `d_1` (44.71 mm), link 1 offset along `z_0`.
    pub d1_m: f64,
    /// `a_2` (200 mm).
    pub a2_m: f64,
    /// `a_3` (110.72 mm), the knee link.
    pub a3_m: f64,
    /// `alpha_3`, the knee link's twist: `pi` (default) or `0`. The table prints 0, but its
    /// printed `A^3'_3` is `Rot_z(theta_3) Rot_x(pi)` in all but one entry, and the closed
    /// form's x/y rows follow the `pi` chain; [`crate::control::kinematics`] compares both
    /// readings with the paper's figures. Only `0` and `pi` keep the chain in the leg plane.
    pub alpha3_rad: f64,
    /// `theta_3` (about 2.225 rad), the fixed knee-link angle.
    pub theta3_rad: f64,
    /// `a_4` (200 mm).
    pub a4_m: f64,
    /// `a_5` (200 mm), link 5 to the leg end point; `alpha_5 = -pi/2`.
    pub a5_m: f64,
    /// `theta_5`, the LEP link's fixed angle from frame `6'`: `25 pi / 36 - pi` (default). The
    /// table's `25 pi / 36` is the angle from link `4'`, which link `6'` parallels but points
    /// against; with `alpha_3 = pi` only this reading points the 200 mm end link outward (the
    /// table's value would put the LEP 0.046 m inside the HEE axis). With `alpha_3 = 0` use the
    /// table's value.
    pub theta5_rad: f64,
    /// `a_{1'}` (88 mm), first parallelogram.
    pub a1p_m: f64,
    /// `theta_{1'} = -pi/3`.
    pub theta1p_rad: f64,
    /// `a_{2'}` (200 mm).
    pub a2p_m: f64,
    /// `a_{3'}` (88 mm).
    pub a3p_m: f64,
    /// `a_{4'}` (75.46 mm), second parallelogram.
    pub a4p_m: f64,
    /// `theta_{4'}` (about 2.052 rad).
    pub theta4p_rad: f64,
    /// `a_{5'}` (200 mm).
    pub a5p_m: f64,
    /// `a_{6'}` (75.46 mm).
    pub a6p_m: f64,
}

impl Default for LegGeometry {
    fn default() -> Self {
        Self {
            base_offset_m: 0.200,
            a1_m: 0.072,
            d1_m: 0.04471,
            a2_m: 0.200,
            a3_m: 0.11072,
            alpha3_rad: PI,
            theta3_rad: 2.225,
            a4_m: 0.200,
            a5_m: 0.200,
            theta5_rad: 25.0 * PI / 36.0 - PI,
            a1p_m: 0.088,
            theta1p_rad: -PI / 3.0,
            a2p_m: 0.200,
            a3p_m: 0.088,
            a4p_m: 0.07546,
            theta4p_rad: 2.052,
            a5p_m: 0.200,
            a6p_m: 0.07546,
        }
    }
}

/// How far `alpha_3` may be from `0` or `pi` (its sine), for values written with rounding.
const ALPHA3_TOL: f64 = 1e-9;

impl LegGeometry {
    /// The paper's table read with `alpha_3 = 0` and `theta_5 = 25 pi / 36` (the reading the
    /// default replaced; kept for comparison and for vehicle files that want it).
    pub fn alpha3_zero_reading() -> Self {
        Self {
            alpha3_rad: 0.0,
            theta5_rad: 25.0 * PI / 36.0,
            ..Self::default()
        }
    }

    /// `A = pi + th1' + th3`: the direction of the knee link 3 in the leg plane (frame 1, x
    /// radial outward, y up), rad.
    pub fn knee_angle_rad(&self) -> f64 {
        PI + self.theta1p_rad + self.theta3_rad
    }

    /// `phi = A + s (pi + th4' + th5)`: the direction of the end link 5 in the leg plane,
    /// constant over the joint box (`s` = [`LegGeometry::chain_sense`]), rad.
    pub fn end_link_angle_rad(&self) -> f64 {
        self.knee_angle_rad() + self.chain_sense() * (PI + self.theta4p_rad + self.theta5_rad)
    }

    /// `cos(alpha_3)` as `+1` or `-1`: the sense in which the joint angles after link 3 turn
    /// in the leg plane.
    pub fn chain_sense(&self) -> f64 {
        if self.alpha3_rad.cos() >= 0.0 {
            1.0
        } else {
            -1.0
        }
    }
}

impl Validate for LegGeometry {
    fn validate(&self) -> Result<(), RangeError> {
        for (name, v) in [
            ("base_offset_m", self.base_offset_m),
            ("a1_m", self.a1_m),
            ("a2_m", self.a2_m),
            ("a3_m", self.a3_m),
            ("a4_m", self.a4_m),
            ("a5_m", self.a5_m),
            ("a1p_m", self.a1p_m),
            ("a2p_m", self.a2p_m),
            ("a3p_m", self.a3p_m),
            ("a4p_m", self.a4p_m),
            ("a5p_m", self.a5p_m),
            ("a6p_m", self.a6p_m),
        ] {
            check_positive(name, v)?;
            check_range(name, v, 0.0, 2.0)?;
        }
        check_range("d1_m", self.d1_m, -1.0, 1.0)?;
        if self.alpha3_rad.sin().abs() > ALPHA3_TOL || !self.alpha3_rad.is_finite() {
            return Err(RangeError::new(
                "alpha3_rad",
                self.alpha3_rad,
                "0 or pi (3.141592653589793): only these keep the leg in one plane",
            ));
        }
        // Each angle in range first: the end link's direction below depends on them.
        for (name, v) in [
            ("theta3_rad", self.theta3_rad),
            ("theta5_rad", self.theta5_rad),
            ("theta1p_rad", self.theta1p_rad),
            ("theta4p_rad", self.theta4p_rad),
        ] {
            check_range(name, v, -2.0 * PI, 2.0 * PI)?;
        }
        // The 200 mm end link must point away from the HEE axis (cosine of its direction in
        // the leg plane positive): a theta_5 meant for the other alpha_3 reading points it
        // back inside (module docs of `control::kinematics`).
        if self.end_link_angle_rad().cos() <= 0.0 {
            return Err(RangeError::new(
                "theta5_rad",
                self.theta5_rad,
                format!(
                    "a value that points the end link outward with alpha3_rad = {}: \
                     25 pi / 36 - pi = -0.9599 with alpha3_rad = pi, 25 pi / 36 = 2.1817 with 0",
                    self.alpha3_rad
                ),
            ));
        }
        Ok(())
    }
}

/// The outrigger hull carried at each leg end, modelled as a box for the posture figures.
///
/// The paper gives only the total buoyancy (about 540 N) and the overall width and height
/// ranges; these dimensions are our assumptions, chosen so that the computed width and height
/// figures land near the paper's (see the comparison table in
/// [`crate::control::kinematics`]). The hull is centred on the leg end point (LEP) in plan
/// view, with its thrust axis along the hull's length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HullGeometry {
    /// Overall hull length along its thrust axis, m (assumed 0.435 m: gives the paper's 1.29 m
    /// width in the fully-actuated mode, with the LEPs 0.635 m from the body centre).
    pub length_m: f64,
    /// Overall hull beam, m (assumed 0.12 m).
    pub beam_m: f64,
    /// Depth of the keel below the waterline, m (assumed 0.12 m: a 0.435 x 0.12 m box hull
    /// displaces the 25 kg vehicle's quarter, 6.1 l, at 0.117 m).
    pub draft_m: f64,
    /// Height of the LEP (the AEE joint on the hull deck) above the waterline, m
    /// (assumed 0.04 m).
    /// The hulls float, so this fixes the water plane in the leg frames.
    pub lep_above_waterline_m: f64,
}

impl Default for HullGeometry {
    fn default() -> Self {
        Self {
            length_m: 0.435,
            beam_m: 0.12,
            draft_m: 0.12,
            lep_above_waterline_m: 0.04,
        }
    }
}

impl Validate for HullGeometry {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("length_m", self.length_m, 1e-3, 5.0)?;
        check_range("beam_m", self.beam_m, 1e-3, 5.0)?;
        check_range("draft_m", self.draft_m, 0.0, 2.0)?;
        check_range(
            "lep_above_waterline_m",
            self.lep_above_waterline_m,
            -1.0,
            2.0,
        )
    }
}

/// The central body, modelled as a box around the leg-base plane (the plane of the body frame
/// origin and the four leg base frames `0^j`).
///
/// The paper gives no body dimensions; the defaults are our assumptions (see
/// [`crate::control::kinematics`] for how they were chosen).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BodyGeometry {
    /// Height of the body's top above the leg-base plane, m (assumed 0.185 m: puts the body
    /// top at the paper's 0.45 m above the water at zero joints, the crossbar test's start).
    pub top_above_base_m: f64,
    /// Depth of the body's underside below the leg-base plane, m (assumed 0.105 m: the body is
    /// 0.29 m deep, the paper's body top 0.45 m less its underside 0.16 m, the low-obstacle
    /// test's start).
    pub underside_below_base_m: f64,
    /// Half the body's length along `X_b`, m (assumed 0.25 m).
    pub half_length_m: f64,
    /// Half the body's width along `Y_b`, m (assumed 0.25 m).
    pub half_width_m: f64,
}

impl Default for BodyGeometry {
    fn default() -> Self {
        Self {
            top_above_base_m: 0.185,
            underside_below_base_m: 0.105,
            half_length_m: 0.25,
            half_width_m: 0.25,
        }
    }
}

impl Validate for BodyGeometry {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("top_above_base_m", self.top_above_base_m, -1.0, 2.0)?;
        check_range(
            "underside_below_base_m",
            self.underside_below_base_m,
            -1.0,
            2.0,
        )?;
        if self.top_above_base_m + self.underside_below_base_m <= 0.0 {
            return Err(RangeError::new(
                "underside_below_base_m",
                self.underside_below_base_m,
                "a value making the body's top lie above its underside",
            ));
        }
        check_range("half_length_m", self.half_length_m, 0.0, 5.0)?;
        check_range("half_width_m", self.half_width_m, 0.0, 5.0)
    }
}

/// Joint limits of every leg, `[lo, hi]` in radians (YAML: degrees, fields `*_deg`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct JointLimits {
    /// HEE (`theta_1`, hip yaw): `[-pi/2, pi/2]`.
    #[serde(rename = "hee_deg", with = "crate::config::deg_pair")]
    pub hee_rad: [f64; 2],
    /// HFE (`theta_2`): `[-pi/6, 5 pi/12]`.
    #[serde(rename = "hfe_deg", with = "crate::config::deg_pair")]
    pub hfe_rad: [f64; 2],
    /// KFE (`theta_4`): `[-pi/3, 0]`.
    #[serde(rename = "kfe_deg", with = "crate::config::deg_pair")]
    pub kfe_rad: [f64; 2],
    /// AEE (`theta_a`, hull yaw): `[-pi/2, pi/2]`.
    #[serde(rename = "aee_deg", with = "crate::config::deg_pair")]
    pub aee_rad: [f64; 2],
}

impl Default for JointLimits {
    fn default() -> Self {
        Self {
            hee_rad: [-PI / 2.0, PI / 2.0],
            hfe_rad: [-PI / 6.0, 5.0 * PI / 12.0],
            kfe_rad: [-PI / 3.0, 0.0],
            aee_rad: [-PI / 2.0, PI / 2.0],
        }
    }
}

impl JointLimits {
    /// True when every joint of `q` is inside its limits (with `tol_rad` slack).
    pub fn contains(&self, q: &LegJoints, tol_rad: f64) -> bool {
        let inside = |v: f64, r: [f64; 2]| v >= r[0] - tol_rad && v <= r[1] + tol_rad;
        inside(q.hee_rad, self.hee_rad)
            && inside(q.hfe_rad, self.hfe_rad)
            && inside(q.kfe_rad, self.kfe_rad)
            && inside(q.aee_rad, self.aee_rad)
    }
}

impl Validate for JointLimits {
    fn validate(&self) -> Result<(), RangeError> {
        for (name, r) in [
            ("hee_deg", self.hee_rad),
            ("hfe_deg", self.hfe_rad),
            ("kfe_deg", self.kfe_rad),
            ("aee_deg", self.aee_rad),
        ] {
            let deg = [r[0].to_degrees(), r[1].to_degrees()];
            if !(r[0].is_finite() && r[1].is_finite() && r[0] < r[1]) || r[0] < -PI || r[1] > PI {
                return Err(RangeError::new(
                    name,
                    format!("[{}, {}]", deg[0], deg[1]),
                    "[lo, hi] with -180 <= lo < hi <= 180 (degrees)",
                ));
            }
        }
        Ok(())
    }
}

/// The four joint angles of one leg, in radians.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LegJoints {
    /// HEE, `theta_1` (hip yaw).
    pub hee_rad: f64,
    /// HFE, `theta_2` (hip flexion).
    pub hfe_rad: f64,
    /// KFE, `theta_4` (knee flexion).
    pub kfe_rad: f64,
    /// AEE, `theta_a` (hull yaw).
    pub aee_rad: f64,
}

impl LegJoints {
    /// Builds joint angles from radians, in the order HEE, HFE, KFE, AEE.
    pub fn new(hee_rad: f64, hfe_rad: f64, kfe_rad: f64, aee_rad: f64) -> Self {
        Self {
            hee_rad,
            hfe_rad,
            kfe_rad,
            aee_rad,
        }
    }
}

/// The joint angles of all four legs (index `j - 1` for the paper's leg `j`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Posture {
    /// Joint angles of legs 1..4.
    pub legs: [LegJoints; 4],
}

impl Posture {
    /// The fully-actuated (X) mode of the paper: every joint at zero, so the thrusters point
    /// along `zeta_j = +-pi/4` and every moment arm is `l_c + l_b = 0.637 m`.
    pub fn fully_actuated() -> Self {
        Self::default()
    }

    /// The underactuated mode: legs as in the fully-actuated mode, each hull turned by its AEE
    /// joint to `theta_a = -zeta_j` so that every thrust direction `theta_a - theta_1 + zeta_j`
    /// is zero (hulls aligned fore-aft). The paper shows this mode only in a figure; keeping
    /// HEE at zero is our choice.
    pub fn underactuated(zeta_rad: &[f64; 4]) -> Self {
        let mut p = Self::default();
        for (leg, zeta) in p.legs.iter_mut().zip(zeta_rad) {
            leg.aee_rad = -zeta;
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_match_the_paper() {
        let g = LegGeometry::default();
        g.validate().unwrap();
        JointLimits::default().validate().unwrap();
        assert!((g.theta5_rad + PI - 2.181661564992912).abs() < 1e-12);
        assert_eq!(g.alpha3_rad, PI);
        assert!(JointLimits::default().contains(&LegJoints::default(), 0.0));
    }

    #[test]
    fn a_theta5_of_the_other_reading_is_refused() {
        LegGeometry::alpha3_zero_reading().validate().unwrap();
        let mixed = LegGeometry {
            alpha3_rad: 0.0,
            ..LegGeometry::default()
        };
        let err = mixed.validate().unwrap_err().to_string();
        assert!(
            err.contains("theta5_rad") && err.contains("outward"),
            "{err}"
        );
        let other = LegGeometry {
            theta5_rad: 25.0 * PI / 36.0,
            ..LegGeometry::default()
        };
        assert!(other.validate().is_err());
    }

    #[test]
    fn hull_and_body_defaults_are_valid() {
        HullGeometry::default().validate().unwrap();
        BodyGeometry::default().validate().unwrap();
        let b = BodyGeometry {
            top_above_base_m: -0.2,
            underside_below_base_m: 0.1,
            ..Default::default()
        };
        assert_eq!(b.validate().unwrap_err().field, "underside_below_base_m");
    }

    #[test]
    fn inverted_limits_are_rejected() {
        let l = JointLimits {
            kfe_rad: [0.0, -1.0],
            ..Default::default()
        };
        assert_eq!(l.validate().unwrap_err().field, "kfe_deg");
    }
}
