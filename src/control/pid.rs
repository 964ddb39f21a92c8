//! Discrete PID loops for the leg joints and the velocity loops, and the paper's gain tables.
//!
//! [`Pid`] is a textbook parallel PID in continuous-time gains, stepped at a fixed period:
//! `out = kp e + ki integral(e dt) - kd d(measurement)/dt` with
//! - derivative on the measurement, so a setpoint step gives no derivative kick;
//! - optional angle wrapping, so a yaw error is always the short way round;
//! - output limits with anti-windup by conditional integration (the integrator does not grow
//!   while the output is saturated in the direction the error pushes) and an integrator clamp;
//! - the same conditional integration against a limit downstream ([`Pid::fell_short`]: the
//!   thrusters could not produce what the velocity loops asked for).
//!
//! The paper (eq. for `C(t)`, table `tab:pid_gains`) writes its PID per sample,
//! `C = Kp e + Ki sum(e) + Kd (e_t - e_{t-1})`, with `e = measured - desired` and no sample
//! period. [`DiscreteGains::to_continuous`] converts such gains for a known period
//! (`ki = Ki / dt`, `kd = Kd dt`), and [`paper`] holds the table as printed. Our error is
//! `desired - measured`, the usual sign, so a positive gain drives the measurement towards the
//! setpoint.

use crate::config::{check_non_negative, check_positive, RangeError, Validate};
use crate::model::wrap_angle;
use serde::{Deserialize, Serialize};

/// Continuous-time PID gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidGains {
    /// Proportional gain (output units per error unit).
    pub kp: f64,
    /// Integral gain (output units per error unit per second).
    pub ki: f64,
    /// Derivative gain (output units per error unit per 1/s).
    pub kd: f64,
}

/// PID gains in the paper's per-sample form: `C = Kp e + Ki sum(e) + Kd (e_t - e_{t-1})`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscreteGains {
    /// `K_P`.
    pub kp: f64,
    /// `K_I`, multiplying the plain sum of errors.
    pub ki: f64,
    /// `K_D`, multiplying the plain difference of successive errors.
    pub kd: f64,
}

impl DiscreteGains {
    /// The continuous-time gains that give the same output at sample period `dt_s`.
    pub fn to_continuous(&self, dt_s: f64) -> PidGains {
        PidGains {
            kp: self.kp,
            ki: self.ki / dt_s,
            kd: self.kd * dt_s,
        }
    }
}

/// The paper's PID gain table (`tab:pid_gains`), as printed (per-sample form, unitless).
///
/// The leg-joint gains act on joint angles in the actuator regulators' command units; the
/// movement gains (X, Y, psi) act on velocity errors and produce a force in unknown units.
/// They are not meaningful for another plant without retuning: the simulator's velocity loops
/// use their own gains, derived from its mass and damping.
pub mod paper {
    use super::DiscreteGains;

    /// HEE (hip yaw) joint: 20, 1.1, 0.7.
    pub const HEE: DiscreteGains = DiscreteGains {
        kp: 20.0,
        ki: 1.1,
        kd: 0.7,
    };
    /// HFE joint: 50, 0.3, 0.2.
    pub const HFE: DiscreteGains = DiscreteGains {
        kp: 50.0,
        ki: 0.3,
        kd: 0.2,
    };
    /// KFE joint: 250, 0.6, 0.4.
    pub const KFE: DiscreteGains = DiscreteGains {
        kp: 250.0,
        ki: 0.6,
        kd: 0.4,
    };
    /// AEE (hull yaw) joint: 15, 0.8, 0.5.
    pub const AEE: DiscreteGains = DiscreteGains {
        kp: 15.0,
        ki: 0.8,
        kd: 0.5,
    };
    /// Surge velocity loop (X_b): 7015, 12, 8.
    pub const SURGE: DiscreteGains = DiscreteGains {
        kp: 7015.0,
        ki: 12.0,
        kd: 8.0,
    };
    /// Sway velocity loop (Y_b): 8520, 13, 8.
    pub const SWAY: DiscreteGains = DiscreteGains {
        kp: 8520.0,
        ki: 13.0,
        kd: 8.0,
    };
    /// Yaw-rate loop (psi_b): 2095, 8, 5.
    pub const YAW: DiscreteGains = DiscreteGains {
        kp: 2095.0,
        ki: 8.0,
        kd: 5.0,
    };

