//! `quadboat run`: runs a mission in the simulator, or on a vehicle over ROS 2
//! (`--plant ros2`), and writes its report.

use anyhow::Context;
use clap::Args;
use quadboat::mission::report::{finish_report, settle_table, steps_table, Summary};
use quadboat::mission::runner::Outcome;
use quadboat::mission::runner::Progress;
use quadboat::mission::runner::{run, RunStart};
use quadboat::mission::spec::MissionSpec;
use quadboat::plant::faults::FaultyPlant;
use quadboat::ros::plant::{LinkStats, RosPlant};
use quadboat::ros::spec::ClockSource;
use quadboat::sim::plant::SimPlant;
use quadboat::sim::scenario::{
    build, create_mcap_log, engine_run_start, run_with_frames, Scenario, SimMission,
};
use quadboat::telemetry::{Both, McapSettings, RunRecorder};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `quadboat run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The mission file (YAML).
    pub mission: PathBuf,
    /// Output directory (default `runs/<mission>-<UTC timestamp>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed, instead of the mission's.
    #[arg(long)]
    pub seed: Option<u64>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// Write into the output folder even when it holds files (files of the same names are
    /// replaced).
    #[arg(long)]
    pub force: bool,
    /// Write every N-th whole rendered camera frame into `run.mcap` (1 = all; rendered
    /// perception only).
    #[arg(long, default_value_t = quadboat::telemetry::mcap_log::DEFAULT_FRAMES_EVERY)]
    pub mcap_frames_every: usize,
    /// What the engine drives: the built-in simulator, or a vehicle over ROS 2 (Zenoh) named
    /// by the mission's `plant.ros2` section.
    #[arg(long, value_enum, default_value_t = PlantKind::Sim)]
    pub plant: PlantKind,
    /// With --plant ros2: connect to this Zenoh endpoint instead of the mission's;
    /// repeatable.
    #[arg(long)]
    pub connect: Vec<String>,
    /// With --plant ros2: follow the ROS clock topic (`use_sim_time`) instead of the wall
    /// clock.
    #[arg(long)]
    pub use_sim_time: bool,
}

/// The plants `quadboat run` can drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PlantKind {
    /// The built-in simulator.
    Sim,
    /// A vehicle, a ROS simulator or `quadboat sim serve`, over ROS 2.
    Ros2,
}

