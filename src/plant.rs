//! The boundary between the vehicle's software and its body.
//!
//! Mission, perception and control code talk to a [`Plant`]: they read [`Sensors`] and send
//! [`Commands`], and the plant moves on in time. The built-in simulator
//! ([`crate::sim::plant::SimPlant`]) is one implementation; a hardware backend that talks to the
//! thruster regulators and joint controllers is another, without touching mission or control.

use crate::model::{LegJoints, Pose2, Posture, SimTime};

/// What the vehicle's sensors report at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensors {
    /// When the readings were taken.
    pub time: SimTime,
    /// The pose fix (motion capture or GPS), when one is available at this instant.
    pub pose_fix: Option<Pose2>,
    /// The joint encoders.
    pub joints: Posture,
}

/// How the thrusters are commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ThrusterCommand {
    /// PWM duty cycles in percent, as the regulators take them (6.1 % .. 8.8 %).
    DutyPct([f64; 4]),
    /// Forces in newtons (positive forward), for plants that map them themselves.
    ThrustN([f64; 4]),
}

/// The commands held by the actuators until the next ones arrive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Commands {
    /// Thruster commands.
    pub thrusters: ThrusterCommand,
    /// Commanded joint rates, rad/s, per leg in HEE, HFE, KFE, AEE order.
    pub joint_rates: [LegJoints; 4],
}

impl Commands {
    /// All thrusters at zero, all joints still: the safe command.
    pub fn stop() -> Self {
        Self {
            thrusters: ThrusterCommand::ThrustN([0.0; 4]),
            joint_rates: [LegJoints::default(); 4],
        }
    }
}

/// An error from a plant.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// Time may only move forward.
    #[error("cannot advance from {now} back to {requested}")]
    TimeBackwards {
        /// The plant's time.
        now: SimTime,
        /// The requested time.
        requested: SimTime,
    },
    /// The vehicle's state became non-finite (a diverging simulation).
    #[error("the vehicle state became non-finite at {time}: {what}")]
    NonFinite {
        /// When.
        time: SimTime,
        /// Which quantity.
        what: String,
    },
}

/// A vehicle body: simulated or real.
pub trait Plant {
    /// The plant's current time.
    fn time(&self) -> SimTime;

    /// Reads the sensors now.
    fn sense(&mut self) -> Sensors;

    /// Sets the commands; they are held until the next call.
    fn actuate(&mut self, commands: &Commands);

    /// Moves on to time `t` (a simulator integrates; hardware waits).
    ///
    /// # Errors
    /// [`PlantError`] when `t` is in the past or the plant fails.
    fn advance_to(&mut self, t: SimTime) -> Result<(), PlantError>;
}
