//! Integration tests, compiled as one binary.

mod allocation;
mod cli;
mod kinematics;
mod mission;
mod mpc;
mod perception;
mod sim;
mod telemetry;
