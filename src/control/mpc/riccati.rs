//! The MPC's QP without its inequalities, solved exactly by a Riccati recursion over the
//! horizon, and the test of whether that solution is the full QP's optimum.
//!
//! With the inequalities dropped (and the slacks at zero) the QP is a time-varying LQ
//! problem: minimise `sum_{k<N} x_k^T Q x_k + v_k^T Qv v_k + x_N^T QN x_N` subject to
//! `x_0 = eta_e`, `x_{k+1} = A_k x_k + B_k v_k + c_k`. Its cost-to-go is
//! `x^T P_k x + 2 p_k^T x + const`; the backward pass computes `P_k`, `p_k` and the
//! optimal affine feedback `v_k = K_k x_k + d_k`, the forward pass rolls the model out. Cost:
//! a few 3x3 products and one 3x3 Cholesky per stage.
//!
//! If that plan meets every inequality of the QP (the input box, and with soft state bounds
//! `eta_min <= x_k <= eta_max` for `k = 1..N`), it is the QP's optimum, with zero slacks: the
//! KKT conditions hold with zero multipliers on every bound row and, on the sign row
//! `-sigma_j <= 0` of each slack, the multiplier `l1 / S >= 0` that balances the slack's
//! linear cost (its quadratic cost has zero gradient at zero). The QP is convex, so KKT
//! points are optima; `Qv > 0` makes the optimum unique in the inputs.

use super::model::EulerJacobians;
use super::settings::MpcSettings;
use nalgebra::{Matrix3, Vector3};

/// Workspace of the recursion, allocated once for a horizon.
#[derive(Debug, Clone)]
pub(crate) struct Riccati {
    /// Feedback gains `K_k`.
    gain: Vec<Matrix3<f64>>,
    /// Feed-forward terms `d_k`.
    feed: Vec<Vector3<f64>>,
}

impl Riccati {
    /// A workspace for `steps` stages.
    pub fn new(steps: usize) -> Self {
        Self {
            gain: vec![Matrix3::zeros(); steps],
            feed: vec![Vector3::zeros(); steps],
        }
    }

    /// Solves the equality-constrained QP from `eta0` through the affine models `jac`
    /// (one per stage), writing the plan into `eta_e` (`N + 1` errors) and `v` (`N` inputs).
    /// Returns `false` when a stage Hessian is not numerically positive definite (not
    /// possible with the validated `Qv > 0` unless numerics broke down).
    pub fn solve(
        &mut self,
        settings: &MpcSettings,
        jac: &[EulerJacobians],
        eta0: &Vector3<f64>,
        eta_e: &mut [Vector3<f64>],
        v: &mut [Vector3<f64>],
    ) -> bool {
        let n = jac.len();
        let q = Matrix3::from_diagonal(&Vector3::from(settings.q));
        let qv = Matrix3::from_diagonal(&Vector3::from(settings.qv));
        let mut p_mat = Matrix3::from_diagonal(&Vector3::from(settings.qn));
        let mut p_vec = Vector3::zeros();
        for k in (0..n).rev() {
            let EulerJacobians { a, b, c } = &jac[k];
            let g = p_mat * c + p_vec;
            let bt_p = b.transpose() * p_mat;
            let h = qv + bt_p * b;
            let cross = bt_p * a;
            let Some(chol) = h.cholesky() else {
                return false;
            };
            let gain = -chol.solve(&cross);
            let feed = -chol.solve(&(b.transpose() * g));
            let next = q + a.transpose() * p_mat * a + cross.transpose() * gain;
            p_mat = 0.5 * (next + next.transpose());
            p_vec = a.transpose() * g + cross.transpose() * feed;
            self.gain[k] = gain;
            self.feed[k] = feed;
        }
        eta_e[0] = *eta0;
        for k in 0..n {
            v[k] = self.gain[k] * eta_e[k] + self.feed[k];
            eta_e[k + 1] = jac[k].a * eta_e[k] + jac[k].b * v[k] + jac[k].c;
        }
        true
    }
}

/// Whether a plan meets every inequality of the QP exactly: the input box on `v[0..N]` and,
/// with soft state bounds, the state box on `eta_e[1..=N]`. Non-finite values fail.
pub(crate) fn meets_bounds(
    settings: &MpcSettings,
    eta_e: &[Vector3<f64>],
    v: &[Vector3<f64>],
) -> bool {
    let inside = |x: &Vector3<f64>, lo: &[f64; 3], hi: &[f64; 3]| {
        (0..3).all(|i| x[i] >= lo[i] && x[i] <= hi[i])
    };
    let inputs_ok = v
        .iter()
        .all(|vk| inside(vk, &settings.v_min, &settings.v_max));
    let states_ok = match &settings.state_bounds {
        None => eta_e.iter().all(|x| x.iter().all(|c| c.is_finite())),
        Some(sb) => eta_e[1..]
            .iter()
            .all(|x| inside(x, &sb.eta_e_min, &sb.eta_e_max)),
    };
    inputs_ok && states_ok
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_are_closed_and_non_finite_values_fail() {
        let mut s = MpcSettings {
            horizon_steps: 1,
            ..MpcSettings::default()
        };
        let at_bound = [
            Vector3::zeros(),
            Vector3::from(s.state_bounds.as_ref().unwrap().eta_e_max),
        ];
        let v_at_bound = [Vector3::from(s.v_min)];
        assert!(meets_bounds(&s, &at_bound, &v_at_bound));
        // eta_e[0] is fixed by the measurement and carries no bound in the QP.
        let far_start = [Vector3::new(1e3, 0.0, 0.0), Vector3::zeros()];
        assert!(meets_bounds(&s, &far_start, &[Vector3::zeros()]));
        let mut over = v_at_bound;
        over[0].y -= 1e-12;
        assert!(!meets_bounds(&s, &at_bound, &over));
        let mut beyond = at_bound;
        beyond[1].z += 1e-12;
        assert!(!meets_bounds(&s, &beyond, &v_at_bound));
        let nan = [Vector3::zeros(), Vector3::new(f64::NAN, 0.0, 0.0)];
        assert!(!meets_bounds(&s, &nan, &[Vector3::zeros()]));
        s.state_bounds = None;
        assert!(meets_bounds(&s, &far_start, &[Vector3::zeros()]));
        assert!(!meets_bounds(&s, &nan, &[Vector3::zeros()]));
    }
}