    /// The named presets, for listing and lookup by name.
    pub const PRESETS: [(&str, DiscreteGains); 7] = [
        ("hee", HEE),
        ("hfe", HFE),
        ("kfe", KFE),
        ("aee", AEE),
        ("surge", SURGE),
        ("sway", SWAY),
        ("yaw", YAW),
    ];

    /// Looks up a preset by its name (`hee`, `hfe`, `kfe`, `aee`, `surge`, `sway`, `yaw`).
    pub fn preset(name: &str) -> Option<DiscreteGains> {
        PRESETS.iter().find(|(n, _)| *n == name).map(|(_, g)| *g)
    }
}

/// Everything that configures one PID loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidConfig {
    /// The gains.
    pub gains: PidGains,
    /// Output saturation `[lo, hi]`; `None` for no limit.
    #[serde(default)]
    pub output_limits: Option<[f64; 2]>,
    /// Largest magnitude of the integral term's contribution `ki * integral`; `None` for no
    /// clamp beyond conditional integration.
    #[serde(default)]
    pub integral_limit: Option<f64>,
    /// Treat setpoint and measurement as angles (radians) and wrap the error into `(-pi, pi]`.
    #[serde(default)]
    pub wrap_angle: bool,
}

impl PidConfig {
    /// A loop with the given gains, no limits and no wrapping.
    pub fn new(gains: PidGains) -> Self {
        Self {
            gains,
            output_limits: None,
            integral_limit: None,
            wrap_angle: false,
        }
    }

    /// The same loop with output limits `[lo, hi]`.
    pub fn with_output_limits(mut self, lo: f64, hi: f64) -> Self {
        self.output_limits = Some([lo, hi]);
        self
    }

    /// The same loop with angle wrapping on.
    pub fn with_angle_wrap(mut self) -> Self {
        self.wrap_angle = true;
        self
    }
}

impl Validate for PidConfig {
    fn validate(&self) -> Result<(), RangeError> {
        check_non_negative("gains.kp", self.gains.kp)?;
        check_non_negative("gains.ki", self.gains.ki)?;
        check_non_negative("gains.kd", self.gains.kd)?;
        if let Some([lo, hi]) = self.output_limits {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(RangeError::new(
                    "output_limits",
                    format!("[{lo}, {hi}]"),
                    "[lo, hi] with lo < hi",
                ));
            }
        }
        if let Some(l) = self.integral_limit {
            check_positive("integral_limit", l)?;
        }
        Ok(())
    }
}

/// One PID loop with its state.
#[derive(Debug, Clone)]
pub struct Pid {
    config: PidConfig,
    /// `ki * integral(e dt)`, kept as the term itself so gain changes do not bump the output.
    integral_term: f64,
    /// What the last update added to the integral term.
    last_integral_step: f64,
    previous_measurement: Option<f64>,
}

impl Pid {
    /// A loop at rest.
    pub fn new(config: PidConfig) -> Self {
        Self {
            config,
            integral_term: 0.0,
            last_integral_step: 0.0,
            previous_measurement: None,
        }
    }

    /// The loop's configuration.
    pub fn config(&self) -> &PidConfig {
        &self.config
    }

    /// The integral term's current contribution to the output.
    pub fn integral_term(&self) -> f64 {
        self.integral_term
    }

    /// Forgets the integral and the previous measurement.
    pub fn reset(&mut self) {
        self.integral_term = 0.0;
        self.last_integral_step = 0.0;
        self.previous_measurement = None;
    }

    /// Anti-windup against a limit downstream of the loop (an actuator or allocator the loop
    /// does not model): the last output could not be produced in full, `unmet` of it was
    /// left (its sign the direction it fell short). The last step's integration is taken back
    /// when it pushed that way, so the integrator does not grow while the output cannot.
    pub fn fell_short(&mut self, unmet: f64) {
        if unmet * self.last_integral_step > 0.0 {
            self.integral_term -= self.last_integral_step;
            self.last_integral_step = 0.0;
        }
    }

