//! Integration tests, compiled as one binary.

mod allocation;
mod bad_inputs;
#[path = "common/bags.rs"]
mod bags;
mod cli;
mod eval;
mod failsafe;
mod kinematics;
mod mcap_log;
mod mission;
mod missions_corpus;
mod mpc;
mod perception;
mod realism;
mod replay;
mod report_html;
mod rerun;
mod ros;
mod ros_msgs;
mod sim;
mod support;
mod telemetry;
