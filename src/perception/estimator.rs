//! The target estimator: a constant-velocity Kalman filter over the body-frame tracking
//! error `[x_e, y_e, psi_e]` (see [`super::error`]) that gives the errors and their rates.
//!
//! The paper obtains the velocity errors by differentiating the position errors (section
//! "Movement Control"); raw differences of camera measurements are noise, so the rates here
//! come from the filter. Each axis is an independent position-rate pair driven by white
//! acceleration noise (the discrete Wiener-process model); the yaw innovation is wrapped.
//! Between camera frames, and through missed frames, the filter predicts; a measurement whose
//! squared Mahalanobis distance to the prediction exceeds a chi-square gate is rejected as an
//! outlier; after `lost_after` without an accepted update the target is reported lost, and the
//! next measurement starts the filter afresh.
//!
//! Time is a [`Duration`] since an arbitrary origin (integer nanoseconds, so replay is
//! deterministic). The filter works in the body frame: the vehicle's own motion appears as
//! target motion, which the constant-velocity model absorbs between frames.

use super::error::TargetError;
use crate::config::{check_positive, check_range, RangeError, Validate};
use crate::model::wrap_angle;
use nalgebra::{SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};
use std::time::Duration;

type Vector6 = SVector<f64, 6>;
type Matrix6 = SMatrix<f64, 6, 6>;
type Matrix3x6 = SMatrix<f64, 3, 6>;

/// Settings of the target estimator; units in the names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimatorSettings {
    /// Acceleration noise density of x and y, (m/s^2)^2 per Hz.
    pub accel_psd_m2ps3: f64,
    /// Angular acceleration noise density of yaw, (rad/s^2)^2 per Hz.
    pub yaw_accel_psd_rad2ps3: f64,
    /// Measurement standard deviation of x and y, metres.
    pub position_sigma_m: f64,
    /// Measurement standard deviation of yaw, radians.
    pub yaw_sigma_rad: f64,
    /// Initial standard deviation of the rates at (re)start, m/s (yaw: the same number in
    /// rad/s).
    pub initial_rate_sigma: f64,
    /// Gate on the squared Mahalanobis distance of a measurement (3 degrees of freedom;
    /// 16.27 keeps 99.9 % of good measurements).
    pub gate_chi2: f64,
    /// After this many consecutive rejections the filter restarts from the measurement (the
    /// target did move, or the filter diverged).
    pub max_consecutive_rejections: u32,
    /// The target is lost after this long without an accepted update, seconds.
    pub lost_after_s: f64,
}

impl Default for EstimatorSettings {
    fn default() -> Self {
        Self {
            accel_psd_m2ps3: 1e-3,
            yaw_accel_psd_rad2ps3: 1e-3,
            position_sigma_m: 0.01,
            yaw_sigma_rad: 0.02,
            initial_rate_sigma: 0.5,
            gate_chi2: 16.27,
            max_consecutive_rejections: 5,
            lost_after_s: 2.0,
        }
    }
}

impl Validate for EstimatorSettings {
    fn validate(&self) -> Result<(), RangeError> {
        check_positive("accel_psd_m2ps3", self.accel_psd_m2ps3)?;
        check_positive("yaw_accel_psd_rad2ps3", self.yaw_accel_psd_rad2ps3)?;
        check_positive("position_sigma_m", self.position_sigma_m)?;
        check_positive("yaw_sigma_rad", self.yaw_sigma_rad)?;
        check_positive("initial_rate_sigma", self.initial_rate_sigma)?;
        check_range("gate_chi2", self.gate_chi2, 0.1, 1e6)?;
        check_positive("lost_after_s", self.lost_after_s)
    }
}

/// Errors of the estimator.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EstimatorError {
    /// A setting is out of range.
    #[error("estimator settings: {0}")]
    Settings(#[from] RangeError),
    /// Time went backwards.
    #[error("measurement at {at:?} is older than the filter's time {filter:?}")]
    TimeWentBack {
        /// The measurement's time.
        at: Duration,
        /// The filter's time.
        filter: Duration,
    },
    /// A measurement is not finite.
    #[error("measurement {0:?} is not finite")]
    NotFinite([f64; 3]),
}

/// What an update did with a measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UpdateOutcome {
    /// The filter (re)started from the measurement.
    Started,
    /// The measurement was fused.
    Accepted,
    /// The measurement failed the gate and was ignored.
    Rejected,
}

/// The filtered target: errors, rates, covariance and whether it is lost.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetEstimate {
    /// The time of the estimate.
    pub time: Duration,
    /// `[x_e, y_e, psi_e]`, metres and radians.
    pub error: Vector3<f64>,
    /// `[x_e', y_e', psi_e']`, m/s and rad/s.
    pub rate: Vector3<f64>,
    /// Covariance of `[x, x', y, y', psi, psi']`.
    pub covariance: Matrix6,
    /// Time since the last accepted update.
    pub since_update: Duration,
    /// No accepted update for longer than `lost_after_s`.
    pub lost: bool,
}

