//! Missions: the YAML schema ([`spec`]), the run loop that sequences the steps on any plant
//! ([`runner`]) with its parts (the engine's state [`engine`], the step kinds [`steps`], the
//! controllers [`control_stack`], the sensor failsafes [`failsafe`], the movement requests
//! [`motion`], the per-step metrics [`metrics`]), the simulator-free settle criterion
//! ([`settle`]) and the run's report ([`report`]).

pub mod control_stack;
pub mod engine;
pub mod failsafe;
pub mod metrics;
pub mod motion;
pub mod report;
pub mod runner;
pub mod settle;
pub mod spec;
pub mod steps;
