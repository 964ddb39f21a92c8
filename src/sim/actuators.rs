//! Actuators: the four thrusters and the sixteen leg joints.
//!
//! - [`ThrusterBank`]: each thruster's force follows its command through saturation at the
//!   forward and reverse limits (which may differ) and a first-order lag (spin-up), stepped
//!   exactly: `f += (1 - exp(-dt / tau)) (f_cmd - f)`. The PWM dead band lives in the duty to
//!   thrust map ([`crate::model::PwmParams`]), applied before the bank.
//!   With a [`Realism`] (the calibrated profile) the bank also gives less thrust astern than
//!   ahead and multiplies each thruster's force by `1 + n(t)`, `n` a seeded first-order
//!   Gauss-Markov process.
//! - [`JointServos`]: each joint follows a commanded rate, clipped at its actuator's speed limit
//!   (12 rpm hip motors, the 0.012 m/s knee actuator through its lever arm, the 6 rpm hull
//!   motor) and stopped at its joint limits; encoders quantise what is read back. With
//!   backlash, the encoders read the motor side and the link follows the motor only once the
//!   play is taken up (a dead zone of the backlash's width).

use crate::model::vehicle::ActuatorParams;
use crate::model::{JointLimits, LegJoints, Posture, ThrusterParams};
use crate::sim::environment::GaussMarkov;
use crate::sim::realism::Realism;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// The four thrusters' force state.
#[derive(Debug, Clone, PartialEq)]
pub struct ThrusterBank {
    max_forward_n: f64,
    max_reverse_n: f64,
    time_constant_s: f64,
    /// Force astern per unit of the commanded reverse force.
    reverse_efficiency: f64,
    /// The thrust noise, when there is any.
    noise: Option<ThrustNoise>,
    thrust_n: [f64; 4],
}

/// Each thruster's multiplicative noise: a first-order Gauss-Markov process per thruster,
/// stepped exactly.
#[derive(Debug, Clone, PartialEq)]
struct ThrustNoise {
    process: GaussMarkov,
    state: [f64; 4],
    rng: ChaCha8Rng,
}

impl ThrustNoise {
    fn step(&mut self, dt_s: f64) {
        for n in &mut self.state {
            *n = self.process.step(*n, dt_s, &mut self.rng);
        }
    }
}

impl ThrusterBank {
    /// Thrusters at rest.
    pub fn new(thruster: &ThrusterParams, actuators: &ActuatorParams) -> Self {
        Self {
            max_forward_n: thruster.max_forward_n,
            max_reverse_n: thruster.max_reverse_n,
            time_constant_s: actuators.thruster_time_constant_s,
            reverse_efficiency: 1.0,
            noise: None,
            thrust_n: [0.0; 4],
        }
    }

    /// These thrusters with `realism`'s reverse efficiency and thrust noise, the noise seeded
    /// by `seed`.
    pub fn with_realism(mut self, realism: &Realism, seed: u64) -> Self {
        self.reverse_efficiency = realism.thruster_reverse_efficiency;
        self.noise = (realism.thrust_noise_fraction > 0.0).then(|| ThrustNoise {
            process: GaussMarkov::new(realism.thrust_noise_fraction, realism.thrust_noise_tau_s),
            state: [0.0; 4],
            rng: ChaCha8Rng::seed_from_u64(seed),
        });
        self
    }

    /// Advances by `dt_s` towards the commanded forces (N, positive forward).
    pub fn step(&mut self, command_n: &[f64; 4], dt_s: f64) {
        let blend = if self.time_constant_s > 0.0 {
            1.0 - (-dt_s / self.time_constant_s).exp()
        } else {
            1.0
        };
        if let Some(noise) = &mut self.noise {
            noise.step(dt_s);
        }
        for (j, (f, cmd)) in self.thrust_n.iter_mut().zip(command_n).enumerate() {
            let mut target = if cmd.is_finite() {
                cmd.clamp(-self.max_reverse_n, self.max_forward_n)
            } else {
                0.0
            };
            if target < 0.0 {
                target *= self.reverse_efficiency;
            }
            if let Some(noise) = &self.noise {
                target *= 1.0 + noise.state[j];
            }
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
    /// Where the motors are (what the encoders read).
    motors: Posture,
    /// Where the links are: within half the backlash of the motors.
    posture: Posture,
    backlash_rad: f64,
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
            motors: *initial,
            posture: *initial,
            backlash_rad: 0.0,
        };
        for leg in 0..4 {
            servos.posture.legs[leg] = servos.clamp(&initial.legs[leg]);
        }
        servos.motors = servos.posture;
        servos
    }

