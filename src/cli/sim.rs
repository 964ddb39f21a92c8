//! `quadboat sim serve`: the built-in simulator as a process of its own behind ROS 2 topics
//! (module docs of `quadboat::ros::serve`).

use anyhow::Context;
use clap::{Args, Subcommand};
use quadboat::ros::serve::{serve, ServeOptions};
use quadboat::ros::spec::{RosSpec, ZenohMode};
use quadboat::sim::scenario::SimMission;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `quadboat sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: SimCommand,
}

/// The subcommands of `quadboat sim`.
#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// Serve a mission's simulated boat over ROS 2 (Zenoh) for `quadboat run --plant ros2`
    /// or any ROS node.
    Serve(ServeArgs),
}

/// Arguments of `quadboat sim serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// The mission file (YAML): its world, vehicle and `plant.ros2` names.
    pub mission: PathBuf,
    /// Seed, instead of the mission's.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Act as the Zenoh router (others connect to the listen endpoints, tcp/127.0.0.1:7447
    /// unless --listen says otherwise) instead of the mission's mode.
    #[arg(long)]
    pub router: bool,
    /// Listen on this endpoint (tcp/<address>:<port>) instead of the mission's; repeatable.
    #[arg(long)]
    pub listen: Vec<String>,
    /// Connect to this endpoint instead of the mission's; repeatable.
    #[arg(long)]
    pub connect: Vec<String>,
    /// Step by the wall clock instead of in lockstep with the engine's commands.
    #[arg(long)]
    pub free_run: bool,
    /// Simulated seconds per wall-clock second with --free-run.
    #[arg(long, default_value_t = 1.0)]
    pub real_time_factor: f64,
    /// End after this many seconds without a command.
    #[arg(long, default_value_t = 10.0)]
    pub idle_timeout_s: f64,
}

/// The mission's `plant.ros2` section with the command line's endpoint and mode overrides.
///
/// # Errors
/// The first invalid value, named as on the command line.
pub fn ros_spec(
    file: &SimMission,
    router: bool,
    listen: &[String],
    connect: &[String],
) -> anyhow::Result<RosSpec> {
    use quadboat::config::Validate;
    let mut spec = file.mission.plant.clone().unwrap_or_default().ros2;
    if router {
        spec.zenoh.mode = ZenohMode::Router;
        if connect.is_empty() {
            spec.zenoh.connect.clear();
        }
    }
    if !listen.is_empty() {
        spec.zenoh.listen = listen.to_vec();
    } else if router {
        // A router is found where ROS nodes look for one, not on a port of its choosing.
        spec.zenoh.listen = vec![quadboat::ros::spec::DEFAULT_ROUTER.to_string()];
    }
    if !connect.is_empty() {
        spec.zenoh.connect = connect.to_vec();
    }
    spec.zenoh
        .validate()
        .map_err(|e| anyhow::anyhow!("--listen/--connect/--router: {e}"))?;
    Ok(spec)
}

impl SimArgs {
    /// Runs the subcommand.
    pub fn execute(self) -> anyhow::Result<ExitCode> {
        match self.command {
            SimCommand::Serve(args) => args.execute(),
        }
    }
}

impl ServeArgs {
    /// Serves the mission until it ends and prints the simulator's summary as JSON.
    pub fn execute(self) -> anyhow::Result<ExitCode> {
        if !(self.real_time_factor.is_finite() && self.real_time_factor > 0.0) {
            anyhow::bail!(
                "--real-time-factor {}: give a positive number",
                self.real_time_factor
            );
        }
        if !(self.idle_timeout_s.is_finite() && self.idle_timeout_s > 0.0) {
            anyhow::bail!(
                "--idle-timeout-s {}: give a positive number of seconds",
                self.idle_timeout_s
            );
        }
        let file = SimMission::load(&self.mission).context("loading the mission")?;
        let spec = ros_spec(&file, self.router, &self.listen, &self.connect)?;
        let options = ServeOptions {
            lockstep: !self.free_run,
            real_time_factor: self.real_time_factor,
            idle_timeout_s: self.idle_timeout_s,
        };
        let dir = super::run::mission_dir(&self.mission);
        let seed = self.seed.unwrap_or(file.mission.seed);
        let summary = serve(&file, &dir, seed, &spec, &options, |line| {
            eprintln!("sim serve: {line}");
        })
        .with_context(|| format!("serving {}", self.mission.display()))?;
        let mut out = std::io::stdout().lock();
        writeln!(out, "{}", serde_json::to_string(&summary)?)?;
        Ok(ExitCode::SUCCESS)
    }
}