impl TargetEstimate {
    /// Standard deviations of `[x_e, y_e, psi_e]`.
    pub fn error_sigma(&self) -> Vector3<f64> {
        Vector3::new(
            self.covariance[(0, 0)].sqrt(),
            self.covariance[(2, 2)].sqrt(),
            self.covariance[(4, 4)].sqrt(),
        )
    }

    /// Standard deviations of the rates.
    pub fn rate_sigma(&self) -> Vector3<f64> {
        Vector3::new(
            self.covariance[(1, 1)].sqrt(),
            self.covariance[(3, 3)].sqrt(),
            self.covariance[(5, 5)].sqrt(),
        )
    }
}

#[derive(Debug, Clone)]
struct FilterState {
    time: Duration,
    x: Vector6,
    p: Matrix6,
    last_update: Duration,
    rejections: u32,
}

/// The constant-velocity target filter (module docs).
#[derive(Debug, Clone)]
pub struct TargetEstimator {
    settings: EstimatorSettings,
    state: Option<FilterState>,
    accepted: u64,
    rejected: u64,
}

/// The measurement matrix: positions of the three axes.
fn h() -> Matrix3x6 {
    let mut h = Matrix3x6::zeros();
    h[(0, 0)] = 1.0;
    h[(1, 2)] = 1.0;
    h[(2, 4)] = 1.0;
    h
}

impl TargetEstimator {
    /// A filter with no target yet.
    ///
    /// # Errors
    /// [`EstimatorError::Settings`] if a setting is out of range.
    pub fn new(settings: EstimatorSettings) -> Result<Self, EstimatorError> {
        settings.validate()?;
        Ok(Self {
            settings,
            state: None,
            accepted: 0,
            rejected: 0,
        })
    }

    /// Measurements fused so far (restarts included).
    pub fn accepted_count(&self) -> u64 {
        self.accepted
    }

    /// Measurements rejected by the gate so far.
    pub fn rejected_count(&self) -> u64 {
        self.rejected
    }

    fn r(&self) -> SMatrix<f64, 3, 3> {
        let s = &self.settings;
        SMatrix::<f64, 3, 3>::from_diagonal(&Vector3::new(
            s.position_sigma_m.powi(2),
            s.position_sigma_m.powi(2),
            s.yaw_sigma_rad.powi(2),
        ))
    }

    /// Transition and process noise for a step of `dt` seconds (discrete Wiener process:
    /// `Q = q [[dt^3/3, dt^2/2], [dt^2/2, dt]]` per axis).
    fn transition(&self, dt: f64) -> (Matrix6, Matrix6) {
        let mut f = Matrix6::identity();
        let mut q = Matrix6::zeros();
        let psd = [
            self.settings.accel_psd_m2ps3,
            self.settings.accel_psd_m2ps3,
            self.settings.yaw_accel_psd_rad2ps3,
        ];
        for (axis, &qa) in psd.iter().enumerate() {
            let i = 2 * axis;
            f[(i, i + 1)] = dt;
            q[(i, i)] = qa * dt.powi(3) / 3.0;
            q[(i, i + 1)] = qa * dt.powi(2) / 2.0;
            q[(i + 1, i)] = qa * dt.powi(2) / 2.0;
            q[(i + 1, i + 1)] = qa * dt;
        }
        (f, q)
    }

    fn predict_state(&self, state: &FilterState, time: Duration) -> (Vector6, Matrix6) {
        let dt = time.saturating_sub(state.time).as_secs_f64();
        if dt == 0.0 {
            return (state.x, state.p);
        }
        let (f, q) = self.transition(dt);
        let mut x = f * state.x;
        x[4] = wrap_angle(x[4]);
        (x, f * state.p * f.transpose() + q)
    }

    fn start(&mut self, time: Duration, z: &Vector3<f64>) {
        let s = &self.settings;
        let mut p = Matrix6::zeros();
        let rate_var = s.initial_rate_sigma.powi(2);
        p[(0, 0)] = s.position_sigma_m.powi(2);
        p[(2, 2)] = s.position_sigma_m.powi(2);
        p[(4, 4)] = s.yaw_sigma_rad.powi(2);
        p[(1, 1)] = rate_var;
        p[(3, 3)] = rate_var;
        p[(5, 5)] = rate_var;
        let x = Vector6::new(z.x, 0.0, z.y, 0.0, wrap_angle(z.z), 0.0);
        self.state = Some(FilterState {
            time,
            x,
            p,
            last_update: time,
            rejections: 0,
        });
    }

