//! The box-constrained least-squares allocation, solved with Clarabel.
//!
//! `minimise (E u - F)^T W (E u - F) + lambda |u|^2  subject to  -f_rev <= u_j <= f_fwd`.
//!
//! Unlike the scaled allocators, this one does not keep the wrench direction when the demand
//! is out of reach: it trades the components by their weights `W`, and `lambda` (small)
//! picks the least-effort solution among equally good ones. In Clarabel's form
//! `min 1/2 u^T P u + q^T u, A u + s = b, s >= 0`: `P = 2 (E^T W E + lambda I)` (upper
//! triangle, all 10 entries kept as structural entries), `q = -2 E^T W F`, `A = [I; -I]`,
//! `b = [f_fwd; f_rev]`.
//!
//! The solver is built once; [`QpAllocator::allocate`] updates `q` in place and
//! [`QpAllocator::set_layout`] updates `P` in place, which Clarabel allows because presolve is
//! off and structural zeros are kept (`presolve_enable = false`,
//! `input_sparse_dropzeros = false`).

use crate::config::{check_non_negative, check_positive, check_range, RangeError, Validate};
use crate::control::allocation::{
    check_wrench, peak_ratio, Allocation, AllocationError, AllocationMethod, SolveStatus,
    ThrusterLayout,
};
use crate::model::ThrusterParams;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{Matrix3, Matrix3x4, Matrix4, Vector3, Vector4};
use serde::{Deserialize, Serialize};

/// Settings of the QP allocator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QpSettings {
    /// Weights `W = diag(w)` of the wrench error `[F_x, F_y, N]` (1/N^2, 1/N^2, 1/(N m)^2).
    pub wrench_weights: [f64; 3],
    /// `lambda`: weight of the thrust effort `|u|^2`, 1/N^2 relative to the wrench weights.
    /// Keep it small: it biases a feasible demand by roughly `lambda / w` relative.
    pub effort_weight: f64,
    /// Interior-point iteration limit (no time limit, so results do not depend on the machine).
    pub max_iter: u32,
    /// Clarabel's absolute and relative gap and feasibility tolerance.
    pub tolerance: f64,
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            wrench_weights: [1.0, 1.0, 1.0],
            effort_weight: 1e-6,
            max_iter: 50,
            tolerance: 1e-9,
        }
    }
}

impl Validate for QpSettings {
    fn validate(&self) -> Result<(), RangeError> {
        for (i, w) in self.wrench_weights.iter().enumerate() {
            check_positive(&format!("wrench_weights[{i}]"), *w)?;
        }
        check_non_negative("effort_weight", self.effort_weight)?;
        check_range("max_iter", f64::from(self.max_iter), 1.0, 10_000.0)?;
        check_range("tolerance", self.tolerance, 1e-14, 1e-2)
    }
}

/// A Clarabel solver for the allocation QP, kept between calls.
pub struct QpAllocator {
    solver: DefaultSolver<f64>,
    e: Matrix3x4<f64>,
    weights: Matrix3<f64>,
    max_forward_n: f64,
    max_reverse_n: f64,
    effort_weight: f64,
    /// `q` of the last call, kept to update Clarabel without allocating.
    q_buffer: Vec<f64>,
}

impl std::fmt::Debug for QpAllocator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QpAllocator")
            .field("e", &self.e)
            .field("weights", &self.weights)
            .field("max_forward_n", &self.max_forward_n)
            .field("max_reverse_n", &self.max_reverse_n)
            .field("effort_weight", &self.effort_weight)
            .finish_non_exhaustive()
    }
}

/// Column-major upper triangle of a symmetric 4x4 matrix: the `nzval` order of the CSC `P`.
fn upper_triangle(m: &Matrix4<f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(10);
    for c in 0..4 {
        for r in 0..=c {
            v.push(m[(r, c)]);
        }
    }
    v
}

impl QpAllocator {
    /// Builds the QP and its solver for a layout and limits.
    ///
    /// # Errors
    /// [`AllocationError::Settings`] for out-of-range limits or settings,
    /// [`AllocationError::QpBuild`] if Clarabel rejects the problem.
    pub fn new(
        layout: &ThrusterLayout,
        limits: &ThrusterParams,
        settings: &QpSettings,
    ) -> Result<Self, AllocationError> {
        Self::from_matrix(&layout.mapping_matrix(), limits, settings)
    }

