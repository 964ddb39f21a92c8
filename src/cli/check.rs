//! `quadboat check`: validates a mission file with the loader `run` uses, and runs nothing.

use anyhow::Context;
use clap::Args;
use quadboat::sim::scenario::SimMission;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `quadboat check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The mission files (YAML).
    #[arg(required = true)]
    pub missions: Vec<PathBuf>,
}

impl CheckArgs {
    /// Validates each file; fails on the first bad one after reporting every file.
    pub fn execute(self) -> anyhow::Result<ExitCode> {
        let mut bad = 0;
        for path in &self.missions {
            let checked = SimMission::load(path)
                .map_err(anyhow::Error::from)
                .and_then(|file| {
                    file.mission
                        .resolve_vehicle(&super::run::mission_dir(path))
                        .context("loading the vehicle")?;
                    Ok(file.mission)
                });
            match checked {
                Ok(spec) => println!("{}: ok ({} steps)", path.display(), spec.steps.len()),
                Err(e) => {
                    bad += 1;
                    eprintln!("error: {e:#}");
                }
            }
        }
        Ok(if bad == 0 {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(super::EXIT_BAD_INPUT)
        })
    }
}
