//! Control: from a goal to thruster and joint commands.
//!
//! - [`kinematics`]: leg forward and inverse kinematics from the paper's D-H chain, workspace
//!   sampling, and the posture figures (width, body heights) that decide which obstacles the
//!   vehicle can pass.
//! - [`allocation`]: thrust directions and moment arms from the joints, the mapping matrix
//!   `E`, and the saturating allocators.
//! - [`pid`]: discrete PID loops and the paper's gain tables.
//! - [`pose_history`]: the recent pose estimates, to place late sensor messages.
//! - [`mpc`]: the paper's error-model MPC, solved as a sparse QP with Clarabel.
//! - [`reference`](mod@reference): interim targets and time-parametrised reference trajectories.

pub mod allocation;
pub mod figures;
pub mod kinematics;
pub mod mpc;
pub mod pid;
pub mod pose_history;
pub mod posture;
pub mod reference;
pub mod velocity;
