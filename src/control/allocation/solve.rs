//! The closed-form allocators: the paper's pseudo-inverse, its uniformly scaled version, and
//! the exact minimum-peak-thrust allocation.
//!
//! [`Allocator::new`] decomposes `E` once (singular value decomposition), so each call costs a
//! few dozen multiplications. For a rank-3 `E` the solutions of `E u = F` form the line
//! `u = u_pinv + t n` (`n` spans the null space of `E`); in the fully-actuated mode
//! `n ~ [1, 1, -1, -1]`, the thrust pattern that cancels in surge, sway and yaw. Moving along
//! it changes no wrench component but changes the peak thrust, which is what
//! [`Allocator::min_peak`] exploits.

use crate::config::{check_positive, check_range, RangeError, Validate};
use crate::control::allocation::{
    check_wrench, peak_ratio, Allocation, AllocationError, AllocationMethod, SolveStatus,
    ThrusterLayout,
};
use crate::model::ThrusterParams;
use nalgebra::{Matrix3x4, Matrix4, Matrix4x3, Vector3, Vector4};
use serde::{Deserialize, Serialize};

/// Settings shared by the closed-form allocators.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AllocatorSettings {
    /// Weights `W = diag(w)` of `[F_x, F_y, N]` in the least-squares fit `(E u - F)^T W
    /// (E u - F)` used when `E` is rank-deficient (1/N^2, 1/N^2, 1/(N m)^2). They do not
    /// change the result when every component can be met.
    pub wrench_weights: [f64; 3],
    /// Singular values of `W^1/2 E` below this fraction of the largest count as zero (the
    /// layout then has fewer than three independent wrench directions).
    pub rank_tolerance: f64,
}

impl Default for AllocatorSettings {
    fn default() -> Self {
        Self {
            wrench_weights: [1.0, 1.0, 1.0],
            rank_tolerance: 1e-6,
        }
    }
}

impl Validate for AllocatorSettings {
    fn validate(&self) -> Result<(), RangeError> {
        for (i, w) in self.wrench_weights.iter().enumerate() {
            check_positive(&format!("wrench_weights[{i}]"), *w)?;
        }
        check_range("rank_tolerance", self.rank_tolerance, 1e-15, 0.1)
    }
}

/// A precomputed allocator for one layout and one set of thruster limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Allocator {
    e: Matrix3x4<f64>,
    /// `(W^1/2 E)^+ W^1/2`: the weighted minimum-norm least-squares inverse, equal to the
    /// paper's `E^T (E E^T)^-1` when `E` has rank 3.
    pinv: Matrix4x3<f64>,
    /// Orthonormal basis of the null space of `E` (first `null_dim` entries).
    null_basis: [Vector4<f64>; 4],
    null_dim: usize,
    max_forward_n: f64,
    max_reverse_n: f64,
    settings: AllocatorSettings,
}

impl Allocator {
    /// Builds the allocator for a layout, using the cross-product mapping matrix
    /// ([`ThrusterLayout::mapping_matrix`]).
    ///
    /// # Errors
    /// [`AllocationError::Settings`] for out-of-range limits or settings.
    pub fn new(
        layout: &ThrusterLayout,
        limits: &ThrusterParams,
        settings: &AllocatorSettings,
    ) -> Result<Self, AllocationError> {
        Self::from_matrix(&layout.mapping_matrix(), limits, settings)
    }

    /// Builds the allocator for any mapping matrix `E` (for example the paper's printed one,
    /// [`crate::control::allocation::paper_mapping_matrix`]).
    ///
    /// # Errors
    /// [`AllocationError::Settings`] for out-of-range limits or settings, or for a matrix with
    /// a non-finite entry.
    pub fn from_matrix(
        e: &Matrix3x4<f64>,
        limits: &ThrusterParams,
        settings: &AllocatorSettings,
    ) -> Result<Self, AllocationError> {
        limits.validate().map_err(|e| e.within("thruster"))?;
        settings.validate()?;
        let mut allocator = Self {
            e: Matrix3x4::zeros(),
            pinv: Matrix4x3::zeros(),
            null_basis: [Vector4::zeros(); 4],
            null_dim: 0,
            max_forward_n: limits.max_forward_n,
            max_reverse_n: limits.max_reverse_n,
            settings: settings.clone(),
        };
        allocator.set_matrix(e)?;
        Ok(allocator)
    }

