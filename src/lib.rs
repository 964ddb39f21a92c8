//! # QuadBoat mission engine
//!
//! Software for the QuadBoat, a 25 kg quadruped surface vehicle with four outrigger hulls on
//! legs and one thruster per hull, plus the tools to run, replay and score its rescue missions
//! offline.
//!
//! ## Data flow of one tick
//! The run loop ([`mission::runner`]) talks to a [`plant::Plant`] only. `Plant::sense` gives
//! what the sensors measured since the last tick, each message stamped: the pose fix, the
//! joint encoders, a camera observation (a frame of pixels, or the tag corners a camera
//! found), the payload switch and the bump sensors. The failsafes ([`mission::failsafe`])
//! check each stream's age; [`perception::pipeline`] turns a camera observation into the
//! tracked tag's body-frame error and the filtered target; the current step
//! ([`mission::steps`]) chooses a motion and joint targets; the control stack
//! ([`mission::control_stack`]) turns them into thruster and joint commands (reference
//! interpolation, then [`control::mpc`], velocity [`control::pid`] and
//! [`control::allocation`]; leg [`control::kinematics`] and joint PID), and the plant applies
//! them. Each tick's telemetry row and events stream into a [`telemetry::TelemetrySink`] (the
//! run's files, memory, or nowhere), and the step metrics are gathered as they pass. The
//! plant's ground truth (`Plant::truth`, a simulator's) is read for the telemetry and the
//! report only.
//!
//! The simulator ([`sim`]) is one plant: [`sim::scenario`] reads its part of a mission file
//! (the simulated world and pose fix; the engine reads the rest, and knows the arena only by
//! the zones and tagged targets of [`arena`]), builds the plant and runs the mission;
//! [`plant::faults`] wraps any plant with sensor faults.
//!
//! ## Frames and units
//! SI units and radians everywhere inside the crate; only YAML fields named `*_deg` hold
//! degrees, converted at load time.
//! - Inertial frame `a`: x east, y north, z up.
//! - Body frame `b`: X forward, Y left, Z up, origin at the body centre (taken as the centre
//!   of mass, as in the paper).
//! - Leg frames `0^j` and `5^j`: the paper's D-H base and leg-end frames of leg `j`
//!   (`j = 1..4`, stored as index `0..3`), see [`control::kinematics`].
//!
//! Rigid transforms are named `T_<to>_<from>`, so `p_body = T_body_leg * p_leg`.
//!
//! The pose error model of the MPC (paper section "Movement Control") is
//! `eta_e = R(psi)^T (eta - eta_d)` with `eta = [x, y, psi]` in frame `a` and body velocity
//! `v = [u, v, omega]`.

#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod arena;
pub mod config;
pub mod control;
pub mod dataset;
pub mod eval;
pub mod mission;
pub mod model;
pub mod perception;
pub mod plant;
pub mod report;
pub mod ros;
pub mod sim;
pub mod telemetry;

/// The crate version (Cargo.toml).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git commit the crate was built from (`git rev-parse --short HEAD`, with `-dirty` when
/// tracked files differed from it; `unknown` outside a git checkout; see `build.rs`).
pub const GIT_COMMIT: &str = env!("QUADBOAT_GIT_COMMIT");

/// The version and commit as the reports and `quadboat --version` show them.
pub const VERSION_LINE: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    env!("QUADBOAT_GIT_COMMIT"),
    ")"
);
