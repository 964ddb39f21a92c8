//! The low-level loops under the MPC: body-velocity PID with damping feed-forward, giving the
//! wrench to allocate, and a pose filter that turns pose fixes into the pose and body velocity
//! the controllers use.
//!
//! ## Velocity loop gains
//! The paper's movement gains (X 7015/12/8, Y 8520/13/8, psi 2095/8/5) are unitless and belong
//! to its regulator's command scale, so they cannot drive the simulated plant. We tune from the
//! plant instead: for each axis, with `M` the rigid-body plus added inertia and `d` the linear
//! damping of [`crate::model::HydroParams`], the wrench is
//! `tau = D(v_cmd) v_cmd + M / tau_cl (v_cmd - v) + M / (tau_cl T_i) integral(v_cmd - v)`:
//! the feed-forward cancels the damping at the commanded speed and the PI part places the
//! closed-loop velocity time constant at `tau_cl` (0.3 s by default, three times faster than
//! the MPC's 0.1 s sampling can ask for changes, and slow enough for the 0.15 s thruster lag),
//! with integral time `T_i` = 2 s to remove the residual from unmodelled disturbances.

use crate::control::pid::{Pid, PidConfig, PidGains};
use crate::model::{wrap_angle, HydroParams, Pose2, Twist2};
use nalgebra::Vector3;

/// An unmet wrench component below this (N, or N m for yaw) is the allocation's rounding, not
/// a limit: a met wrench leaves some 1e-15 of it.
const UNMET_TOLERANCE: f64 = 1e-6;

/// The three velocity loops.
#[derive(Debug, Clone)]
pub struct VelocityController {
    hydro: HydroParams,
    loops: [Pid; 3],
}

impl VelocityController {
    /// Loops for a vehicle of `mass_kg` with `hydro`, closed-loop time constant
    /// `time_constant_s` and integral time `integral_time_s`.
    pub fn new(
        hydro: &HydroParams,
        mass_kg: f64,
        time_constant_s: f64,
        integral_time_s: f64,
    ) -> Self {
        let inertia = [
            mass_kg + hydro.added_mass_surge_kg,
            mass_kg + hydro.added_mass_sway_kg,
            hydro.yaw_inertia_kgm2 + hydro.added_inertia_yaw_kgm2,
        ];
        let loops = inertia.map(|m| {
            let kp = m / time_constant_s;
            Pid::new(PidConfig::new(PidGains {
                kp,
                ki: kp / integral_time_s,
                kd: 0.0,
            }))
        });
        Self {
            hydro: hydro.clone(),
            loops,
        }
    }

    /// The default tuning (0.3 s, 2 s) for the vehicle.
    pub fn for_vehicle(hydro: &HydroParams, mass_kg: f64) -> Self {
        Self::new(hydro, mass_kg, 0.3, 2.0)
    }

    /// The gains of the surge, sway and yaw loops.
    pub fn gains(&self) -> [PidGains; 3] {
        [0, 1, 2].map(|i| self.loops[i].config().gains)
    }

    /// Forgets the integrators.
    pub fn reset(&mut self) {
        for l in &mut self.loops {
            l.reset();
        }
    }

    /// The last wrench could not be produced in full: `unmet` (`[X, Y, N]`, what the thrust
    /// allocation left of it) stops each loop's integrator from growing in the direction its
    /// axis fell short, so a command beyond the envelope does not wind the loops up.
    pub fn fell_short(&mut self, unmet: &Vector3<f64>) {
        for (l, u) in self.loops.iter_mut().zip(unmet.iter()) {
            if u.abs() > UNMET_TOLERANCE {
                l.fell_short(*u);
            }
        }
    }

    /// The body-frame wrench `[X, Y, N]` for commanded and measured body velocities.
    pub fn update(&mut self, command: &Twist2, measured: &Twist2, dt_s: f64) -> Vector3<f64> {
        let h = &self.hydro;
        let c = command.as_vector();
        let m = measured.as_vector();
        let ff = Vector3::new(
            (h.damping_surge_lin + h.damping_surge_quad * c.x.abs()) * c.x,
            (h.damping_sway_lin + h.damping_sway_quad * c.y.abs()) * c.y,
            (h.damping_yaw_lin + h.damping_yaw_quad * c.z.abs()) * c.z,
        );
        let fb = Vector3::new(
            self.loops[0].update(c.x, m.x, dt_s),
            self.loops[1].update(c.y, m.y, dt_s),
            self.loops[2].update(c.z, m.z, dt_s),
        );
        ff + fb
    }
}

