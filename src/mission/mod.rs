//! Missions: the YAML schema ([`spec`]), the run loop that sequences the steps in the
//! simulator ([`runner`]), and the simulator-free settle criterion it uses ([`settle`]).

pub mod report;
pub mod runner;
pub mod settle;
pub mod spec;
pub mod vision;
