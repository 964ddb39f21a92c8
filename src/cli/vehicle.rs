//! `quadboat vehicle`: the vehicle's derived figures.

use anyhow::Context;
use clap::Args;
use quadboat::model::VehicleParams;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `quadboat vehicle`.
#[derive(Debug, Args)]
pub struct VehicleArgs {
    /// Vehicle parameter file (YAML); the paper's values when absent.
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

impl VehicleArgs {
    /// Loads the vehicle and prints its figures.
    pub fn execute(self) -> anyhow::Result<ExitCode> {
        let params = match &self.vehicle {
            Some(path) => VehicleParams::load(path).context("loading the vehicle")?,
            None => VehicleParams::default(),
        };
        println!("{}", serde_json::to_string_pretty(&params)?);
        Ok(ExitCode::SUCCESS)
    }
}
