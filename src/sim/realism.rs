//! How far the simulated boat departs from the ideal one: the sensing and actuation
//! imperfections of real hardware, and a plant whose hydrodynamics differ from the model the
//! controllers are tuned to.
//!
//! A mission's `sim:` section picks a profile and may override any of its numbers:
//!
//! ```yaml
//! sim:
//!   profile: calibrated      # or ideal
//!   camera_latency_s: 0.15   # any field of Realism
//! ```
//!
//! - `ideal`: none of it. Sensors deliver at once, thrusters give what the vehicle file says,
//!   joints have no play, and the plant's hydrodynamics are the controller's. For debugging
//!   controllers, and what every simulator-only test uses.
//! - `calibrated` (the default of a mission file): the values of [`Realism::calibrated`], each
//!   within its documented range (SIM_VALIDATION.md gives each value, range and source).
//!
//! Where each effect acts:
//! - camera and pose-fix latency: the sensor wrapper holds each message back, stamps unchanged
//!   ([`crate::plant::faults::FaultyPlant::with_latency`]);
//! - frame drops and the exposure's smear: [`crate::sim::camera`] and the plant's camera
//!   schedule;
//! - thruster dead band, reverse efficiency, thrust noise and PWM resolution:
//!   [`crate::sim::actuators::ThrusterBank`] and the plant's duty-to-thrust step;
//! - joint backlash: [`crate::sim::actuators::JointServos`] (the encoders read the motor side);
//! - the unmodelled disturbance: [`Disturbance`], added to the plant's forces each physics
//!   step;
//! - hydrodynamic uncertainty: the plant's coefficients, drawn once per run from its seed
//!   ([`Realism::perturbed_hydro`]), around a yaw damping recalibrated to the plant's weaker
//!   astern thrust ([`Realism::plant_hydro`]).

use crate::config::{check_range, RangeError, Validate};
use crate::model::hydro::HydroParams;
use crate::sim::environment::GaussMarkov;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// A named set of [`Realism`] values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SimProfile {
    /// No imperfections ([`Realism::ideal`]).
    Ideal,
    /// The calibrated twin ([`Realism::calibrated`]).
    #[default]
    Calibrated,
}