/// An alpha-beta filter on the planar pose: smooths pose fixes and estimates the velocity,
/// predicting through missing fixes.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseFilter {
    alpha: f64,
    beta: f64,
    pose: Option<Pose2>,
    /// Inertial-frame rates `[x', y', psi']`.
    rate: Vector3<f64>,
}

impl PoseFilter {
    /// A filter with position gain `alpha` and rate gain `beta` (per fix).
    pub fn new(alpha: f64, beta: f64) -> Self {
        Self {
            alpha,
            beta,
            pose: None,
            rate: Vector3::zeros(),
        }
    }

    /// Gains for a fix rate and noise: 0.5 / 0.1 at 100 Hz motion capture, heavier smoothing
    /// for slower, noisier fixes.
    pub fn for_fix_rate(rate_hz: f64) -> Self {
        if rate_hz >= 50.0 {
            Self::new(0.5, 0.1)
        } else {
            Self::new(0.3, 0.05)
        }
    }

    /// Advances the estimate by `dt_s` and corrects it with a fix taken now, if there is one.
    pub fn update(&mut self, fix: Option<&Pose2>, dt_s: f64) {
        self.update_aged(fix, 0.0, dt_s);
    }

    /// Advances the estimate by `dt_s` and corrects it with a fix measured `fix_age_s` ago (a
    /// latency), if there is one.
    ///
    /// The filter's estimate stays at the present: a late fix is compared with the estimate
    /// carried back to its measurement time along the estimated rate, and the correction is
    /// made there and carried forward: the position by its own correction plus the rate's
    /// correction times the age. That is the alpha-beta filter run at the fixes' times and
    /// extrapolated to the present, stable for any age (correcting the present position
    /// alone feeds the rate error back through the age, and diverges once the age exceeds
    /// `alpha / beta` ticks). Without any of this a fix `fix_age_s` old is taken for the
    /// present, and the estimate lags the vehicle by the latency times its speed.
    pub fn update_aged(&mut self, fix: Option<&Pose2>, fix_age_s: f64, dt_s: f64) {
        let Some(prev) = self.pose else {
            // The first fix starts the estimate (its rate is still unknown: zero).
            self.pose = fix.copied();
            return;
        };
        let predicted = Vector3::new(
            prev.x_m + self.rate.x * dt_s,
            prev.y_m + self.rate.y * dt_s,
            prev.yaw_rad + self.rate.z * dt_s,
        );
        let mut est = predicted;
        if let Some(f) = fix {
            let at_fix = if fix_age_s > 0.0 {
                predicted - self.rate * fix_age_s
            } else {
                predicted
            };
            let mut r = f.as_vector() - at_fix;
            r.z = wrap_angle(r.z);
            est += r * self.alpha;
            if dt_s > 0.0 {
                let rate_correction = r * (self.beta / dt_s);
                if fix_age_s > 0.0 {
                    est += rate_correction * fix_age_s;
                }
                self.rate += rate_correction;
            }
        }
        self.pose = Some(Pose2::new(est.x, est.y, wrap_angle(est.z)));
    }

    /// The estimated pose, once a fix has arrived.
    pub fn pose(&self) -> Option<Pose2> {
        self.pose
    }

