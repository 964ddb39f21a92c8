//! Missions: the YAML schema ([`spec`]), and the run loop that sequences the steps in the
//! simulator ([`runner`]).

pub mod report;
pub mod runner;
pub mod spec;
pub mod vision;