    /// Replaces the layout (a new posture) in place: the thruster limits and settings stay,
    /// the decomposition is redone for the new mapping matrix. The result is the allocator
    /// [`Allocator::new`] would build for `layout`.
    ///
    /// # Errors
    /// As [`Allocator::set_matrix`]; the allocator is then unchanged.
    pub fn set_layout(&mut self, layout: &ThrusterLayout) -> Result<(), AllocationError> {
        self.set_matrix(&layout.mapping_matrix())
    }

    /// Replaces the mapping matrix `E` in place (see [`Allocator::set_layout`]).
    ///
    /// # Errors
    /// [`AllocationError::Settings`] for a matrix with a non-finite entry or one that cannot
    /// be decomposed; the allocator is then unchanged.
    pub fn set_matrix(&mut self, e: &Matrix3x4<f64>) -> Result<(), AllocationError> {
        if let Some(bad) = e.iter().find(|v| !v.is_finite()) {
            return Err(RangeError::new("mapping_matrix", bad, "finite entries").into());
        }
        let settings = &self.settings;
        let sqrt_w = Vector3::from(settings.wrench_weights).map(f64::sqrt);
        // Pad W^1/2 E with a zero row so that the SVD of the square matrix yields a full
        // orthonormal basis of R^4, null space included.
        let mut padded = Matrix4::zeros();
        for r in 0..3 {
            for c in 0..4 {
                padded[(r, c)] = sqrt_w[r] * e[(r, c)];
            }
        }
        let svd = padded.svd(true, true);
        let (u, v_t) = match (svd.u, svd.v_t) {
            (Some(u), Some(v_t)) => (u, v_t),
            // svd(true, true) always fills both; keep a typed error rather than a panic.
            _ => {
                return Err(RangeError::new("mapping_matrix", "?", "a decomposable matrix").into())
            }
        };
        let sigma_max = svd.singular_values.max();
        let threshold = settings.rank_tolerance * sigma_max;
        let mut pinv_padded = Matrix4::zeros();
        let mut null_basis = [Vector4::zeros(); 4];
        let mut null_dim = 0;
        for i in 0..4 {
            let sigma = svd.singular_values[i];
            let v_i: Vector4<f64> = v_t.row(i).transpose();
            if sigma > threshold && sigma > 0.0 {
                pinv_padded += v_i * u.column(i).transpose() / sigma;
            } else {
                null_basis[null_dim] = v_i;
                null_dim += 1;
            }
        }
        let mut pinv = Matrix4x3::zeros();
        for r in 0..4 {
            for c in 0..3 {
                pinv[(r, c)] = pinv_padded[(r, c)] * sqrt_w[c];
            }
        }
        self.e = *e;
        self.pinv = pinv;
        self.null_basis = null_basis;
        self.null_dim = null_dim;
        Ok(())
    }

    /// The mapping matrix `E`.
    pub fn matrix(&self) -> &Matrix3x4<f64> {
        &self.e
    }

    /// The weighted pseudo-inverse `(W^1/2 E)^+ W^1/2` (4x3).
    pub fn pseudo_inverse_matrix(&self) -> &Matrix4x3<f64> {
        &self.pinv
    }

    /// Rank of `E`: 3 for a fully-actuated layout, 2 in the underactuated mode.
    pub fn rank(&self) -> usize {
        4 - self.null_dim
    }

    /// Orthonormal basis of the null space of `E` (thrust patterns that produce no wrench).
    pub fn null_space(&self) -> &[Vector4<f64>] {
        &self.null_basis[..self.null_dim]
    }

    /// The paper's allocation `u = E^T (E E^T)^-1 F`, without limits; for a rank-deficient `E`
    /// the weighted minimum-norm least-squares solution. May exceed the thrust limits.
    ///
    /// # Errors
    /// [`AllocationError::NonFiniteWrench`].
    pub fn pseudo_inverse(&self, wrench: &Vector3<f64>) -> Result<Allocation, AllocationError> {
        check_wrench(wrench)?;
        let u = self.pinv * wrench;
        Ok(self.finish(wrench, u, 1.0, false, AllocationMethod::PseudoInverse))
    }

    /// The pseudo-inverse scaled uniformly so that the largest limit-normalised thrust is at
    /// most 1: the wrench direction is kept and its magnitude reduced as little as the
    /// pseudo-inverse thrust pattern allows.
    ///
    /// # Errors
    /// [`AllocationError::NonFiniteWrench`].
    pub fn scaled_pseudo_inverse(
        &self,
        wrench: &Vector3<f64>,
    ) -> Result<Allocation, AllocationError> {
        check_wrench(wrench)?;
        let u = self.pinv * wrench;
        Ok(self.scale_into_limits(wrench, u, AllocationMethod::ScaledPseudoInverse))
    }