    /// The estimated body-frame velocity.
    pub fn twist(&self) -> Twist2 {
        let yaw = self.pose.map_or(0.0, |p| p.yaw_rad);
        let (s, c) = yaw.sin_cos();
        Twist2::new(
            c * self.rate.x + s * self.rate.y,
            -s * self.rate.x + c * self.rate.y,
            self.rate.z,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::dynamics::{Dynamics, RigidBodyState};
    use nalgebra::Vector2;

    #[test]
    fn velocity_loop_tracks_a_step_on_the_plant() {
        let hydro = HydroParams::default();
        let plant = Dynamics::new(hydro.clone(), 25.0);
        let mut ctl = VelocityController::for_vehicle(&hydro, 25.0);
        let mut s = RigidBodyState::default();
        let cmd = Twist2::new(0.4, -0.2, 0.3);
        let dt = 0.02;
        let mut at_1s = 0.0;
        for k in 0..1500 {
            let tau = ctl.update(&cmd, &s.twist, dt);
            for i in 0..4 {
                s = plant.rk4_step(&s, (k * 4 + i) as f64 * 0.005, 0.005, |_, _| {
                    (tau, Vector2::zeros())
                });
            }
            if k == 49 {
                at_1s = s.twist.u_mps;
            }
        }
        // Within three time constants the surge is most of the way there; the integrators
        // then remove what the Coriolis coupling of the turn leaves (settled by 30 s).
        assert!(at_1s > 0.9 * 0.4, "{at_1s}");
        assert!(
            (s.twist.as_vector() - cmd.as_vector()).norm() < 1e-5,
            "{:?}",
            s.twist
        );
    }

    #[test]
    fn pose_filter_estimates_a_constant_velocity() {
        let mut f = PoseFilter::for_fix_rate(100.0);
        let dt = 0.01;
        for k in 0..500 {
            let t = k as f64 * dt;
            // Moving north-east at (0.3, 0.1) m/s, heading 90 deg, turning at 0.05 rad/s.
            let fix = Pose2::new(0.3 * t, 0.1 * t, std::f64::consts::FRAC_PI_2 + 0.05 * t);
            f.update(Some(&fix), dt);
        }
        let v = f.twist();
        // Body frame at heading ~pi/2 + 0.25: rotate the inertial velocity back.
        let yaw = std::f64::consts::FRAC_PI_2 + 0.05 * 4.99;
        let (s, c) = yaw.sin_cos();
        let expect = Vector3::new(c * 0.3 + s * 0.1, -s * 0.3 + c * 0.1, 0.05);
        assert!((v.as_vector() - expect).norm() < 1e-6, "{v:?}");
        // Through a gap of missing fixes it predicts along.
        for _ in 0..10 {
            f.update(None, dt);
        }
        let p = f.pose().unwrap();
        assert!((p.x_m - 0.3 * 5.09).abs() < 1e-6);
    }

    #[test]
    fn a_late_fix_corrects_the_present_not_the_past() {
        // Fixes 50 ms and 0.3 s old at 50 Hz of a vehicle moving at (0.4, -0.2) m/s and
        // turning at 0.3 rad/s: the aged filter estimates where it is now, the plain one
        // where it was. At 0.3 s (past alpha / beta = 5 ticks) a filter that corrects only
        // the present position diverges.
        for age in [0.05, 0.3] {
            late_fixes_of_a_steady_turn(age);
        }
    }

    fn late_fixes_of_a_steady_turn(age: f64) {
        let dt = 0.02;
        let truth = |t: f64| Pose2::new(0.4 * t, -0.2 * t, wrap_angle(0.3 * t));
        let mut aged = PoseFilter::for_fix_rate(50.0);
        let mut plain = PoseFilter::for_fix_rate(50.0);
        let mut t = 0.0;
        for _ in 0..1000 {
            t += dt;
            let fix = truth(t - age);
            aged.update_aged(Some(&fix), age, dt);
            plain.update(Some(&fix), dt);
        }
        let now = truth(t).as_vector();
        let err = |f: &PoseFilter| {
            let mut d = f.pose().unwrap().as_vector() - now;
            d.z = wrap_angle(d.z);
            d
        };
        assert!(err(&aged).norm() < 1e-9, "{:?}", err(&aged));
        // The plain filter is the latency times the rates behind.
        let lag = err(&plain);
        assert!((lag.x + 0.4 * age).abs() < 1e-9, "{lag:?}");
        assert!((lag.y - 0.2 * age).abs() < 1e-9, "{lag:?}");
        assert!((lag.z + 0.3 * age).abs() < 1e-9, "{lag:?}");
        // Both estimate the same speed and turn rate.
        for f in [&aged, &plain] {
            let v = f.twist();
            assert!(
                (v.u_mps.hypot(v.v_mps) - 0.4f64.hypot(0.2)).abs() < 1e-9,
                "{v:?}"
            );
            assert!((v.r_radps - 0.3).abs() < 1e-9, "{v:?}");
        }
    }
}