    /// Builds the QP for any mapping matrix `E`.
    ///
    /// # Errors
    /// As [`QpAllocator::new`], and [`AllocationError::Settings`] for a non-finite `E`.
    pub fn from_matrix(
        e: &Matrix3x4<f64>,
        limits: &ThrusterParams,
        settings: &QpSettings,
    ) -> Result<Self, AllocationError> {
        limits.validate().map_err(|e| e.within("thruster"))?;
        settings.validate()?;
        check_matrix(e)?;
        let weights = Matrix3::from_diagonal(&Vector3::from(settings.wrench_weights));
        let p_dense = hessian(e, &weights, settings.effort_weight);
        let mut colptr = vec![0usize];
        let mut rowval = Vec::with_capacity(10);
        for c in 0..4 {
            for r in 0..=c {
                rowval.push(r);
            }
            colptr.push(rowval.len());
        }
        let p = CscMatrix::new(4, 4, colptr, rowval, upper_triangle(&p_dense));
        // A = [I; -I]: column j has +1 in row j and -1 in row 4 + j.
        let a = CscMatrix::new(
            8,
            4,
            vec![0, 2, 4, 6, 8],
            vec![0, 4, 1, 5, 2, 6, 3, 7],
            vec![1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0],
        );
        let b = [
            [limits.max_forward_n; 4].as_slice(),
            [limits.max_reverse_n; 4].as_slice(),
        ]
        .concat();
        let q = vec![0.0; 4];
        let cones = [SupportedConeT::NonnegativeConeT(8)];
        let clarabel_settings: DefaultSettings<f64> = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(settings.max_iter)
            .tol_gap_abs(settings.tolerance)
            .tol_gap_rel(settings.tolerance)
            .tol_feas(settings.tolerance)
            .build()
            .map_err(|e| AllocationError::QpBuild {
                reason: e.to_string(),
            })?;
        let solver =
            DefaultSolver::new(&p, &q, &a, &b, &cones, clarabel_settings).map_err(|e| {
                AllocationError::QpBuild {
                    reason: e.to_string(),
                }
            })?;
        Ok(Self {
            solver,
            e: *e,
            weights,
            max_forward_n: limits.max_forward_n,
            max_reverse_n: limits.max_reverse_n,
            effort_weight: settings.effort_weight,
            q_buffer: q,
        })
    }

    /// Replaces the layout (new posture) by updating `P` in place; the solver is not rebuilt.
    ///
    /// # Errors
    /// [`AllocationError::Settings`] for a non-finite `E`, [`AllocationError::QpUpdate`] if
    /// Clarabel refuses the update.
    pub fn set_layout(&mut self, layout: &ThrusterLayout) -> Result<(), AllocationError> {
        self.set_matrix(&layout.mapping_matrix())
    }

    /// Replaces the mapping matrix `E` by updating `P` in place.
    ///
    /// # Errors
    /// As [`QpAllocator::set_layout`].
    pub fn set_matrix(&mut self, e: &Matrix3x4<f64>) -> Result<(), AllocationError> {
        check_matrix(e)?;
        let p = upper_triangle(&hessian(e, &self.weights, self.effort_weight));
        self.solver
            .update_P(&p)
            .map_err(|err| AllocationError::QpUpdate {
                what: "P",
                reason: err.to_string(),
            })?;
        self.e = *e;
        Ok(())
    }

    /// The current mapping matrix.
    pub fn matrix(&self) -> &Matrix3x4<f64> {
        &self.e
    }

    /// Solves the QP for one wrench demand. A solver that does not converge is reported in
    /// [`Allocation::status`] with zero thrust (the safe command), not as an error.
    ///
    /// # Errors
    /// [`AllocationError::NonFiniteWrench`], or [`AllocationError::QpUpdate`] if Clarabel
    /// refuses the in-place update of `q`.
    pub fn allocate(&mut self, wrench: &Vector3<f64>) -> Result<Allocation, AllocationError> {
        check_wrench(wrench)?;
        let q = -2.0 * self.e.transpose() * self.weights * wrench;
        self.q_buffer.copy_from_slice(q.as_slice());
        self.solver
            .update_q(&self.q_buffer)
            .map_err(|err| AllocationError::QpUpdate {
                what: "q",
                reason: err.to_string(),
            })?;
        self.solver.solve();
        let solution = &self.solver.solution;
        let status = match solution.status {
            SolverStatus::Solved => SolveStatus::Solved,
            SolverStatus::AlmostSolved => SolveStatus::ReducedAccuracy,
            other => SolveStatus::NotConverged {
                reason: format!("{other:?}"),
            },
        };
        let u = match status {
            SolveStatus::NotConverged { .. } => Vector4::zeros(),
            // Interior-point iterates sit strictly inside the box up to the tolerance: clip
            // so that the reported thrusts never exceed the limits.
            _ => Vector4::from_iterator(solution.x.iter().copied())
                .map(|v| v.clamp(-self.max_reverse_n, self.max_forward_n)),
        };
        let achieved = self.e * u;
        let thrust_n: [f64; 4] = u.into();
        let peak = peak_ratio(&thrust_n, self.max_forward_n, self.max_reverse_n);
        Ok(Allocation {
            thrust_n,
            achieved,
            unmet: wrench - achieved,
            saturated: peak > 1.0 - 1e-6,
            scale: 1.0,
            peak_ratio: peak,
            method: AllocationMethod::Qp,
            status,
            iterations: solution.iterations,
        })
    }
}

fn hessian(e: &Matrix3x4<f64>, weights: &Matrix3<f64>, effort_weight: f64) -> Matrix4<f64> {
    2.0 * (e.transpose() * weights * e + effort_weight * Matrix4::identity())
}

fn check_matrix(e: &Matrix3x4<f64>) -> Result<(), AllocationError> {
    match e.iter().find(|v| !v.is_finite()) {
        Some(bad) => Err(RangeError::new("mapping_matrix", bad, "finite entries").into()),
        None => Ok(()),
    }
}