    /// The minimum-peak-thrust allocation: among all `u = u_pinv + N t` that produce the
    /// (least-squares best) wrench, the one minimising the largest limit-normalised thrust
    /// `max_j h_j(u_j)` (`h_j(x) = x / f_fwd` for `x >= 0`, `-x / f_rev` otherwise), scaled
    /// uniformly if that peak still exceeds 1.
    ///
    /// The objective is the maximum of eight affine functions of `t` (two per thruster), a
    /// convex piecewise-linear function that grows in every direction of the null space, so
    /// its minimum lies at a vertex where `dim t + 1` of the lines meet. The vertices are
    /// enumerated and the lowest feasible one taken: an exact solution of the small linear
    /// programme, not a search. Because the peak is positively homogeneous in `F`, this also
    /// gives the largest achievable multiple of `F`'s direction, so it never delivers less
    /// wrench than [`Allocator::scaled_pseudo_inverse`] (in the fully-actuated mode up to
    /// 1.5 times as much).
    ///
    /// # Errors
    /// [`AllocationError::NonFiniteWrench`].
    pub fn min_peak(&self, wrench: &Vector3<f64>) -> Result<Allocation, AllocationError> {
        check_wrench(wrench)?;
        let u0 = self.pinv * wrench;
        let u = if self.null_dim == 4 {
            // E = 0: nothing to allocate, and zero thrust has the smallest peak.
            Vector4::zeros()
        } else {
            u0 + self.best_null_offset(&u0)
        };
        Ok(self.scale_into_limits(wrench, u, AllocationMethod::MinPeak))
    }

    /// The largest limit-normalised thrust over the null-space offsets, minimised exactly by
    /// vertex enumeration; returns the offset `N t`.
    fn best_null_offset(&self, u0: &Vector4<f64>) -> Vector4<f64> {
        let k = self.null_dim;
        if k == 0 {
            return Vector4::zeros();
        }
        // Lines i = 2j (forward) and 2j+1 (reverse): value a_i + b_i . t.
        let mut a = [0.0; 8];
        let mut b = [[0.0; 4]; 8];
        for j in 0..4 {
            let inv = [1.0 / self.max_forward_n, -1.0 / self.max_reverse_n];
            for (side, s) in inv.iter().enumerate() {
                let i = 2 * j + side;
                a[i] = s * u0[j];
                for (d, n) in self.null_space().iter().enumerate() {
                    b[i][d] = s * n[j];
                }
            }
        }
        let scale = a.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        let tol = 1e-10 * scale;
        let mut best: Option<(f64, [f64; 4])> = None;
        for mask in 0u32..256 {
            if mask.count_ones() as usize != k + 1 {
                continue;
            }
            // Unknowns [t_1..t_k, s]: b_i . t - s = -a_i for each chosen line.
            let mut m = [[0.0; 5]; 5];
            let mut rhs = [0.0; 5];
            let mut row = 0;
            for i in 0..8 {
                if mask & (1 << i) != 0 {
                    m[row][..k].copy_from_slice(&b[i][..k]);
                    m[row][k] = -1.0;
                    rhs[row] = -a[i];
                    row += 1;
                }
            }
            let Some(x) = solve_small(&mut m, &mut rhs, k + 1) else {
                continue;
            };
            let s = x[k];
            if best.is_some_and(|(bs, _)| s >= bs) {
                continue;
            }
            let feasible = (0..8).all(|i| {
                let v = a[i] + (0..k).map(|d| b[i][d] * x[d]).sum::<f64>();
                v <= s + tol
            });
            if feasible {
                let mut t = [0.0; 4];
                t[..k].copy_from_slice(&x[..k]);
                best = Some((s, t));
            }
        }
        let t = best.map(|(_, t)| t).unwrap_or([0.0; 4]);
        let mut offset = Vector4::zeros();
        for (d, n) in self.null_space().iter().enumerate() {
            offset += t[d] * n;
        }
        offset
    }

    fn scale_into_limits(
        &self,
        wrench: &Vector3<f64>,
        u: Vector4<f64>,
        method: AllocationMethod,
    ) -> Allocation {
        let peak = peak_ratio(&u.into(), self.max_forward_n, self.max_reverse_n);
        if peak > 1.0 {
            let scale = 1.0 / peak;
            self.finish(wrench, u * scale, scale, true, method)
        } else {
            self.finish(wrench, u, 1.0, false, method)
        }
    }

