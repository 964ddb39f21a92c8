//! Offline evaluation: Monte Carlo campaigns over a base mission ([`spec`]), their parameter
//! distributions and per-trial seeds ([`sample`]), running them in parallel with results
//! appended as trials finish ([`runner`]) as trial records ([`record`]), and their
//! statistics ([`stats`]) and reports ([`report`]); one writer per output folder
//! ([`lock`]); one trial rerun alone, reproducing its record ([`rerun`]).

pub mod lock;
pub mod record;
pub mod report;
pub mod rerun;
pub mod runner;
pub mod sample;
pub mod spec;
pub mod stats;
