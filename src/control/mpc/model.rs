//! The paper's kinematic error model and its forward-Euler discretisation with Jacobians.
//!
//! Pose `eta = [x, y, psi]` in frame `a`, body velocity `v = [u, v, omega]`, desired pose and
//! velocity `eta_d`, `v_d`. The body-frame error `eta_e = R^T(psi) (eta - eta_d)` obeys
//! (paper, derivative of the error)
//!
//! `d/dt eta_e = f_e(eta_e, v) = v - R^T(psi_e) v_d - S([0, 0, omega]) eta_e`,
//!
//! where `psi_e` is the third component of `eta_e` and `S(a) b = a x b`. Differentiating the
//! definition confirms it: `d/dt R^T(psi) = -S(omega) R^T(psi)` and
//! `R^T(psi) R(psi_d) = R^T(psi - psi_d)`. The Euler map (paper, discrete difference equation)
//! is `f_k(eta_e, v) = eta_e + Ts f_e(eta_e, v)`; the MPC linearises it along a trajectory
//! (real-time iteration), using [`euler_jacobians`].

use crate::model::pose::rotation_z3;
use nalgebra::{Matrix3, Vector3};

/// `f_e(eta_e, v)`: the time derivative of the body-frame error, for velocity command
/// `v = [u, v, omega]` (m/s, m/s, rad/s) and reference velocity `v_d` (same units, in the
/// desired frame).
pub fn error_rate(eta_e: &Vector3<f64>, v: &Vector3<f64>, v_d: &Vector3<f64>) -> Vector3<f64> {
    // S([0, 0, omega]) eta_e = [-omega y_e, omega x_e, 0]; the angle component is untouched.
    let omega = v.z;
    let cross = Vector3::new(-omega * eta_e.y, omega * eta_e.x, 0.0);
    v - rotation_z3(eta_e.z).transpose() * v_d - cross
}

/// One forward-Euler step of the error model: `eta_e + ts_s f_e(eta_e, v)`.
pub fn euler_step(
    eta_e: &Vector3<f64>,
    v: &Vector3<f64>,
    v_d: &Vector3<f64>,
    ts_s: f64,
) -> Vector3<f64> {
    eta_e + ts_s * error_rate(eta_e, v, v_d)
}

/// Jacobians of the Euler map at a linearisation point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EulerJacobians {
    /// `d f_k / d eta_e`: identity plus `Ts` times the coupling terms.
    pub a: Matrix3<f64>,
    /// `d f_k / d v`.
    pub b: Matrix3<f64>,
    /// Affine remainder `f_k(eta_bar, v_bar) - a eta_bar - b v_bar`, so that near the point
    /// `f_k(eta_e, v) ~ a eta_e + b v + c`.
    pub c: Vector3<f64>,
}

/// Linearises the Euler map at `(eta_bar, v_bar)` for the reference velocity `v_d`.
///
/// Only the entries `a[(0,1)], a[(1,0)], a[(0,2)], a[(1,2)]` and `b[(0,2)], b[(1,2)]` depend on
/// the point; [`A_PATTERN`] and [`B_PATTERN`] list every entry that can be non-zero.
pub fn euler_jacobians(
    eta_bar: &Vector3<f64>,
    v_bar: &Vector3<f64>,
    v_d: &Vector3<f64>,
    ts_s: f64,
) -> EulerJacobians {
    let omega = v_bar.z;
    let (s, c) = eta_bar.z.sin_cos();
    // d/dpsi_e of -R^T(psi_e) v_d, with R^T = [[c, s], [-s, c]] on the position part.
    let dpsi_x = s * v_d.x - c * v_d.y;
    let dpsi_y = c * v_d.x + s * v_d.y;
    let a = Matrix3::new(
        1.0,
        ts_s * omega,
        ts_s * dpsi_x,
        -ts_s * omega,
        1.0,
        ts_s * dpsi_y,
        0.0,
        0.0,
        1.0,
    );
    // d/domega of -S(omega) eta_e = [omega y_e, -omega x_e, 0] is [y_e, -x_e, 0].
    let b = Matrix3::new(
        ts_s,
        0.0,
        ts_s * eta_bar.y,
        0.0,
        ts_s,
        -ts_s * eta_bar.x,
        0.0,
        0.0,
        ts_s,
    );
    let c = euler_step(eta_bar, v_bar, v_d, ts_s) - a * eta_bar - b * v_bar;
    EulerJacobians { a, b, c }
}

/// (row, column) of every entry of [`EulerJacobians::a`] that can be non-zero.
pub const A_PATTERN: [(usize, usize); 7] = [(0, 0), (1, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)];

/// (row, column) of every entry of [`EulerJacobians::b`] that can be non-zero.
pub const B_PATTERN: [(usize, usize); 5] = [(0, 0), (1, 1), (0, 2), (1, 2), (2, 2)];

#[cfg(test)]
mod tests {
    use super::*;

    fn points() -> Vec<(Vector3<f64>, Vector3<f64>, Vector3<f64>)> {
        vec![
            (
                Vector3::new(0.3, -0.2, 0.7),
                Vector3::new(0.1, 0.4, -0.5),
                Vector3::new(0.2, -0.1, 0.3),
            ),
            (
                Vector3::new(-1.0, 2.0, -2.5),
                Vector3::new(-0.8, 0.0, 1.0),
                Vector3::new(0.06, 0.0, 0.05),
            ),
        ]
    }

    #[test]
    fn jacobians_match_central_differences() {
        let ts = 0.1;
        let h = 1e-6;
        for (x, u, vd) in points() {
            let jac = euler_jacobians(&x, &u, &vd, ts);
            for j in 0..3 {
                let mut dx = Vector3::zeros();
                dx[j] = h;
                let col_a = (euler_step(&(x + dx), &u, &vd, ts)
                    - euler_step(&(x - dx), &u, &vd, ts))
                    / (2.0 * h);
                let col_b = (euler_step(&x, &(u + dx), &vd, ts)
                    - euler_step(&x, &(u - dx), &vd, ts))
                    / (2.0 * h);
                assert!((jac.a.column(j) - col_a).norm() < 1e-8, "a col {j}");
                assert!((jac.b.column(j) - col_b).norm() < 1e-8, "b col {j}");
            }
            // The affine model is exact at the linearisation point.
            let lin = jac.a * x + jac.b * u + jac.c;
            assert!((lin - euler_step(&x, &u, &vd, ts)).norm() < 1e-14);
        }
    }

    #[test]
    fn patterns_cover_every_nonzero() {
        for (x, u, vd) in points() {
            let jac = euler_jacobians(&x, &u, &vd, 0.1);
            for r in 0..3 {
                for c in 0..3 {
                    if !A_PATTERN.contains(&(r, c)) {
                        assert_eq!(jac.a[(r, c)], 0.0);
                    }
                    if !B_PATTERN.contains(&(r, c)) {
                        assert_eq!(jac.b[(r, c)], 0.0);
                    }
                }
            }
        }
    }
}