    /// Fuses a measurement taken at `time`.
    ///
    /// # Errors
    /// [`EstimatorError::TimeWentBack`] for a measurement older than the filter, and
    /// [`EstimatorError::NotFinite`]; the filter is unchanged then.
    pub fn update(
        &mut self,
        time: Duration,
        measurement: &TargetError,
    ) -> Result<UpdateOutcome, EstimatorError> {
        let z = measurement.as_vector();
        if !z.iter().all(|v| v.is_finite()) {
            return Err(EstimatorError::NotFinite([z.x, z.y, z.z]));
        }
        let lost_after = Duration::from_secs_f64(self.settings.lost_after_s);
        let Some(state) = &self.state else {
            self.start(time, &z);
            self.accepted += 1;
            return Ok(UpdateOutcome::Started);
        };
        if time < state.time {
            return Err(EstimatorError::TimeWentBack {
                at: time,
                filter: state.time,
            });
        }
        if time.saturating_sub(state.last_update) > lost_after {
            self.start(time, &z);
            self.accepted += 1;
            return Ok(UpdateOutcome::Started);
        }
        let (x, p) = self.predict_state(state, time);
        let h = h();
        let mut innovation = z - h * x;
        innovation.z = wrap_angle(innovation.z);
        let s = h * p * h.transpose() + self.r();
        let Some(s_inv) = s.try_inverse() else {
            // S is R plus a covariance, so it is positive definite unless the numbers blew
            // up; start afresh rather than fuse garbage.
            self.start(time, &z);
            self.accepted += 1;
            return Ok(UpdateOutcome::Started);
        };
        let d2 = (innovation.transpose() * s_inv * innovation)[(0, 0)];
        let rejections = state.rejections;
        let last_update = state.last_update;
        if d2 > self.settings.gate_chi2 {
            if rejections + 1 > self.settings.max_consecutive_rejections {
                self.start(time, &z);
                self.accepted += 1;
                return Ok(UpdateOutcome::Started);
            }
            self.rejected += 1;
            self.state = Some(FilterState {
                time,
                x,
                p,
                last_update,
                rejections: rejections + 1,
            });
            return Ok(UpdateOutcome::Rejected);
        }
        let k = p * h.transpose() * s_inv;
        let mut x_new = x + k * innovation;
        x_new[4] = wrap_angle(x_new[4]);
        // Joseph form keeps P symmetric and positive semi-definite.
        let i_kh = Matrix6::identity() - k * h;
        let p_new = i_kh * p * i_kh.transpose() + k * self.r() * k.transpose();
        self.state = Some(FilterState {
            time,
            x: x_new,
            p: p_new,
            last_update: time,
            rejections: 0,
        });
        self.accepted += 1;
        Ok(UpdateOutcome::Accepted)
    }