/// Declares [`Realism`], the `sim:` section that overrides its fields, and the merge of the
/// two from one list, so that a field cannot be added to one and forgotten in the other.
macro_rules! realism_fields {
    ($( $(#[$doc:meta])* $name:ident : [$lo:expr, $hi:expr] ),* $(,)?) => {
        /// The imperfections the simulator applies (module docs). Every field is SI, and zero
        /// (or one, for the efficiency) means the ideal behaviour.
        #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct Realism {
            $( $(#[$doc])* pub $name: f64, )*
        }

        /// A mission file's `sim:` section: a profile, and overrides of any of its values
        /// (any field of [`Realism`]).
        #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct SimSection {
            /// The profile (calibrated unless given).
            #[serde(default)]
            pub profile: SimProfile,
            $(
                #[doc = concat!("Overrides [`Realism::", stringify!($name), "`].")]
                #[serde(default, skip_serializing_if = "Option::is_none")]
                pub $name: Option<f64>,
            )*
        }

        impl SimSection {
            /// The values this section asks for: its profile's, with its overrides.
            pub fn realism(&self) -> Realism {
                let mut r = Realism::of_profile(self.profile);
                $( if let Some(v) = self.$name { r.$name = v; } )*
                r
            }
        }

        impl Validate for Realism {
            fn validate(&self) -> Result<(), RangeError> {
                $( check_range(stringify!($name), self.$name, $lo, $hi)?; )*
                Ok(())
            }
        }
    };
}

realism_fields! {
    /// Time from a camera exposure to its frame (or its tag corners) reaching the engine, s:
    /// readout, transfer and detection. Range 0-0.5.
    camera_latency_s: [0.0, 0.5],
    /// Probability that a camera frame is lost (bus overrun, detector too slow), 0-0.5.
    camera_frame_drop_probability: [0.0, 0.5],
    /// Exposure time, s: tag corners seen by a moving camera are smeared over the distance
    /// they move in it (model perception; rendered frames are drawn sharp). Range 0-0.05.
    camera_exposure_s: [0.0, 0.05],
    /// Time from a pose fix's measurement to the engine, s. Range 0-0.5.
    pose_fix_latency_s: [0.0, 0.5],
    /// Dead band of the plant's speed controllers beyond the one the vehicle file (and so the
    /// controller's duty map) knows, in percent duty on each side of neutral. Range 0-0.5.
    thruster_extra_deadband_pct: [0.0, 0.5],
    /// Reverse thrust as a fraction of what the duty map promises (propellers and nozzles
    /// shaped for forward thrust give less astern). Range 0.5-1.
    thruster_reverse_efficiency: [0.5, 1.0],
    /// Standard deviation of each thruster's multiplicative thrust noise (a first-order
    /// Gauss-Markov process), as a fraction of its thrust. Range 0-0.3.
    thrust_noise_fraction: [0.0, 0.3],
    /// Correlation time of the thrust noise, s. Range 0.01-10.
    thrust_noise_tau_s: [0.01, 10.0],
    /// Resolution of the duty cycle the speed controllers receive, percent (a 12-bit PWM
    /// generator at 50 Hz gives 100 / 4096 = 0.0244 %); 0 is continuous. Range 0-0.5.
    pwm_duty_step_pct: [0.0, 0.5],
    /// Play of every leg joint between its motor (where the encoder sits) and the link, rad.
    /// Range 0-0.05.
    joint_backlash_rad: [0.0, 0.05],
    /// Half-width of the uniform relative error of each of the plant's added-mass, inertia and
    /// damping coefficients against the vehicle file's, drawn once per run. Range 0-0.5.
    hydro_uncertainty_fraction: [0.0, 0.5],
    /// Standard deviation of the unmodelled force on the hull per horizontal axis (inertial
    /// frame), N: the water's circulation and the boat's own waves reflected by the pool
    /// walls, which the wave and current models do not carry. A first-order Gauss-Markov
    /// process per axis. Range 0-10.
    disturbance_force_n: [0.0, 10.0],
    /// Standard deviation of the unmodelled yaw moment, N m (the same process). Range 0-5.
    disturbance_moment_nm: [0.0, 5.0],
    /// Correlation time of the unmodelled force and moment, s. Range 0.1-60.
    disturbance_tau_s: [0.1, 60.0],
}

impl Realism {
    /// No imperfections.
    pub fn ideal() -> Self {
        Self {
            camera_latency_s: 0.0,
            camera_frame_drop_probability: 0.0,
            camera_exposure_s: 0.0,
            pose_fix_latency_s: 0.0,
            thruster_extra_deadband_pct: 0.0,
            thruster_reverse_efficiency: 1.0,
            thrust_noise_fraction: 0.0,
            thrust_noise_tau_s: 1.0,
            pwm_duty_step_pct: 0.0,
            joint_backlash_rad: 0.0,
            hydro_uncertainty_fraction: 0.0,
            disturbance_force_n: 0.0,
            disturbance_moment_nm: 0.0,
            disturbance_tau_s: 1.0,
        }
    }

    /// The calibrated twin's values (SIM_VALIDATION.md: each value, its range and source).
    pub fn calibrated() -> Self {
        Self {
            camera_latency_s: 0.06,
            camera_frame_drop_probability: 0.02,
            camera_exposure_s: 0.01,
            pose_fix_latency_s: 0.02,
            thruster_extra_deadband_pct: 0.075,
            thruster_reverse_efficiency: 0.77,
            thrust_noise_fraction: 0.05,
            thrust_noise_tau_s: 0.5,
            pwm_duty_step_pct: 100.0 / 4096.0,
            joint_backlash_rad: 0.5f64.to_radians(),
            hydro_uncertainty_fraction: 0.2,
            // The camera latency above and these three: fitted to the paper's tracking and
            // visual steps (scripts/calibrate, SIM_VALIDATION.md).
            disturbance_force_n: 1.0,
            disturbance_moment_nm: 0.1,
            disturbance_tau_s: 3.0,
        }
    }

    /// The values of `profile`.
    pub fn of_profile(profile: SimProfile) -> Self {
        match profile {
            SimProfile::Ideal => Self::ideal(),
            SimProfile::Calibrated => Self::calibrated(),
        }
    }

    /// The plant's hydrodynamics: the vehicle file's, with the yaw damping recalibrated to the
    /// plant's own thrusters, then perturbed ([`Realism::perturbed_hydro`]).
    ///
    /// The paper's pi/3 rad/s was measured on the real boat, whose thrusters give less astern
    /// than ahead. A pure yaw moment with the hulls fore-aft needs as much thrust astern as
    /// ahead, so the plant's largest one is `thruster_reverse_efficiency` times the one the
    /// vehicle file's damping was calibrated to: the plant's yaw damping is scaled by the same
    /// factor, which keeps the paper's top yaw rate. Surge at top speed uses only thrust ahead
    /// and keeps its damping.
    pub fn plant_hydro(&self, nominal: &HydroParams, rng: &mut ChaCha8Rng) -> HydroParams {
        let e = self.thruster_reverse_efficiency;
        let recalibrated = HydroParams {
            damping_yaw_lin: nominal.damping_yaw_lin * e,
            damping_yaw_quad: nominal.damping_yaw_quad * e,
            ..nominal.clone()
        };
        self.perturbed_hydro(&recalibrated, rng)
    }

    /// The plant's hydrodynamics: each added mass, the yaw inertia and each damping
    /// coefficient of `nominal` scaled by its own factor drawn uniformly from
    /// `1 +- hydro_uncertainty_fraction`. Windage and areas are kept (the wind model has its
    /// own uncertainty in the campaigns' draws).
    pub fn perturbed_hydro(&self, nominal: &HydroParams, rng: &mut ChaCha8Rng) -> HydroParams {
        let f = self.hydro_uncertainty_fraction;
        let mut draw = |v: f64| {
            if f > 0.0 {
                v * (1.0 + rng.gen_range(-f..=f))
            } else {
                v
            }
        };
        HydroParams {
            yaw_inertia_kgm2: draw(nominal.yaw_inertia_kgm2),
            added_mass_surge_kg: draw(nominal.added_mass_surge_kg),
            added_mass_sway_kg: draw(nominal.added_mass_sway_kg),
            added_inertia_yaw_kgm2: draw(nominal.added_inertia_yaw_kgm2),
            damping_surge_lin: draw(nominal.damping_surge_lin),
            damping_surge_quad: draw(nominal.damping_surge_quad),
            damping_sway_lin: draw(nominal.damping_sway_lin),
            damping_sway_quad: draw(nominal.damping_sway_quad),
            damping_yaw_lin: draw(nominal.damping_yaw_lin),
            damping_yaw_quad: draw(nominal.damping_yaw_quad),
            ..nominal.clone()
        }
    }
}

/// The unmodelled force and yaw moment on the hull ([`Realism::disturbance_force_n`]): a
/// first-order Gauss-Markov process per component, stepped exactly, started from a draw of its
/// stationary distribution, on its own random stream.
#[derive(Debug, Clone)]
pub struct Disturbance {
    force: GaussMarkov,
    moment: GaussMarkov,
    /// `[X, Y]` inertial, N, and `N`, N m.
    value: Vector3<f64>,
    rng: ChaCha8Rng,
}

impl Disturbance {
    /// The disturbance `realism` asks for, seeded by `seed`; `None` when it asks for none.
    pub fn new(realism: &Realism, seed: u64) -> Option<Self> {
        let (f, m, tau) = (
            realism.disturbance_force_n,
            realism.disturbance_moment_nm,
            realism.disturbance_tau_s,
        );
        if f <= 0.0 && m <= 0.0 {
            return None;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
        let value = Vector3::new(normal() * f, normal() * f, normal() * m);
        Some(Self {
            force: GaussMarkov::new(f, tau),
            moment: GaussMarkov::new(m, tau),
            value,
            rng,
        })
    }

    /// Advances the process by `dt_s`.
    pub fn advance(&mut self, dt_s: f64) {
        let v = self.value;
        self.value = Vector3::new(
            self.force.step(v.x, dt_s, &mut self.rng),
            self.force.step(v.y, dt_s, &mut self.rng),
            self.moment.step(v.z, dt_s, &mut self.rng),
        );
    }

    /// The wrench in the body frame of a vehicle heading `yaw_rad`: `[X, Y, N]`.
    pub fn wrench_body(&self, yaw_rad: f64) -> Vector3<f64> {
        let (s, c) = yaw_rad.sin_cos();
        let v = self.value;
        Vector3::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z)
    }
}

impl Default for Realism {
    /// [`Realism::ideal`]: the simulator on its own has no imperfections; a mission file's
    /// `sim:` section defaults to the calibrated profile ([`SimSection`]).
    fn default() -> Self {
        Self::ideal()
    }
}

impl Validate for SimSection {
    fn validate(&self) -> Result<(), RangeError> {
        self.realism().validate().map_err(|e| e.within("sim"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_are_valid_and_overrides_replace_only_their_field() {
        Realism::ideal().validate().unwrap();
        Realism::calibrated().validate().unwrap();
        let section: SimSection =
            serde_yaml::from_str("profile: ideal\ncamera_latency_s: 0.2\n").unwrap();
        let r = section.realism();
        assert_eq!(r.camera_latency_s, 0.2);
        assert_eq!(
            Realism {
                camera_latency_s: 0.0,
                ..r
            },
            Realism::ideal()
        );
        let default: SimSection = serde_yaml::from_str("{}").unwrap();
        assert_eq!(default.realism(), Realism::calibrated());
    }

    #[test]
    fn an_unknown_field_or_a_value_out_of_range_is_refused_by_name() {
        let err = serde_yaml::from_str::<SimSection>("camera_latncy_s: 0.1\n").unwrap_err();
        assert!(err.to_string().contains("camera_latncy_s"), "{err}");
        let section: SimSection = serde_yaml::from_str("camera_latency_s: 2.0\n").unwrap();
        let err = section.validate().unwrap_err().to_string();
        assert!(err.contains("sim.camera_latency_s"), "{err}");
        let section: SimSection =
            serde_yaml::from_str("thruster_reverse_efficiency: 0.0\n").unwrap();
        assert!(section.validate().is_err());
    }

    /// The disturbance is the Gauss-Markov process it claims: over 20,000 correlation times
    /// each component's standard deviation is its sigma and its autocorrelation one
    /// correlation time apart is 1/e, within the sampling error (about 1 % and 0.01).
    #[test]
    fn the_disturbance_has_its_sigma_and_correlation_time() {
        let r = Realism {
            disturbance_force_n: 2.0,
            disturbance_moment_nm: 0.5,
            disturbance_tau_s: 0.5,
            ..Realism::ideal()
        };
        assert!(Disturbance::new(&Realism::ideal(), 1).is_none());
        let mut d = Disturbance::new(&r, 7).unwrap();
        let dt = 0.05;
        let lag = 10; // one correlation time
        let n = 200_000;
        let mut xs = Vec::with_capacity(n);
        for _ in 0..n {
            d.advance(dt);
            xs.push(d.wrench_body(0.0));
        }
        for (axis, sigma) in [(0, 2.0), (1, 2.0), (2, 0.5)] {
            let v: Vec<f64> = xs.iter().map(|w| w[axis]).collect();
            let var = v.iter().map(|x| x * x).sum::<f64>() / n as f64;
            assert!(
                (var.sqrt() / sigma - 1.0).abs() < 0.03,
                "axis {axis}: {}",
                var.sqrt()
            );
            let cov = v.iter().zip(&v[lag..]).map(|(a, b)| a * b).sum::<f64>() / (n - lag) as f64;
            let rho = cov / var;
            assert!(
                (rho - (-1.0f64).exp()).abs() < 0.03,
                "axis {axis}: rho {rho}"
            );
        }
        // The force is inertial: seen from a boat heading north it is turned by -90 deg.
        let w0 = d.wrench_body(0.0);
        let w90 = d.wrench_body(std::f64::consts::FRAC_PI_2);
        assert!((w90.x - w0.y).abs() < 1e-12 && (w90.y + w0.x).abs() < 1e-12);
        assert_eq!(w90.z, w0.z);
    }

    #[test]
    fn perturbed_hydro_stays_within_its_band_and_follows_the_seed() {
        let nominal = HydroParams::default();
        let r = Realism::calibrated();
        let f = r.hydro_uncertainty_fraction;
        let draw = |seed| r.perturbed_hydro(&nominal, &mut ChaCha8Rng::seed_from_u64(seed));
        let a = draw(1);
        assert_eq!(a, draw(1));
        assert_ne!(a, draw(2));
        for (p, n) in [
            (a.damping_surge_lin, nominal.damping_surge_lin),
            (a.damping_yaw_quad, nominal.damping_yaw_quad),
            (a.yaw_inertia_kgm2, nominal.yaw_inertia_kgm2),
            (a.added_mass_sway_kg, nominal.added_mass_sway_kg),
        ] {
            assert!((p / n - 1.0).abs() <= f + 1e-12, "{p} vs {n}");
            assert_ne!(p, n);
        }
        assert_eq!(a.wind_cx, nominal.wind_cx);
        let ideal = Realism::ideal().perturbed_hydro(&nominal, &mut ChaCha8Rng::seed_from_u64(1));
        assert_eq!(ideal, nominal);
    }
}
