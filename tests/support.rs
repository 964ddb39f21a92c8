//! Helpers shared by the integration test modules: running the `quadboat` binary.

use std::process::{Command, Output};

/// Runs the `quadboat` binary built for these tests with `args`, capturing its output.
pub fn quadboat(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadboat"))
        .args(args)
        .output()
        .expect("the quadboat binary runs")
}