    /// The estimate at `time` (predicted from the last update; `None` before the first
    /// measurement or for a time before the filter's). Does not change the filter.
    pub fn estimate(&self, time: Duration) -> Option<TargetEstimate> {
        let state = self.state.as_ref()?;
        if time < state.time {
            return None;
        }
        let (x, p) = self.predict_state(state, time);
        let since_update = time.saturating_sub(state.last_update);
        Some(TargetEstimate {
            time,
            error: Vector3::new(x[0], x[2], x[4]),
            rate: Vector3::new(x[1], x[3], x[5]),
            covariance: p,
            since_update,
            lost: since_update > Duration::from_secs_f64(self.settings.lost_after_s),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    fn meas(x: f64, y: f64, psi: f64) -> TargetError {
        TargetError {
            x_e_m: x,
            y_e_m: y,
            z_m: -0.3,
            psi_e_rad: psi,
        }
    }

    const FRAME: Duration = Duration::from_nanos(66_666_667); // 15 Hz

    /// A target drifting at a constant rate, measured with seeded noise for `frames` frames.
    fn drifting(est: &mut TargetEstimator, frames: u32, rate: Vector3<f64>, seed: u64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let pos = Normal::new(0.0, 0.01).unwrap();
        let yaw = Normal::new(0.0, 0.02).unwrap();
        for k in 0..frames {
            let t = FRAME * k;
            let ts = t.as_secs_f64();
            let truth = Vector3::new(0.5, -0.2, 3.0) + rate * ts;
            let z = meas(
                truth.x + pos.sample(&mut rng),
                truth.y + pos.sample(&mut rng),
                wrap_angle(truth.z + yaw.sample(&mut rng)),
            );
            est.update(t, &z).unwrap();
        }
    }

    #[test]
    fn rates_converge_to_a_constant_drift() {
        // Tuned for a slowly drifting target: little acceleration noise, so the rates are
        // sharp (with the default, tuned for the vehicle's manoeuvres, they are noisier).
        let mut est = TargetEstimator::new(EstimatorSettings {
            accel_psd_m2ps3: 1e-4,
            yaw_accel_psd_rad2ps3: 1e-4,
            ..Default::default()
        })
        .unwrap();
        // The yaw crosses +-pi during the run (3.0 + 0.1 * 20 s): wrapping must hold.
        let rate = Vector3::new(0.05, -0.03, 0.1);
        drifting(&mut est, 300, rate, 11);
        let t = FRAME * 299;
        let e = est.estimate(t).unwrap();
        let sigma = e.rate_sigma();
        for i in 0..3 {
            assert!(
                (e.rate[i] - rate[i]).abs() < 4.0 * sigma[i],
                "axis {i}: {} vs {} (sigma {})",
                e.rate[i],
                rate[i],
                sigma[i]
            );
            assert!(sigma[i] < 0.01, "axis {i}: sigma {}", sigma[i]);
        }
        let truth_yaw = wrap_angle(3.0 + rate.z * t.as_secs_f64());
        assert!(wrap_angle(e.error.z - truth_yaw).abs() < 0.02);
        // The 99.9 % gate rejects about 0.3 of 300 good measurements; more than 3 would mean a
        // mis-sized gate or a diverging filter.
        assert!(
            est.rejected_count() <= 3,
            "{} rejected",
            est.rejected_count()
        );
    }

    #[test]
    fn an_outlier_is_rejected() {
        let mut est = TargetEstimator::new(EstimatorSettings::default()).unwrap();
        let rate = Vector3::new(0.02, 0.0, 0.0);
        drifting(&mut est, 100, rate, 5);
        let t = FRAME * 100;
        let before = est.estimate(t).unwrap();
        let outlier = meas(before.error.x + 1.0, before.error.y, before.error.z);
        assert_eq!(est.update(t, &outlier).unwrap(), UpdateOutcome::Rejected);
        let after = est.estimate(t).unwrap();
        assert!((after.error - before.error).norm() < 1e-12);
        assert_eq!(est.rejected_count(), 1);
        // A good measurement next frame is accepted again.
        let good = meas(
            before.error.x + 0.02 * FRAME.as_secs_f64(),
            before.error.y,
            before.error.z,
        );
        assert_eq!(
            est.update(t + FRAME, &good).unwrap(),
            UpdateOutcome::Accepted
        );
    }

    #[test]
    fn persistent_rejections_restart_the_filter() {
        let settings = EstimatorSettings::default();
        let n = settings.max_consecutive_rejections;
        let mut est = TargetEstimator::new(settings).unwrap();
        drifting(&mut est, 50, Vector3::zeros(), 3);
        let jumped = meas(2.0, 1.0, 0.0);
        for k in 0..n {
            assert_eq!(
                est.update(FRAME * (50 + k), &jumped).unwrap(),
                UpdateOutcome::Rejected
            );
        }
        assert_eq!(
            est.update(FRAME * (50 + n), &jumped).unwrap(),
            UpdateOutcome::Started
        );
        assert!(
            (est.estimate(FRAME * (50 + n)).unwrap().error - jumped.as_vector()).norm() < 1e-12
        );
    }

    #[test]
    fn predicts_through_missed_frames_and_is_lost_after_the_timeout() {
        let settings = EstimatorSettings::default();
        let lost_after = Duration::from_secs_f64(settings.lost_after_s);
        let mut est = TargetEstimator::new(settings).unwrap();
        assert!(est.estimate(Duration::ZERO).is_none());
        let rate = Vector3::new(0.05, 0.0, 0.0);
        drifting(&mut est, 150, rate, 9);
        let last = FRAME * 149;
        let mut prev_var = 0.0;
        for k in 1..=10 {
            let t = last + FRAME * k;
            let e = est.estimate(t).unwrap();
            assert!(!e.lost);
            // Missed frames: the prediction moves with the rate and the variance grows.
            assert!(e.covariance[(0, 0)] > prev_var);
            prev_var = e.covariance[(0, 0)];
            let truth_x = 0.5 + rate.x * t.as_secs_f64();
            assert!((e.error.x - truth_x).abs() < 0.02);
        }
        assert!(!est.estimate(last + lost_after).unwrap().lost);
        assert!(est.estimate(last + lost_after + FRAME).unwrap().lost);
        // The next measurement restarts the filter.
        let t = last + lost_after + FRAME * 2;
        assert_eq!(
            est.update(t, &meas(0.0, 0.0, 0.0)).unwrap(),
            UpdateOutcome::Started
        );
        assert!(!est.estimate(t).unwrap().lost);
        assert!(matches!(
            est.update(last, &meas(0.0, 0.0, 0.0)),
            Err(EstimatorError::TimeWentBack { .. })
        ));
        assert!(matches!(
            est.update(t, &meas(f64::NAN, 0.0, 0.0)),
            Err(EstimatorError::NotFinite(_))
        ));
    }
}
