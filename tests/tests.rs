//! Integration tests, compiled as one binary.

mod allocation;
mod kinematics;
mod mpc;
mod perception;