    fn finish(
        &self,
        wrench: &Vector3<f64>,
        u: Vector4<f64>,
        scale: f64,
        saturated: bool,
        method: AllocationMethod,
    ) -> Allocation {
        let achieved = self.e * u;
        let thrust_n: [f64; 4] = u.into();
        Allocation {
            thrust_n,
            achieved,
            unmet: wrench - achieved,
            saturated,
            scale,
            peak_ratio: peak_ratio(&thrust_n, self.max_forward_n, self.max_reverse_n),
            method,
            status: SolveStatus::Exact,
            iterations: 0,
        }
    }
}

/// Solves the leading `n x n` system `m x = rhs` by Gaussian elimination with partial
/// pivoting; `None` when it is (numerically) singular.
fn solve_small(m: &mut [[f64; 5]; 5], rhs: &mut [f64; 5], n: usize) -> Option<[f64; 5]> {
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[pivot][col].abs() < 1e-12 {
            return None;
        }
        m.swap(col, pivot);
        rhs.swap(col, pivot);
        let pivot_row = m[col];
        for r in col + 1..n {
            let f = m[r][col] / pivot_row[col];
            for (x, p) in m[r][col..n].iter_mut().zip(&pivot_row[col..n]) {
                *x -= f * p;
            }
            rhs[r] -= f * rhs[col];
        }
    }
    let mut x = [0.0; 5];
    for r in (0..n).rev() {
        let tail: f64 = (r + 1..n).map(|c| m[r][c] * x[c]).sum();
        x[r] = (rhs[r] - tail) / m[r][r];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Posture, PropulsionGeometry};

    fn fully() -> Allocator {
        let layout = ThrusterLayout::paper(&PropulsionGeometry::default(), &Posture::default());
        Allocator::new(&layout, &ThrusterParams::default(), &Default::default()).unwrap()
    }

    #[test]
    fn pinv_matches_the_printed_formula_when_rank_3() {
        let a = fully();
        let e = *a.matrix();
        let printed = e.transpose() * (e * e.transpose()).try_inverse().unwrap();
        assert!((printed - a.pseudo_inverse_matrix()).abs().max() < 1e-12);
        assert_eq!(a.rank(), 3);
        let n = a.null_space()[0];
        assert!((e * n).norm() < 1e-12);
        // The null direction is [1, 1, -1, -1] / 2 up to sign.
        assert!((n.x.abs() - 0.5).abs() < 1e-12 && (n.x * n.z + 0.25).abs() < 1e-12);
    }

    #[test]
    fn solve_small_solves_and_rejects_singular() {
        let mut m = [[0.0; 5]; 5];
        m[0][..2].copy_from_slice(&[0.0, 2.0]);
        m[1][..2].copy_from_slice(&[3.0, 1.0]);
        let mut rhs = [4.0, 5.0, 0.0, 0.0, 0.0];
        let x = solve_small(&mut m, &mut rhs, 2).unwrap();
        assert!((x[0] - 1.0).abs() < 1e-15 && (x[1] - 2.0).abs() < 1e-15);
        let mut m = [[1.0; 5]; 5];
        assert!(solve_small(&mut m, &mut [1.0; 5], 2).is_none());
    }

    #[test]
    fn a_layout_set_in_place_is_the_allocator_built_for_it() {
        let g = PropulsionGeometry::default();
        let under = ThrusterLayout::paper(&g, &Posture::underactuated(&g.zeta_rad));
        let fresh =
            Allocator::new(&under, &ThrusterParams::default(), &Default::default()).unwrap();
        let mut a = fully();
        a.set_layout(&under).unwrap();
        assert_eq!(a, fresh);
        // The underactuated layout really is another allocator: fewer wrench directions.
        assert_ne!(a, fully());
        assert_eq!(a.rank(), 2);
        // A matrix that cannot be an allocation is refused and the allocator kept.
        let mut bad = *fully().matrix();
        bad[(2, 1)] = f64::NAN;
        let err = a.set_matrix(&bad).unwrap_err();
        assert!(matches!(err, AllocationError::Settings(_)), "{err:?}");
        assert_eq!(a, fresh);
    }

    #[test]
    fn non_finite_wrench_is_an_error() {
        let err = fully()
            .min_peak(&Vector3::new(1.0, f64::NAN, 0.0))
            .unwrap_err();
        assert!(matches!(err, AllocationError::NonFiniteWrench { .. }));
    }
}