    /// One step of period `dt_s` (> 0): returns the (saturated) output.
    ///
    /// A non-positive or non-finite `dt_s` returns the proportional and integral terms without
    /// advancing the state.
    pub fn update(&mut self, setpoint: f64, measurement: f64, dt_s: f64) -> f64 {
        let error = if self.config.wrap_angle {
            wrap_angle(setpoint - measurement)
        } else {
            setpoint - measurement
        };
        let g = self.config.gains;
        if !(dt_s.is_finite() && dt_s > 0.0) {
            self.last_integral_step = 0.0;
            return self.saturate(g.kp * error + self.integral_term);
        }
        let measurement_rate = match self.previous_measurement {
            Some(prev) if self.config.wrap_angle => wrap_angle(measurement - prev) / dt_s,
            Some(prev) => (measurement - prev) / dt_s,
            None => 0.0,
        };
        self.previous_measurement = Some(measurement);

        let unsaturated_without_new_integral =
            g.kp * error + self.integral_term - g.kd * measurement_rate;
        let candidate = self.integral_term + g.ki * error * dt_s;
        // Conditional integration: integrate unless the output is already saturated and the
        // error would push it further into saturation.
        let pushes_further = match self.config.output_limits {
            Some([lo, hi]) => {
                (unsaturated_without_new_integral >= hi && error > 0.0)
                    || (unsaturated_without_new_integral <= lo && error < 0.0)
            }
            None => false,
        };
        let before = self.integral_term;
        if !pushes_further {
            self.integral_term = candidate;
        }
        if let Some(limit) = self.config.integral_limit {
            self.integral_term = self.integral_term.clamp(-limit, limit);
        }
        self.last_integral_step = self.integral_term - before;
        self.saturate(g.kp * error + self.integral_term - g.kd * measurement_rate)
    }

