//! Vehicle parameters and the small geometric types every other module shares.
//!
//! [`vehicle::VehicleParams`] holds every number the paper gives about the QuadBoat, with the
//! paper's values as defaults, and loads from YAML (`vehicles/quadboat.yaml`). [`pose`] holds
//! planar poses and twists; [`leg`] the leg geometry (D-H table), joint limits and postures;
//! [`thruster`] the thruster and propulsion-geometry parameters.

pub mod hydro;
pub mod leg;
pub mod pose;
pub mod thruster;
pub mod time;
pub mod vehicle;

pub use hydro::HydroParams;
pub use leg::{BodyGeometry, HullGeometry, JointLimits, LegGeometry, LegJoints, Posture};
pub use pose::{wrap_angle, Pose2, Twist2};
pub use thruster::{PropulsionGeometry, PwmParams, ThrusterParams};
pub use time::{Period, SimTime};
pub use vehicle::{ActuatorParams, VehicleParams};
