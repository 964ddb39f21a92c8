//! Subcommands, one file each; no logic beyond argument handling and printing.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

pub mod check;
pub mod detect;
pub mod eval;
pub mod output;
pub mod progress;
pub mod record;
pub mod replay;
pub mod run;
pub mod sim;
pub mod vehicle;

/// Exit status for bad input (unreadable or invalid files, bad arguments).
pub const EXIT_BAD_INPUT: u8 = 2;

/// What `quadboat --version` prints after the name: the version in Cargo.toml and the git
/// commit the binary was built from (`unknown` outside a git checkout; see `build.rs`).
pub const VERSION: &str = quadboat::VERSION_LINE;

/// QuadBoat: mission engine, simulator and evaluation tools for a quadruped surface vehicle.
#[derive(Debug, Parser)]
#[command(name = "quadboat", version = VERSION, about)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a YAML mission in the simulator (or on a ROS 2 plant) and write its report.
    Run(run::RunArgs),
    /// Run a Monte Carlo campaign of a mission (or merge shard outputs, or rerun one trial).
    Eval(eval::EvalArgs),
    /// Validate mission files without running them.
    Check(check::CheckArgs),
    /// Print the vehicle's derived figures: leg reach, body heights, widths, thrust envelope.
    Vehicle(vehicle::VehicleArgs),
    /// Detect AprilTags in images; with a camera and tag size, also their poses.
    Detect(detect::DetectArgs),
    /// Rerun perception over a recorded dataset (folder, MCAP bag or video) and score it.
    Replay(replay::ReplayArgs),
    /// Run a mission with rendered perception and write its frames and ground truth as a
    /// dataset folder.
    Record(record::RecordArgs),
    /// The simulator as a process of its own: `sim serve` offers a mission's simulated boat
    /// over ROS 2 (Zenoh).
    Sim(sim::SimArgs),
}

/// Runs the parsed command.
pub fn execute(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Run(args) => args.execute(),
        Command::Eval(args) => args.execute(),
        Command::Check(args) => args.execute(),
        Command::Vehicle(args) => args.execute(),
        Command::Detect(args) => args.execute(),
        Command::Replay(args) => args.execute(),
        Command::Record(args) => args.execute(),
        Command::Sim(args) => args.execute(),
    }
}