    fn saturate(&self, value: f64) -> f64 {
        match self.config.output_limits {
            Some([lo, hi]) => value.clamp(lo, hi),
            None => value,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// First-order plant `tau y' = -y + u`, stepped exactly (zero-order hold).
    fn plant_step(y: f64, u: f64, tau_s: f64, dt_s: f64) -> f64 {
        let a = (-dt_s / tau_s).exp();
        a * y + (1.0 - a) * u
    }

    #[test]
    fn falling_short_takes_back_only_integration_that_pushed_the_short_way() {
        let mut pid = Pid::new(PidConfig::new(PidGains {
            kp: 1.0,
            ki: 2.0,
            kd: 0.0,
        }));
        pid.update(1.0, 0.0, 0.5);
        assert_eq!(pid.integral_term(), 1.0);
        // Short in the direction the error pushed: this step's integration is undone.
        pid.update(1.0, 0.0, 0.5);
        pid.fell_short(0.3);
        assert_eq!(pid.integral_term(), 1.0);
        // Undone once only, and a shortfall the other way leaves the integral alone.
        pid.fell_short(0.3);
        assert_eq!(pid.integral_term(), 1.0);
        pid.update(1.0, 0.0, 0.5);
        pid.fell_short(-0.3);
        assert_eq!(pid.integral_term(), 2.0);
    }

    #[test]
    fn integral_action_removes_steady_state_error() {
        let dt = 0.01;
        let mut pid = Pid::new(PidConfig::new(PidGains {
            kp: 2.0,
            ki: 1.0,
            kd: 0.0,
        }));
        // A constant disturbance of -0.5 at the plant input: P alone would leave an error of
        // 0.5 / (1 + kp) = 0.1667; PI must remove it.
        let mut y = 0.0;
        for _ in 0..4000 {
            let u = pid.update(1.0, y, dt);
            y = plant_step(y, u - 0.5, 0.5, dt);
        }
        assert!((y - 1.0).abs() < 1e-6, "y = {y}");
        // The integral term then carries exactly the disturbance plus the plant's demand.
        assert!((pid.integral_term() - 1.5).abs() < 1e-5);
    }

    #[test]
    fn proportional_only_leaves_analytic_offset() {
        let dt = 0.01;
        let mut pid = Pid::new(PidConfig::new(PidGains {
            kp: 4.0,
            ki: 0.0,
            kd: 0.0,
        }));
        let mut y = 0.0;
        for _ in 0..3000 {
            let u = pid.update(1.0, y, dt);
            y = plant_step(y, u, 0.3, dt);
        }
        // y = kp / (1 + kp) for a unit-gain plant.
        assert!((y - 0.8).abs() < 1e-9, "y = {y}");
    }

    #[test]
    fn derivative_on_measurement_has_no_setpoint_kick() {
        let mut pid = Pid::new(PidConfig::new(PidGains {
            kp: 0.0,
            ki: 0.0,
            kd: 10.0,
        }));
        assert_eq!(pid.update(0.0, 0.0, 0.1), 0.0);
        // A setpoint step with a still measurement: no output.
        assert_eq!(pid.update(5.0, 0.0, 0.1), 0.0);
        // The measurement moving by 0.2 in 0.1 s: -kd * 2 = -20.
        assert!((pid.update(5.0, 0.2, 0.1) + 20.0).abs() < 1e-12);
    }

    #[test]
    fn angle_wrapping_takes_the_short_way() {
        let mut pid = Pid::new(
            PidConfig::new(PidGains {
                kp: 1.0,
                ki: 0.0,
                kd: 0.0,
            })
            .with_angle_wrap(),
        );
        let out = pid.update(PI - 0.1, -PI + 0.1, 0.01);
        assert!((out + 0.2).abs() < 1e-12, "out = {out}");
        // Crossing the seam between samples is not a derivative spike.
        let mut pid = Pid::new(
            PidConfig::new(PidGains {
                kp: 0.0,
                ki: 0.0,
                kd: 1.0,
            })
            .with_angle_wrap(),
        );
        pid.update(0.0, PI - 0.01, 0.1);
        let out = pid.update(0.0, -PI + 0.01, 0.1);
        assert!((out + 0.2).abs() < 1e-9, "out = {out}");
    }

    #[test]
    fn output_limits_hold_and_anti_windup_limits_overshoot() {
        let gains = PidGains {
            kp: 5.0,
            ki: 5.0,
            kd: 0.0,
        };
        let run = |anti_windup: bool| {
            let mut config = PidConfig::new(gains);
            if anti_windup {
                config = config.with_output_limits(-1.0, 1.0);
            }
            let mut pid = Pid::new(config);
            let mut y = 0.0;
            let mut peak: f64 = 0.0;
            for _ in 0..6000 {
                // The actuator saturates at +-1 whatever the controller thinks.
                let u = pid.update(0.9, y, 0.01).clamp(-1.0, 1.0);
                y = plant_step(y, u, 1.0, 0.01);
                peak = peak.max(y);
                if anti_windup {
                    assert!(u.abs() <= 1.0);
                }
            }
            (peak, y)
        };
        let (peak_aw, final_aw) = run(true);
        let (peak_plain, _) = run(false);
        assert!((final_aw - 0.9).abs() < 1e-4);
        assert!(
            peak_aw < peak_plain - 0.01,
            "anti-windup peak {peak_aw} vs plain {peak_plain}"
        );
        assert!(peak_aw < 0.93, "overshoot with anti-windup: {peak_aw}");
    }

    #[test]
    fn discrete_conversion_reproduces_the_papers_sum_form() {
        // The paper's form with e = desired - measured, evaluated directly, against Pid with
        // converted gains (derivative on error equals derivative on measurement for a fixed
        // setpoint).
        let dt = 0.02;
        let g = paper::KFE;
        let mut pid = Pid::new(PidConfig::new(g.to_continuous(dt)));
        let measurements: Vec<f64> = (0..50).map(|k| (k as f64 * 0.3).sin() * 0.4).collect();
        let setpoint = 0.25;
        let mut sum = 0.0;
        let mut prev_error = None;
        for &m in &measurements {
            let e = setpoint - m;
            sum += e;
            let diff = prev_error.map_or(0.0, |p| e - p);
            prev_error = Some(e);
            let expected = g.kp * e + g.ki * sum + g.kd * diff;
            let got = pid.update(setpoint, m, dt);
            assert!((got - expected).abs() < 1e-9, "{got} vs {expected}");
        }
    }

    #[test]
    fn presets_are_the_printed_table() {
        assert_eq!(paper::preset("hfe"), Some(paper::HFE));
        assert_eq!(paper::preset("sway").map(|g| g.kp), Some(8520.0));
        assert_eq!(paper::preset("nope"), None);
    }

    #[test]
    fn validation_names_the_field() {
        let mut c = PidConfig::new(PidGains {
            kp: -1.0,
            ki: 0.0,
            kd: 0.0,
        });
        assert_eq!(c.validate().unwrap_err().field, "gains.kp");
        c.gains.kp = 1.0;
        c.output_limits = Some([1.0, -1.0]);
        assert_eq!(c.validate().unwrap_err().field, "output_limits");
    }
}
