//! Thruster parameters and the propulsion geometry of the paper's allocation model.
//!
//! Each hull carries one thruster pushing along the hull axis, forward or reverse (about 10 N
//! each way), commanded by a PWM duty cycle between 6.1 % and 8.8 %. The thrust direction of
//! hull `j` is `theta_j = theta_a^j - theta_1^j + zeta_j` (paper eq. `thrust_angle`); the
//! allocation that uses these numbers is in [`crate::control::allocation`].

use crate::config::{check_non_negative, check_positive, check_range, RangeError, Validate};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_4;

/// One thruster's force limits and command mapping (identical for all four hulls).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThrusterParams {
    /// Largest forward thrust in newtons (about 10 N).
    pub max_forward_n: f64,
    /// Largest reverse thrust in newtons, as a positive number (about 10 N).
    pub max_reverse_n: f64,
    /// PWM duty-cycle mapping.
    pub pwm: PwmParams,
}

impl Default for ThrusterParams {
    fn default() -> Self {
        Self {
            max_forward_n: 10.0,
            max_reverse_n: 10.0,
            pwm: PwmParams::default(),
        }
    }
}

impl Validate for ThrusterParams {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("max_forward_n", self.max_forward_n, 1e-3, 1000.0)?;
        check_range("max_reverse_n", self.max_reverse_n, 1e-3, 1000.0)?;
        self.pwm.validate().map_err(|e| e.within("pwm"))
    }
}

/// The PWM duty-cycle command of a thruster's regulator, in percent of the period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PwmParams {
    /// Duty cycle giving full reverse thrust (6.1 %).
    pub duty_full_reverse_pct: f64,
    /// Duty cycle giving zero thrust (midway, 7.45 %).
    pub duty_neutral_pct: f64,
    /// Duty cycle giving full forward thrust (8.8 %).
    pub duty_full_forward_pct: f64,
    /// Half-width of the regulator's dead band around neutral, in percent duty.
    pub deadband_pct: f64,
    /// Shape of the thrust curve outside the dead band:
    /// `|f| / f_max = s^curve_exponent`, with `s` in `[0, 1]` the normalised duty beyond the
    /// dead band. 1 is linear; propeller thrusters are often closer to 1.5-2.
    pub curve_exponent: f64,
}

impl Default for PwmParams {
    fn default() -> Self {
        Self {
            duty_full_reverse_pct: 6.1,
            duty_neutral_pct: 7.45,
            duty_full_forward_pct: 8.8,
            deadband_pct: 0.05,
            curve_exponent: 1.0,
        }
    }
}

impl Validate for PwmParams {
    fn validate(&self) -> Result<(), RangeError> {
        check_range(
            "duty_full_reverse_pct",
            self.duty_full_reverse_pct,
            0.0,
            100.0,
        )?;
        check_range("duty_neutral_pct", self.duty_neutral_pct, 0.0, 100.0)?;
        check_range(
            "duty_full_forward_pct",
            self.duty_full_forward_pct,
            0.0,
            100.0,
        )?;
        if !(self.duty_full_reverse_pct < self.duty_neutral_pct
            && self.duty_neutral_pct < self.duty_full_forward_pct)
        {
            return Err(RangeError::new(
                "duty_neutral_pct",
                self.duty_neutral_pct,
                "duty_full_reverse_pct < duty_neutral_pct < duty_full_forward_pct",
            ));
        }
        check_non_negative("deadband_pct", self.deadband_pct)?;
        let half_span = (self.duty_neutral_pct - self.duty_full_reverse_pct)
            .min(self.duty_full_forward_pct - self.duty_neutral_pct);
        if self.deadband_pct >= half_span {
            return Err(RangeError::new(
                "deadband_pct",
                self.deadband_pct,
                format!("less than the smaller half-span {half_span} %"),
            ));
        }
        check_range("curve_exponent", self.curve_exponent, 0.2, 5.0)
    }
}

/// The geometry of the paper's propulsion model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PropulsionGeometry {
    /// `l_c`: the paper's distance from a leg base `O_0^j` to the body centre in the plane
    /// (0.275 m).
    pub l_c_m: f64,
    /// `l_b`: the paper's in-plane distance from `O_0^j` to the hull joint `O_5^j` (0.362 m).
    pub l_b_m: f64,
    /// `zeta_j`: the thrust direction of hull `j` at zero joints, radians
    /// (`[pi/4, -pi/4, pi/4, -pi/4]`).
    pub zeta_rad: [f64; 4],
}

impl Default for PropulsionGeometry {
    fn default() -> Self {
        Self {
            l_c_m: 0.275,
            l_b_m: 0.362,
            zeta_rad: [FRAC_PI_4, -FRAC_PI_4, FRAC_PI_4, -FRAC_PI_4],
        }
    }
}

impl Validate for PropulsionGeometry {
    fn validate(&self) -> Result<(), RangeError> {
        check_positive("l_c_m", self.l_c_m)?;
        check_positive("l_b_m", self.l_b_m)?;
        for (i, z) in self.zeta_rad.iter().enumerate() {
            check_range(
                &format!("zeta_rad[{i}]"),
                *z,
                -std::f64::consts::PI,
                std::f64::consts::PI,
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        ThrusterParams::default().validate().unwrap();
        PropulsionGeometry::default().validate().unwrap();
        let g = PropulsionGeometry::default();
        assert!((g.l_c_m + g.l_b_m - 0.637).abs() < 1e-12);
    }

    #[test]
    fn deadband_wider_than_span_is_rejected() {
        let mut t = ThrusterParams::default();
        t.pwm.deadband_pct = 2.0;
        assert_eq!(t.validate().unwrap_err().field, "pwm.deadband_pct");
    }
}
