//! Thrust allocation: from a body-frame wrench demand `F = [F_x, F_y, N]` to the four thruster
//! forces `u = [f_1..f_4]`, and from thrust to the PWM duty cycle of each regulator.
//!
//! This module owns the propulsion model of the paper (section "Propulsion Model",
//! `F = E u`) and every way of inverting it:
//! - [`layout`]: hull positions and thrust directions ([`ThrusterLayout`]) and the mapping
//!   matrix `E`, built from the cross product `r_j x d_j` (the paper's printed moment arm is
//!   kept for comparison).
//! - [`solve`]: the closed-form allocators on a precomputed [`Allocator`]: the paper's
//!   pseudo-inverse `u = E^T (E E^T)^-1 F`, its uniformly scaled version that respects the
//!   thrust limits, and the exact minimum-peak-thrust allocation over the null space of `E`.
//! - [`qp`]: a box-constrained weighted least-squares allocation solved with Clarabel, with
//!   the solver kept between calls.
//! - [`envelope`]: the largest pure surge, sway and yaw a layout can produce within the limits.
//! - [`pwm`]: the thrust to duty-cycle curve of the thruster regulators and its inverse.
//!
//! Rank-deficient layouts (the underactuated mode, every hull fore-aft) are allowed
//! everywhere: the allocators then return the best achievable wrench in the weighted
//! least-squares sense and report the rest as [`Allocation::unmet`].

pub mod envelope;
pub mod layout;
pub mod pwm;
pub mod qp;
pub mod solve;

pub use envelope::{ModeEnvelopes, ThrustEnvelope};
pub use layout::{paper_mapping_matrix, paper_moment_arms_m, ThrusterLayout};
pub use pwm::{duty_from_thrust, thrust_from_duty};
pub use qp::{QpAllocator, QpSettings};
pub use solve::{Allocator, AllocatorSettings};

use crate::config::RangeError;
use nalgebra::Vector3;

/// Errors of the allocation module.
#[derive(Debug, thiserror::Error)]
pub enum AllocationError {
    /// A hull position or thrust direction is NaN or infinite.
    #[error("thruster layout: `{field}` of hull {hull} is {value}, expected a finite number")]
    NonFiniteLayout {
        /// Hull index 0..3 (the paper's leg `j - 1`).
        hull: usize,
        /// Which coordinate.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The wrench demand has a NaN or infinite component.
    #[error("wrench demand [{}, {}, {}] is not finite", wrench[0], wrench[1], wrench[2])]
    NonFiniteWrench {
        /// The demand `[F_x N, F_y N, N N m]`.
        wrench: [f64; 3],
    },
    /// Thruster limits or allocator settings out of range.
    #[error("allocation settings: {0}")]
    Settings(#[from] RangeError),
    /// Clarabel refused to set up the allocation QP.
    #[error("cannot build the allocation QP: {reason}")]
    QpBuild {
        /// Clarabel's message.
        reason: String,
    },
    /// Clarabel refused an in-place data update of the allocation QP.
    #[error("cannot update the allocation QP in place ({what}): {reason}")]
    QpUpdate {
        /// Which data (`P`, `q`, `b`).
        what: &'static str,
        /// Clarabel's message.
        reason: String,
    },
}

/// Which allocator produced an [`Allocation`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AllocationMethod {
    /// The paper's unsaturated pseudo-inverse.
    PseudoInverse,
    /// The pseudo-inverse scaled uniformly into the thrust limits.
    ScaledPseudoInverse,
    /// The exact minimum-peak-thrust solution, scaled if still infeasible.
    MinPeak,
    /// The Clarabel box-constrained QP.
    Qp,
}

/// How the thrusts were obtained.
#[derive(Debug, Clone, PartialEq)]
pub enum SolveStatus {
    /// A closed-form or exact finite computation: always succeeds.
    Exact,
    /// The QP solver converged.
    Solved,
    /// The QP solver stopped with reduced accuracy; the thrusts are usable.
    ReducedAccuracy,
    /// The QP solver did not converge; the thrusts are zero (the safe command).
    NotConverged {
        /// Clarabel's status, as text.
        reason: String,
    },
}

/// The result of one allocation.
#[derive(Debug, Clone, PartialEq)]
pub struct Allocation {
    /// Thruster forces `f_1..f_4`, newtons (positive: forward along the hull).
    pub thrust_n: [f64; 4],
    /// The wrench these forces produce, `E u`: `[F_x N, F_y N, N N m]`.
    pub achieved: Vector3<f64>,
    /// What was asked for and not produced, `F - E u`.
    pub unmet: Vector3<f64>,
    /// True when the thrust limits changed the result (a thrust was scaled or held at a limit).
    pub saturated: bool,
    /// Uniform scale applied to reach the limits (1 when none was needed).
    pub scale: f64,
    /// Largest limit-normalised thrust, `max_j f_j / f_fwd` or `|f_j| / f_rev`: at most 1 for
    /// every method that respects the limits.
    pub peak_ratio: f64,
    /// Which allocator ran.
    pub method: AllocationMethod,
    /// How the thrusts were obtained.
    pub status: SolveStatus,
    /// Solver iterations (0 for the closed-form methods).
    pub iterations: u32,
}

/// Largest limit-normalised thrust of `u`: forward thrust over the forward limit, reverse
/// over the reverse limit.
pub(crate) fn peak_ratio(u: &[f64; 4], max_forward_n: f64, max_reverse_n: f64) -> f64 {
    u.iter()
        .map(|&f| {
            if f >= 0.0 {
                f / max_forward_n
            } else {
                -f / max_reverse_n
            }
        })
        .fold(0.0, f64::max)
}

/// Checks that a wrench demand is finite.
pub(crate) fn check_wrench(wrench: &Vector3<f64>) -> Result<(), AllocationError> {
    if wrench.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(AllocationError::NonFiniteWrench {
            wrench: [wrench.x, wrench.y, wrench.z],
        })
    }
}
