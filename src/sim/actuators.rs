//! Actuators: the four thrusters and the sixteen leg joints.
//!
//! - [`ThrusterBank`]: each thruster's force follows its command through saturation at the
//!   forward and reverse limits (which may differ) and a first-order lag (spin-up), stepped
//!   exactly: `f += (1 - exp(-dt / tau)) (f_cmd - f)`. The PWM dead band lives in the duty to
//!   thrust map ([`crate::model::PwmParams`]), applied before the bank.
//! - [`JointServos`]: each joint follows a commanded rate, clipped at its actuator's speed limit
//!   (12 rpm hip motors, the 0.012 m/s knee actuator through its lever arm, the 6 rpm hull
//!   motor) and stopped at its joint limits; encoders quantise what is read back.

use crate::model::vehicle::ActuatorParams;
use crate::model::{JointLimits, LegJoints, Posture, ThrusterParams};
use std::f64::consts::PI;

/// The four thrusters' force state.
#[derive(Debug, Clone, PartialEq)]
pub struct ThrusterBank {
    max_forward_n: f64,
    max_reverse_n: f64,
    time_constant_s: f64,
    thrust_n: [f64; 4],
}

impl ThrusterBank {
    /// Thrusters at rest.
    pub fn new(thruster: &ThrusterParams, actuators: &ActuatorParams) -> Self {
        Self {
            max_forward_n: thruster.max_forward_n,
            max_reverse_n: thruster.max_reverse_n,
            time_constant_s: actuators.thruster_time_constant_s,
            thrust_n: [0.0; 4],
        }
    }

    /// Advances by `dt_s` towards the commanded forces (N, positive forward).
    pub fn step(&mut self, command_n: &[f64; 4], dt_s: f64) {
        let blend = if self.time_constant_s > 0.0 {
            1.0 - (-dt_s / self.time_constant_s).exp()
        } else {
            1.0
        };
        for (f, cmd) in self.thrust_n.iter_mut().zip(command_n) {
            let target = if cmd.is_finite() {
                cmd.clamp(-self.max_reverse_n, self.max_forward_n)
            } else {
                0.0
            };
            *f += blend * (target - *f);
        }
    }

    /// The forces produced now, N.
    pub fn thrust_n(&self) -> [f64; 4] {
        self.thrust_n
    }
}

/// A commanded rate for each joint of each leg, rad/s, in [`LegJoints`] order.
pub type JointRates = [LegJoints; 4];

/// The leg joints' positions, rate-limited and bounded.
#[derive(Debug, Clone, PartialEq)]
pub struct JointServos {
    limits: JointLimits,
    rate_limits_radps: [f64; 4],
    encoder_step_rad: f64,
    posture: Posture,
}

fn as_array(q: &LegJoints) -> [f64; 4] {
    [q.hee_rad, q.hfe_rad, q.kfe_rad, q.aee_rad]
}

fn from_array(a: [f64; 4]) -> LegJoints {
    LegJoints::new(a[0], a[1], a[2], a[3])
}

impl JointServos {
    /// Servos holding `initial` (clamped into the limits).
    pub fn new(limits: &JointLimits, actuators: &ActuatorParams, initial: &Posture) -> Self {
        let mut servos = Self {
            limits: limits.clone(),
            rate_limits_radps: actuators.joint_rate_limits_radps(),
            encoder_step_rad: 2.0 * PI / actuators.encoder_counts_per_rev as f64,
            posture: *initial,
        };
        for leg in 0..4 {
            servos.posture.legs[leg] = servos.clamp(&initial.legs[leg]);
        }
        servos
    }

    fn ranges(&self) -> [[f64; 2]; 4] {
        [
            self.limits.hee_rad,
            self.limits.hfe_rad,
            self.limits.kfe_rad,
            self.limits.aee_rad,
        ]
    }

    fn clamp(&self, q: &LegJoints) -> LegJoints {
        let r = self.ranges();
        let a = as_array(q);
        from_array(std::array::from_fn(|i| a[i].clamp(r[i][0], r[i][1])))
    }

    /// Advances by `dt_s` with the commanded joint rates.
    pub fn step(&mut self, rates: &JointRates, dt_s: f64) {
        for (leg, rate) in self.posture.legs.iter_mut().zip(rates) {
            let q = as_array(leg);
            let w = as_array(rate);
            let next: [f64; 4] = std::array::from_fn(|i| {
                let lim = self.rate_limits_radps[i];
                let w = if w[i].is_finite() {
                    w[i].clamp(-lim, lim)
                } else {
                    0.0
                };
                q[i] + w * dt_s
            });
            *leg = from_array(next);
        }
        for leg in 0..4 {
            self.posture.legs[leg] = self.clamp(&self.posture.legs[leg]);
        }
    }

