//! Helpers shared by the integration test modules: running the `quadboat` binary.

use std::path::Path;
use std::process::{Command, Output};

/// Runs the `quadboat` binary built for these tests with `args`, capturing its output.
pub fn quadboat(args: &[&str]) -> Output {
    quadboat_in(Path::new("."), args)
}

/// Runs the `quadboat` binary with `args` from the current directory `dir`.
pub fn quadboat_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadboat"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the quadboat binary runs")
}
