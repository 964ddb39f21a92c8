//! Simulated sensors: the pose fix (motion capture or GPS-like) and the camera's pose.
//!
//! The pose fix adds seeded white Gaussian noise to the true planar pose and may drop fixes;
//! its rate is the scheduler's business (`rate_hz`). Joint encoders are in
//! [`crate::sim::actuators::JointServos::encoders`]. The camera pose combines the body's planar
//! pose with the wave motion (heave, roll, pitch) so the renderer sees the shaking camera.

use crate::config::{check_range, RangeError, Validate};
use crate::model::{wrap_angle, Pose2};
use crate::sim::environment::WaveMotion;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// Which kind of pose fix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PoseFixKind {
    /// An indoor motion-capture system (the paper's pool experiments).
    MotionCapture,
    /// A GPS-like outdoor fix: lower rate, larger noise.
    Gps,
}

/// Pose fix parameters. `PoseFixParams::default()` is motion capture: 100 Hz, 1 mm, 0.1 deg;
/// [`PoseFixParams::gps`] is an RTK-GPS-like 10 Hz, 2 cm, 1 deg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseFixParams {
    /// The kind (for reports).
    pub kind: PoseFixKind,
    /// Fix rate, Hz.
    pub rate_hz: f64,
    /// Standard deviation of each position coordinate, m.
    pub position_noise_m: f64,
    /// Standard deviation of the heading, radians (YAML: `heading_noise_deg`).
    #[serde(rename = "heading_noise_deg", with = "crate::config::deg")]
    pub heading_noise_rad: f64,
    /// Probability that a fix is lost, 0..1.
    #[serde(default)]
    pub dropout_probability: f64,
}

impl Default for PoseFixParams {
    fn default() -> Self {
        Self {
            kind: PoseFixKind::MotionCapture,
            rate_hz: 100.0,
            position_noise_m: 0.001,
            heading_noise_rad: 0.1f64.to_radians(),
            dropout_probability: 0.0,
        }
    }
}

impl PoseFixParams {
    /// An RTK-GPS-like fix: 10 Hz, 2 cm, 1 deg.
    pub fn gps() -> Self {
        Self {
            kind: PoseFixKind::Gps,
            rate_hz: 10.0,
            position_noise_m: 0.02,
            heading_noise_rad: 1f64.to_radians(),
            dropout_probability: 0.0,
        }
    }
}

impl Validate for PoseFixParams {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("rate_hz", self.rate_hz, 0.1, 1000.0)?;
        check_range("position_noise_m", self.position_noise_m, 0.0, 10.0)?;
        check_range(
            "heading_noise_deg",
            self.heading_noise_rad.to_degrees(),
            0.0,
            45.0,
        )?;
        check_range("dropout_probability", self.dropout_probability, 0.0, 1.0)
    }
}

/// The pose-fix sensor with its own seeded noise stream.
#[derive(Debug, Clone)]
pub struct PoseSensor {
    params: PoseFixParams,
    rng: ChaCha8Rng,
}

impl PoseSensor {
    /// A sensor whose noise is seeded by `seed`.
    pub fn new(params: PoseFixParams, seed: u64) -> Self {
        Self {
            params,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &PoseFixParams {
        &self.params
    }

    /// A fix of the true pose, or `None` when it drops out.
    pub fn measure(&mut self, truth: &Pose2) -> Option<Pose2> {
        // Draw the noise first so a dropout does not shift the noise stream of later fixes.
        let noise = |rng: &mut ChaCha8Rng, sd: f64| -> f64 {
            Normal::new(0.0, sd).map_or(0.0, |n| n.sample(rng))
        };
        let dx = noise(&mut self.rng, self.params.position_noise_m);
        let dy = noise(&mut self.rng, self.params.position_noise_m);
        let dpsi = noise(&mut self.rng, self.params.heading_noise_rad);
        let drop = self.rng.gen::<f64>() < self.params.dropout_probability;
        (!drop).then(|| {
            Pose2::new(
                truth.x_m + dx,
                truth.y_m + dy,
                wrap_angle(truth.yaw_rad + dpsi),
            )
        })
    }
}

/// The body's 3-D pose in the inertial frame (`T_world_body`) from its planar pose and the
/// wave motion: translation `(x, y, heave)`, rotation `Rz(psi) Ry(pitch) Rx(roll)`.
pub fn body_pose_3d(pose: &Pose2, wave: &WaveMotion) -> Isometry3<f64> {
    let rotation = UnitQuaternion::from_euler_angles(wave.roll_rad, wave.pitch_rad, pose.yaw_rad);
    Isometry3::from_parts(
        Translation3::from(Vector3::new(pose.x_m, pose.y_m, wave.heave_m)),
        rotation,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fix_noise_has_the_stated_spread_and_is_seeded() {
        let truth = Pose2::new(1.0, 2.0, 3.1);
        let mut s = PoseSensor::new(PoseFixParams::default(), 9);
        let n = 20_000;
        let fixes: Vec<Pose2> = (0..n).filter_map(|_| s.measure(&truth)).collect();
        assert_eq!(fixes.len(), n);
        let sd_x = (fixes.iter().map(|f| (f.x_m - 1.0).powi(2)).sum::<f64>() / n as f64).sqrt();
        assert!((sd_x - 0.001).abs() < 0.00003, "{sd_x}");
        // Heading noise wraps around pi but stays small.
        let sd_psi = (fixes
            .iter()
            .map(|f| wrap_angle(f.yaw_rad - 3.1).powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt();
        assert!((sd_psi - 0.1f64.to_radians()).abs() < 0.0001, "{sd_psi}");
        let mut again = PoseSensor::new(PoseFixParams::default(), 9);
        assert_eq!(again.measure(&truth), Some(fixes[0]));
    }

    #[test]
    fn dropouts_happen_at_their_probability() {
        let p = PoseFixParams {
            dropout_probability: 0.25,
            ..PoseFixParams::gps()
        };
        let mut s = PoseSensor::new(p, 1);
        let lost = (0..40_000)
            .filter(|_| s.measure(&Pose2::default()).is_none())
            .count();
        assert!((lost as f64 / 40_000.0 - 0.25).abs() < 0.01, "{lost}");
    }

    #[test]
    fn body_pose_composes_heading_and_wave_tilt() {
        let pose = Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2);
        let wave = WaveMotion {
            heave_m: 0.05,
            roll_rad: 0.0,
            pitch_rad: 0.1,
        };
        let t = body_pose_3d(&pose, &wave);
        // The body's nose (X) points north and dips by the pitch (nose down is positive).
        let nose = t.rotation * Vector3::x();
        assert!((nose - Vector3::new(0.0, 0.1f64.cos(), -0.1f64.sin())).norm() < 1e-12);
        assert!((t.translation.vector - Vector3::new(1.0, 2.0, 0.05)).norm() < 1e-12);
    }
}
