//! Planar poses and body-frame twists, and angle wrapping.
//!
//! The vehicle moves in the plane of the inertial frame `a`; its pose is `eta = [x, y, psi]`
//! and its body-frame velocity `v = [u, v, omega]` (paper section "Movement Control").

use nalgebra::{Matrix3, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Wraps an angle into `(-pi, pi]`.
///
/// ```
/// use quadboat::model::wrap_angle;
/// assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
/// assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-15);
/// ```
pub fn wrap_angle(angle_rad: f64) -> f64 {
    let wrapped = (angle_rad + PI).rem_euclid(2.0 * PI) - PI;
    // rem_euclid maps +pi to -pi; keep the half-open interval (-pi, pi].
    if wrapped <= -PI {
        wrapped + 2.0 * PI
    } else {
        wrapped
    }
}

/// A planar pose of the body frame in the inertial frame `a`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// East position in metres.
    pub x_m: f64,
    /// North position in metres.
    pub y_m: f64,
    /// Heading (yaw) in radians, counter-clockwise from east.
    pub yaw_rad: f64,
}

impl Pose2 {
    /// Builds a pose from metres and radians.
    pub fn new(x_m: f64, y_m: f64, yaw_rad: f64) -> Self {
        Self { x_m, y_m, yaw_rad }
    }

    /// The pose as the vector `eta = [x, y, psi]`.
    pub fn as_vector(&self) -> Vector3<f64> {
        Vector3::new(self.x_m, self.y_m, self.yaw_rad)
    }

    /// The position part.
    pub fn position(&self) -> Vector2<f64> {
        Vector2::new(self.x_m, self.y_m)
    }

    /// The paper's `R(psi)`: rotates a body-frame 3-vector `[u, v, omega]` into frame `a`.
    pub fn rotation(&self) -> Matrix3<f64> {
        rotation_z3(self.yaw_rad)
    }

    /// The body-frame pose error `eta_e = R^T(psi) (eta - eta_d)` to a desired pose, with the
    /// heading difference wrapped into `(-pi, pi]`.
    pub fn error_to(&self, desired: &Pose2) -> Vector3<f64> {
        let mut diff = self.as_vector() - desired.as_vector();
        diff.z = wrap_angle(diff.z);
        self.rotation().transpose() * diff
    }
}

/// The 3x3 planar rotation `R(psi)` of the paper: a rotation about z by `psi` acting on
/// `[x, y]` and leaving the third (angle) component unchanged.
pub fn rotation_z3(psi_rad: f64) -> Matrix3<f64> {
    let (s, c) = psi_rad.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// A body-frame velocity `v = [u, v, omega]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist2 {
    /// Surge (forward) speed in m/s.
    pub u_mps: f64,
    /// Sway (leftward) speed in m/s.
    pub v_mps: f64,
    /// Yaw rate in rad/s, counter-clockwise positive.
    pub r_radps: f64,
}

impl Twist2 {
    /// Builds a twist from m/s and rad/s.
    pub fn new(u_mps: f64, v_mps: f64, r_radps: f64) -> Self {
        Self {
            u_mps,
            v_mps,
            r_radps,
        }
    }

    /// The twist as the vector `[u, v, omega]`.
    pub fn as_vector(&self) -> Vector3<f64> {
        Vector3::new(self.u_mps, self.v_mps, self.r_radps)
    }

    /// Builds a twist from `[u, v, omega]`.
    pub fn from_vector(v: &Vector3<f64>) -> Self {
        Self::new(v.x, v.y, v.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn wrap_keeps_half_open_interval() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(2.0 * PI + 0.25) - 0.25).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn wrap_is_equivalent_angle(a in -100.0f64..100.0) {
            let w = wrap_angle(a);
            prop_assert!(w > -PI && w <= PI);
            prop_assert!((w.sin() - a.sin()).abs() < 1e-9 && (w.cos() - a.cos()).abs() < 1e-9);
        }
    }

    #[test]
    fn error_is_expressed_in_body_frame() {
        // Vehicle at (1, 1) facing north, goal at the origin facing north:
        // eta - eta_d = (1, 1, 0) in frame a is 1 m ahead and 1 m to the right in the body.
        let pose = Pose2::new(1.0, 1.0, PI / 2.0);
        let e = pose.error_to(&Pose2::new(0.0, 0.0, PI / 2.0));
        assert!((e - Vector3::new(1.0, -1.0, 0.0)).norm() < 1e-12);
    }
}