    /// These servos with `backlash_rad` of play in every joint (links start centred in it).
    pub fn with_backlash(mut self, backlash_rad: f64) -> Self {
        self.backlash_rad = backlash_rad.max(0.0);
        self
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

    /// Advances by `dt_s` with the commanded joint rates: the motors move, and each link
    /// follows its motor once the motor has taken up the play.
    pub fn step(&mut self, rates: &JointRates, dt_s: f64) {
        for (leg, rate) in self.motors.legs.iter_mut().zip(rates) {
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
        let half = 0.5 * self.backlash_rad;
        for leg in 0..4 {
            self.motors.legs[leg] = self.clamp(&self.motors.legs[leg]);
            let m = as_array(&self.motors.legs[leg]);
            let q = as_array(&self.posture.legs[leg]);
            let linked = std::array::from_fn(|i| q[i].clamp(m[i] - half, m[i] + half));
            self.posture.legs[leg] = self.clamp(&from_array(linked));
        }
    }

    /// The true joint positions (of the links).
    pub fn posture(&self) -> &Posture {
        &self.posture
    }

    /// What the encoders read: each motor's angle rounded to the encoder's resolution.
    pub fn encoders(&self) -> Posture {
        let step = self.encoder_step_rad;
        let mut p = self.motors;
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

    #[test]
    fn astern_thrust_is_the_reverse_efficiency_of_the_command() {
        let mut v = VehicleParams::default();
        v.actuators.thruster_time_constant_s = 0.0;
        let realism = Realism {
            thruster_reverse_efficiency: 0.77,
            ..Realism::ideal()
        };
        let mut bank = ThrusterBank::new(&v.thruster, &v.actuators).with_realism(&realism, 1);
        bank.step(&[10.0, -10.0, -4.0, 0.0], 0.01);
        let f = bank.thrust_n();
        assert_eq!(f[0], 10.0);
        assert!(
            (f[1] + 7.7).abs() < 1e-12 && (f[2] + 3.08).abs() < 1e-12,
            "{f:?}"
        );
        assert_eq!(f[3], 0.0);
    }

    /// The thrust noise has the asked standard deviation and correlation: over 200 s at
    /// 200 Hz (about 400 correlation times) the sample SD is within 15 % of 5 % of the thrust,
    /// the mean within 4 SDs of the mean's sampling error, and the lag-tau autocorrelation
    /// within 0.15 of 1/e.
    #[test]
    fn thrust_noise_has_its_sigma_and_correlation_time() {
        let mut v = VehicleParams::default();
        v.actuators.thruster_time_constant_s = 0.0;
        let realism = Realism {
            thrust_noise_fraction: 0.05,
            thrust_noise_tau_s: 0.5,
            ..Realism::ideal()
        };
        let mut bank = ThrusterBank::new(&v.thruster, &v.actuators).with_realism(&realism, 7);
        let dt = 0.005;
        let n = 40_000;
        let x: Vec<f64> = (0..n)
            .map(|_| {
                bank.step(&[5.0; 4], dt);
                bank.thrust_n()[0] / 5.0 - 1.0
            })
            .collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n as f64;
        let sd = var.sqrt();
        assert!((sd - 0.05).abs() < 0.15 * 0.05, "sd {sd}");
        // About 200 s / (2 tau) = 200 independent samples.
        assert!(mean.abs() < 4.0 * 0.05 / 200f64.sqrt(), "mean {mean}");
        let lag = (0.5 / dt) as usize;
        let acf = x[..n - lag]
            .iter()
            .zip(&x[lag..])
            .map(|(a, b)| (a - mean) * (b - mean))
            .sum::<f64>()
            / ((n - lag) as f64 * var);
        assert!((acf - (-1.0f64).exp()).abs() < 0.15, "acf {acf}");
        // Another seed, another noise; the ideal bank has none.
        let mut other = ThrusterBank::new(&v.thruster, &v.actuators).with_realism(&realism, 8);
        other.step(&[5.0; 4], dt);
        let mut first = ThrusterBank::new(&v.thruster, &v.actuators).with_realism(&realism, 7);
        first.step(&[5.0; 4], dt);
        assert_ne!(first.thrust_n(), other.thrust_n());
        let mut ideal = ThrusterBank::new(&v.thruster, &v.actuators);
        ideal.step(&[5.0; 4], dt);
        assert_eq!(ideal.thrust_n(), [5.0; 4]);
    }

    /// With 0.01 rad of play, a motor reversing by less than the play leaves the link where
    /// it was; the encoders read the motor; once the play is taken up the link follows the
    /// motor half the play behind.
    #[test]
    fn backlash_leaves_the_link_until_the_motor_takes_up_the_play() {
        let v = VehicleParams::default();
        let mut start = Posture::fully_actuated();
        start.legs[0].hfe_rad = 0.3;
        let mut s = JointServos::new(&v.joint_limits, &v.actuators, &start).with_backlash(0.01);
        let rate = |w: f64| {
            let mut r = [LegJoints::default(); 4];
            r[0].hfe_rad = w;
            r
        };
        // Forward 0.05 rad: the link trails the motor by half the play.
        for _ in 0..50 {
            s.step(&rate(0.1), 0.01);
        }
        let (motor, link) = (s.encoders().legs[0].hfe_rad, s.posture().legs[0].hfe_rad);
        let step = 2.0 * PI / 4096.0;
        assert!((motor - 0.35).abs() <= step, "{motor}");
        assert!((link - (0.35 - 0.005)).abs() < 1e-9, "{link}");
        // Back by 0.008 rad (less than the play): the link stays.
        for _ in 0..8 {
            s.step(&rate(-0.1), 0.01);
        }
        assert!((s.posture().legs[0].hfe_rad - link).abs() < 1e-12);
        assert!((s.encoders().legs[0].hfe_rad - 0.342).abs() <= step);
        // Further back: it follows, half the play ahead of the motor.
        for _ in 0..20 {
            s.step(&rate(-0.1), 0.01);
        }
        assert!((s.posture().legs[0].hfe_rad - (0.322 + 0.005)).abs() < 1e-9);
        // Without play the link is the motor.
        let mut tight = JointServos::new(&v.joint_limits, &v.actuators, &start);
        tight.step(&rate(0.1), 0.01);
        assert!((tight.posture().legs[0].hfe_rad - 0.301).abs() < 1e-12);
    }
}