    /// The true joint positions.
    pub fn posture(&self) -> &Posture {
        &self.posture
    }

    /// What the encoders read: each angle rounded to the encoder's resolution.
    pub fn encoders(&self) -> Posture {
        let step = self.encoder_step_rad;
        let mut p = self.posture;
        for leg in &mut p.legs {
            *leg = from_array(as_array(leg).map(|a| (a / step).round() * step));
        }
        p
    }

    /// The rate limits `[HEE, HFE, KFE, AEE]`, rad/s.
    pub fn rate_limits_radps(&self) -> [f64; 4] {
        self.rate_limits_radps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::VehicleParams;

    #[test]
    fn thrust_lags_and_saturates() {
        let v = VehicleParams::default();
        let mut bank = ThrusterBank::new(&v.thruster, &v.actuators);
        let tau = v.actuators.thruster_time_constant_s;
        let dt = 0.005;
        let steps = (tau / dt).round() as usize;
        for _ in 0..steps {
            bank.step(&[5.0, -5.0, 50.0, f64::NAN], dt);
        }
        let f = bank.thrust_n();
        // One time constant: 1 - 1/e of the way.
        let frac = 1.0 - (-1.0f64).exp();
        assert!((f[0] - 5.0 * frac).abs() < 1e-9 && (f[1] + 5.0 * frac).abs() < 1e-9);
        assert!(
            (f[2] - 10.0 * frac).abs() < 1e-9,
            "saturated at the forward limit"
        );
        assert_eq!(f[3], 0.0, "a non-finite command is no thrust");
    }

    #[test]
    fn reverse_limit_can_differ_from_forward() {
        let mut v = VehicleParams::default();
        v.thruster.max_reverse_n = 6.0;
        v.actuators.thruster_time_constant_s = 0.0;
        let mut bank = ThrusterBank::new(&v.thruster, &v.actuators);
        bank.step(&[10.0, -10.0, 0.0, 0.0], 0.01);
        assert_eq!(bank.thrust_n()[..2], [10.0, -6.0]);
    }

    #[test]
    fn joints_respect_rate_and_position_limits() {
        let v = VehicleParams::default();
        let mut s = JointServos::new(&v.joint_limits, &v.actuators, &Posture::fully_actuated());
        let fast = LegJoints::new(100.0, 100.0, -100.0, 100.0);
        let dt = 0.01;
        for _ in 0..50 {
            s.step(&[fast; 4], dt);
        }
        let q = s.posture().legs[0];
        // 0.5 s at 12 rpm = 0.628 rad for HEE and HFE; the hull motor at 6 rpm: 0.314 rad;
        // the knee at 0.012 / 0.05 = 0.24 rad/s: 0.12 rad.
        assert!((q.hee_rad - 0.2 * PI).abs() < 1e-9);
        assert!((q.hfe_rad - 0.2 * PI).abs() < 1e-9);
        assert!((q.kfe_rad + 0.12).abs() < 1e-9);
        assert!((q.aee_rad - 0.1 * PI).abs() < 1e-9);
        for _ in 0..1000 {
            s.step(&[fast; 4], dt);
        }
        let q = s.posture().legs[3];
        assert_eq!(q.hee_rad, v.joint_limits.hee_rad[1]);
        assert_eq!(q.hfe_rad, v.joint_limits.hfe_rad[1]);
        assert_eq!(q.kfe_rad, v.joint_limits.kfe_rad[0]);
    }

    #[test]
    fn encoders_quantise_to_half_a_count() {
        let v = VehicleParams::default();
        let mut start = Posture::fully_actuated();
        start.legs[1] = LegJoints::new(0.123456, 0.5, -0.3, -0.7);
        let s = JointServos::new(&v.joint_limits, &v.actuators, &start);
        let step = 2.0 * PI / 4096.0;
        let read = s.encoders().legs[1];
        for (r, t) in as_array(&read).iter().zip(as_array(&start.legs[1])) {
            assert!((r - t).abs() <= step / 2.0 + 1e-15);
            assert!(((r / step) - (r / step).round()).abs() < 1e-9);
        }
    }
}
