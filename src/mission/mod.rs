//! Missions: the YAML schema ([`spec`]), and the run loop that sequences the steps in the
//! simulator ([`runner`]).

pub mod spec;