/// The directory of a mission file, for relative paths in it.
pub fn mission_dir(path: &Path) -> PathBuf {
    path.parent()
        .map(Path::to_path_buf)
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The current UTC time as `YYYYMMDDTHHMMSSZ`, for default output directory names.
pub fn timestamp() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

impl RunArgs {
    /// The plant `--plant` names for `file`, connected and ready, with where the run starts.
    ///
    /// # Errors
    /// A bad vehicle file or simulation parameter, or a ROS plant that cannot be reached.
    fn plant_for(&self, file: &SimMission, dir: &Path, seed: u64) -> anyhow::Result<Plant> {
        let starting = || format!("starting {}", self.mission.display());
        if self.plant == PlantKind::Sim {
            let sim = build(file, dir, seed).with_context(starting)?;
            return Ok(Plant::Sim(Box::new(sim)));
        }
        let spec = &file.mission;
        let start = engine_run_start(spec, dir, seed).with_context(starting)?;
        let mut ros = super::sim::ros_spec(file, false, &[], &self.connect)?;
        if self.use_sim_time {
            ros.clock = ClockSource::Ros;
        }
        let camera = quadboat::sim::camera::camera_model(&spec.camera);
        let plant = RosPlant::connect(&ros, camera, start.vehicle.thruster.clone())
            .context("connecting to the ROS 2 plant")?;
        Ok(Plant::Ros(Box::new((plant, start))))
    }

    /// Runs the mission and prints its summary.
    pub fn execute(self) -> anyhow::Result<ExitCode> {
        let settings =
            McapSettings::new(self.mcap_frames_every, McapSettings::default().jpeg_quality)
                .context("--mcap-frames-every")?;
        // A ROS plant needs only the engine's part of the file (no simulated world).
        let file = match self.plant {
            PlantKind::Sim => SimMission::load(&self.mission),
            PlantKind::Ros2 => MissionSpec::load(&self.mission).map(|mission| SimMission {
                mission,
                scenario: Scenario::default(),
            }),
        }
        .context("loading the mission")?;
        let spec = &file.mission;
        let out_dir = self.out.clone().unwrap_or_else(|| {
            PathBuf::from("runs").join(format!("{}-{}", spec.name, timestamp()))
        });
        super::output::check_output_dir(
            "--out",
            &out_dir,
            super::output::Existing::forced(self.force),
        )?;
        let dir = mission_dir(&self.mission);
        let seed = self.seed.unwrap_or(spec.seed);
        let plant = self.plant_for(&file, &dir, seed)?;
        let start = plant.start().clone();
        // Created only once the plant is built: input it cannot start with leaves nothing.
        let existed = out_dir.exists();
        let recorder = RunRecorder::create(&out_dir)
            .with_context(|| format!("creating the output directory {}", out_dir.display()))?;
        let mcap = create_mcap_log(&out_dir, spec, &start, settings)
            .with_context(|| format!("creating the MCAP log in {}", out_dir.display()))?;
        let mut sinks = Both(recorder, mcap);
        let terminal = std::io::stderr().is_terminal();
        let progress = progress_printer(terminal, self.quiet);
        let mut link = None;
        let result = match plant {
            Plant::Sim(sim) => {
                let (plant, start) = *sim;
                run_with_frames(spec, start, plant, &mut sinks, progress)
            }
            Plant::Ros(ros) => {
                let (plant, start) = *ros;
                link = Some(plant.stats());
                run(spec, start, plant, &mut sinks, progress, |_, _| {})
            }
        };
        let output = match result {
            Ok(output) => output,
            Err(e) => {
                drop(sinks);
                if !existed {
                    let _ = std::fs::remove_dir_all(&out_dir);
                }
                return Err(e).with_context(|| format!("starting {}", self.mission.display()));
            }
        };
        if terminal && !self.quiet {
            eprintln!();
        }
        // The report first: a failed MCAP log loses none of it.
        let Both(recorder, mcap) = sinks;
        let (summary, _files) = finish_report(recorder, &output)
            .with_context(|| format!("writing the report into {}", out_dir.display()))?;
        mcap.finish()
            .with_context(|| format!("writing the MCAP log into {}", out_dir.display()))?;
        print_summary(&summary, &out_dir)?;
        if let Some(link) = link {
            let stats = link.lock().map(|s| s.clone()).unwrap_or_default();
            write_link_stats(&out_dir, &stats)?;
        }
        Ok(match summary.outcome {
            Outcome::Success => ExitCode::SUCCESS,
            Outcome::Failure => ExitCode::from(1),
        })
    }
}

/// The plant a run drives, with where it starts.
enum Plant {
    /// The built-in simulator.
    Sim(Box<(FaultyPlant<SimPlant>, RunStart)>),
    /// A vehicle over ROS 2.
    Ros(Box<(RosPlant, RunStart)>),
}

impl Plant {
    fn start(&self) -> &RunStart {
        match self {
            Self::Sim(sim) => &sim.1,
            Self::Ros(ros) => &ros.1,
        }
    }
}

/// Prints the ROS link's frame-to-command latency and writes it, with every sample, to
/// `ros_link.json`.
fn write_link_stats(out_dir: &Path, stats: &LinkStats) -> anyhow::Result<()> {
    let ms = |q: f64| stats.latency_quantile_s(q).map(|s| s * 1e3);
    let text = serde_json::json!({
        "frames": stats.frame_to_command_s.len(),
        "frame_to_command_median_ms": ms(0.5),
        "frame_to_command_p99_ms": ms(0.99),
        "frame_to_command_s": stats.frame_to_command_s,
        "dropped": stats.dropped,
    });
    let path = out_dir.join("ros_link.json");
    std::fs::write(&path, serde_json::to_string_pretty(&text)?)
        .with_context(|| format!("writing {}", path.display()))?;
    let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1} ms"));
    println!(
        "ROS link: {} frames taken; frame publication to thruster command: median {}, p99 {}; \
         {} messages dropped",
        stats.frame_to_command_s.len(),
        f(ms(0.5)),
        f(ms(0.99)),
        stats.dropped.len()
    );
    Ok(())
}

/// The progress callback of a run: a line rewritten in place on a terminal, a line every 30
/// simulated seconds otherwise, nothing when `quiet`.
fn progress_printer(terminal: bool, quiet: bool) -> impl FnMut(&Progress) {
    let mut last_line = -1.0f64;
    move |p: &Progress| {
        if quiet {
            return;
        }
        let mut err = std::io::stderr().lock();
        if terminal {
            let _ = write!(
                err,
                "\r{:>8.1} s  {:<20}  error {:>7.3} m   ",
                p.time_s, p.step, p.error_m
            );
        } else if p.time_s - last_line >= 30.0 {
            last_line = p.time_s;
            let _ = writeln!(
                err,
                "{:>8.1} s  {:<20}  error {:.3} m",
                p.time_s, p.step, p.error_m
            );
        }
    }
}

/// Prints the run's outcome, its steps' table, the settle steps' table and the MPC line.
pub fn print_summary(summary: &Summary, out_dir: &Path) -> anyhow::Result<()> {
    let mut stdout = std::io::stdout().lock();
    writeln!(
        stdout,
        "mission {}  seed {}  {:?} after {:.1} s{}",
        summary.mission,
        summary.seed,
        summary.outcome,
        summary.duration_s,
        summary
            .failure_detail
            .as_ref()
            .map_or(String::new(), |d| format!(": {d}"))
    )?;
    let t = steps_table(summary);
    writeln!(stdout, "{t}")?;
    let settle = settle_table(summary);
    if !settle.is_empty() {
        writeln!(stdout, "{settle}")?;
    }
    writeln!(
        stdout,
        "MPC: {} solves ({} without an active bound), {} fallbacks, {:.1} iterations on average per Clarabel solve. Report: {}",
        summary.metrics.mpc.solves,
        summary.metrics.mpc.equality_solves,
        summary.metrics.mpc.fallbacks,
        summary.metrics.mpc.mean_iterations,
        out_dir.display()
    )?;
    Ok(())
}
