//! The vehicle's derived figures, as `quadboat vehicle` reports them: leg reach, body lift,
//! width and height ranges from the leg kinematics, and the posture and thrust envelope of
//! each actuation mode, both for the real leg geometry and the paper's simplified model.

use crate::control::allocation::{AllocationError, ModeEnvelopes};
use crate::control::kinematics::{posture_figures, KinematicFigures, PostureFigures};
use crate::model::{Posture, VehicleParams};
use serde::Serialize;

/// One actuation mode's posture and thrust figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModeFigures {
    /// Width, heights and clearances in the mode's posture.
    pub posture: PostureFigures,
    /// Largest pure surge, sway and yaw demands with the real hull layout.
    pub envelope: crate::control::allocation::ThrustEnvelope,
    /// The same with the paper's simplified layout (`l_c + l_b = 0.637 m`).
    pub paper_envelope: crate::control::allocation::ThrustEnvelope,
}

/// Everything `quadboat vehicle` prints.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VehicleFigures {
    /// Reach, lift, width and height ranges over the joint box.
    pub kinematics: KinematicFigures,
    /// The fully-actuated (X) mode: every joint at zero.
    pub fully_actuated: ModeFigures,
    /// The underactuated mode: hulls turned fore-aft by their AEE joints.
    pub underactuated: ModeFigures,
}

impl VehicleFigures {
    /// Computes the figures of a vehicle (samples the joint box: about a second in release).
    ///
    /// # Errors
    /// [`AllocationError`] when the thruster limits are invalid.
    pub fn compute(params: &VehicleParams) -> Result<Self, AllocationError> {
        let real = ModeEnvelopes::kinematic(params)?;
        let paper = ModeEnvelopes::paper(&params.propulsion, &params.thruster)?;
        let zeta = &params.propulsion.zeta_rad;
        Ok(Self {
            kinematics: KinematicFigures::compute(params),
            fully_actuated: ModeFigures {
                posture: posture_figures(params, &Posture::fully_actuated()),
                envelope: real.fully_actuated,
                paper_envelope: paper.fully_actuated,
            },
            underactuated: ModeFigures {
                posture: posture_figures(params, &Posture::underactuated(zeta)),
                envelope: real.underactuated,
                paper_envelope: paper.underactuated,
            },
        })
    }
}
