//! `quadboat vehicle`: the vehicle's derived figures as tables, or JSON.

use anyhow::Context;
use clap::Args;
use quadboat::control::figures::{ModeFigures, VehicleFigures};
use quadboat::control::kinematics::Range;
use quadboat::model::VehicleParams;
use quadboat::telemetry::table::{Align, Table};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `quadboat vehicle`.
#[derive(Debug, Args)]
pub struct VehicleArgs {
    /// Vehicle parameter file (YAML); the paper's values when absent.
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

fn range(r: &Range) -> String {
    format!("{:.3} - {:.3}", r.min, r.max)
}

fn mode_row(table: &mut Table, name: &str, m: &ModeFigures) {
    let p = &m.posture;
    table.row([
        name.to_string(),
        format!("{:.3}", p.width_y_m),
        format!("{:.3}", p.length_x_m),
        format!("{:.3}", p.body_top_m),
        format!("{:.3}", p.body_underside_m),
        format!("{:.3}", p.overall_height_m),
        format!("{:.1}", m.envelope.max_fx_n),
        format!("{:.1}", m.envelope.max_fy_n),
        format!("{:.2}", m.envelope.max_yaw_nm),
        format!(
            "{:.1} / {:.1} / {:.2}",
            m.paper_envelope.max_fx_n, m.paper_envelope.max_fy_n, m.paper_envelope.max_yaw_nm
        ),
    ]);
}

impl VehicleArgs {
    /// Loads the vehicle and prints its figures.
    pub fn execute(self) -> anyhow::Result<ExitCode> {
        let (params, source) = match &self.vehicle {
            Some(path) => (
                VehicleParams::load(path).context("loading the vehicle")?,
                path.display().to_string(),
            ),
            None => (VehicleParams::default(), "paper defaults".to_string()),
        };
        let figures = VehicleFigures::compute(&params).context("computing the figures")?;
        let mut out = std::io::stdout().lock();
        if self.json {
            writeln!(out, "{}", serde_json::to_string_pretty(&figures)?)?;
            return Ok(ExitCode::SUCCESS);
        }
        let k = &figures.kinematics;
        writeln!(out, "QuadBoat vehicle figures ({source})\n")?;
        let mut t = Table::new(&[
            ("figure", Align::Left),
            ("ours", Align::Right),
            ("paper", Align::Right),
        ]);
        t.row([
            "leg reach from HEE axis, zero joints (m)".to_string(),
            format!("{:.3}", k.reach_at_zero_m),
            "0.362 (l_b)".to_string(),
        ]);
        t.row([
            "largest horizontal leg reach (m)".to_string(),
            format!("{:.3}", k.reach_m.max),
            "0.332".to_string(),
        ]);
        t.row([
            "body lift (m)".to_string(),
            format!("{:.3}", k.lep_depth_m.span()),
            "0.435".to_string(),
        ]);
        t.row([
            "overall width (m)".to_string(),
            range(&k.width_y_m),
            "1.188 - 1.850".to_string(),
        ]);
        t.row([
            "overall height (m)".to_string(),
            range(&k.overall_height_m),
            "0.425 - 0.643".to_string(),
        ]);
        t.row([
            "body top above water (m)".to_string(),
            range(&k.body_top_m),
            "0.45 / 0.37 in the crossbar test".to_string(),
        ]);
        t.row([
            "body underside above water (m)".to_string(),
            range(&k.body_underside_m),
            "0.16 / 0.25 in the low-obstacle test".to_string(),
        ]);
        writeln!(out, "{t}")?;
        let mut m = Table::new(&[
            ("mode", Align::Left),
            ("width m", Align::Right),
            ("length m", Align::Right),
            ("top m", Align::Right),
            ("underside m", Align::Right),
            ("height m", Align::Right),
            ("max Fx N", Align::Right),
            ("max Fy N", Align::Right),
            ("max N Nm", Align::Right),
            ("paper model Fx/Fy/N", Align::Right),
        ]);
        mode_row(&mut m, "fully actuated", &figures.fully_actuated);
        mode_row(&mut m, "underactuated", &figures.underactuated);
        writeln!(out, "{m}")?;
        writeln!(
            out,
            "Thrust envelope: the largest pure surge, sway or yaw demand within the thruster limits\n\
             (forward {} N, reverse {} N). Our figures use the hull positions of the leg kinematics;\n\
             the paper's model puts the hulls at l_c + l_b = 0.637 m. See the kinematics module docs\n\
             for where the D-H table and the paper's printed figures disagree.",
            params.thruster.max_forward_n, params.thruster.max_reverse_n
        )?;
        Ok(ExitCode::SUCCESS)
    }
}
