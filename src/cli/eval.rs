//! `quadboat eval`: runs a Monte Carlo campaign (or one shard of it) and writes its summary;
//! `quadboat eval merge` combines shard outputs.

use super::progress::Progress;
use anyhow::Context;
use clap::{Args, Subcommand};
use quadboat::eval::report::{CampaignSummary, TrialStats};
use quadboat::eval::rerun::{rerun_trial, TrialRef};
use quadboat::eval::runner::{merge_outputs, run_campaign, CampaignProgress, RunOptions, Shard};
use quadboat::eval::spec::Campaign;
use quadboat::telemetry::table::{Align, Table};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `quadboat eval`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct EvalArgs {
    /// `merge`: combine shard outputs.
    #[command(subcommand)]
    pub command: Option<EvalCommand>,
    /// The campaign file (YAML).
    #[arg(required = true)]
    pub campaign: Option<PathBuf>,
    /// Output directory (default `runs/eval-<campaign>-<UTC timestamp>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Trials per sweep point, instead of the campaign's.
    #[arg(long)]
    pub trials: Option<u64>,
    /// Worker threads, by default one per core of this machine (0: one per core too).
    #[arg(long, default_value_t = super::output::cores())]
    pub jobs: usize,
    /// Continue the campaign in `--out`, skipping the trials already in its trials.jsonl.
    #[arg(long)]
    pub resume: bool,
    /// Run only shard K of N (K from 0): every N-th trial, for batch systems.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Also write each trial's full run report (telemetry, plots) under `runs/`.
    #[arg(long)]
    pub keep_runs: bool,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// Start afresh in an output folder that holds files, a campaign's results among them
    /// (its trials.jsonl is replaced; without `--resume` only).
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
}

/// Subcommands of `quadboat eval`.
#[derive(Debug, Subcommand)]
pub enum EvalCommand {
    /// Combine the outputs of shards of one campaign into one summary.
    Merge(MergeArgs),
    /// Rerun one trial of a campaign output alone, with its full run report, and check that
    /// it reproduces the trial's record.
    Rerun(RerunArgs),
}

/// Arguments of `quadboat eval rerun`.
#[derive(Debug, Args)]
pub struct RerunArgs {
    /// The campaign's output directory (with meta.json and trials.jsonl).
    pub dir: PathBuf,
    /// The trial: its index (`17`), or `p<point>-t<index>` with a sweep (`p2-t17`).
    #[arg(long)]
    pub trial: TrialRef,
    /// Output directory (default `<dir>/reruns/p<point>-t<index>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The campaign file, when it has moved since the campaign ran.
    #[arg(long)]
    pub campaign: Option<PathBuf>,
    /// Write into the output folder even when it holds files (files of the same names are
    /// replaced).
    #[arg(long)]
    pub force: bool,
}

/// Arguments of `quadboat eval merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard output directories.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output directory (default `<first directory>-merged`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The campaign file, when it has moved since the shards ran.
    #[arg(long)]
    pub campaign: Option<PathBuf>,
    /// Merge even when shards or trials are missing (the summary says which).
    #[arg(long)]
    pub partial: bool,
    /// Merge into an output folder that holds files, a merged campaign's results among them
    /// (replaced).
    #[arg(long)]
    pub force: bool,
}

fn fmt_duration(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, s / 60 % 60)
    } else {
        format!("{}m{:02}s", s / 60, s % 60)
    }
}

/// The plain progress line of a campaign: trials done, success so far, elapsed, ETA.
fn progress_line(p: &CampaignProgress, elapsed_s: f64) -> String {
    let ran = p.done - p.resumed;
    let eta = if ran > 0 {
        fmt_duration(elapsed_s / ran as f64 * (p.total - p.done) as f64)
    } else {
        "-".into()
    };
    format!(
        "{:>7}/{} trials  success {}  elapsed {}  ETA {eta}",
        p.done,
        p.total,
        success_so_far(p),
        fmt_duration(elapsed_s)
    )
}

/// The success rate of the trials finished, `55.0 %`.
fn success_so_far(p: &CampaignProgress) -> String {
    format!(
        "{:5.1} %",
        100.0 * p.successes as f64 / p.done.max(1) as f64
    )
}

fn stats_row(label: String, s: &TrialStats) -> Vec<String> {
    let t = s.completion_time_s;
    vec![
        label,
        s.trials.to_string(),
        s.successes.to_string(),
        s.success_rate
            .map_or("-".into(), |r| format!("{:.1}", 100.0 * r)),
        format!("{:.1}-{:.1}", 100.0 * s.ci95[0], 100.0 * s.ci95[1]),
        t.map_or("-".into(), |t| format!("{:.1}", t.mean)),
        t.map_or("-".into(), |t| format!("{:.1}", t.median)),
        t.map_or("-".into(), |t| format!("{:.1}", t.p90)),
    ]
}

fn print_summary(summary: &CampaignSummary, out_dir: &Path) -> anyhow::Result<()> {
    let mut stdout = std::io::stdout().lock();
    writeln!(
        stdout,
        "campaign {}  mission {}  perception {}",
        summary.campaign, summary.mission, summary.perception
    )?;
    let mut t = Table::new(&[
        ("", Align::Left),
        ("trials", Align::Right),
        ("successes", Align::Right),
        ("rate %", Align::Right),
        ("95% CI %", Align::Right),
        ("mean s", Align::Right),
        ("median s", Align::Right),
        ("p90 s", Align::Right),
    ]);
    t.row(stats_row("all".into(), &summary.overall));
    if let Some(sweep) = &summary.sweep {
        for p in &sweep.points {
            let label = p
                .values
                .iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join(" ");
            t.row(stats_row(label, &p.stats));
        }
    }
    writeln!(stdout, "{t}")?;
    if !summary.overall.failures.is_empty() {
        let causes: Vec<String> = summary
            .overall
            .failures
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect();
        writeln!(stdout, "failures: {}", causes.join(", "))?;
    }
    writeln!(
        stdout,
        "Report: {} (and report.html beside it)",
        out_dir.join("report.md").display()
    )?;
    Ok(())
}

/// Whether `dir` holds a campaign's results: the runner and the merge refuse it with their
/// own, more precise reasons (resume it, it is an input, `--force` replaces it).
fn holds_results(dir: &Path) -> bool {
    use quadboat::eval::runner::{META_FILE, TRIALS_FILE};
    dir.join(TRIALS_FILE).exists() || dir.join(META_FILE).exists()
}

/// Says on stderr that the output folder's lock was left by a writer that did not release it.
fn note_taken_over(holder: Option<&str>, out_dir: &Path) {
    if let Some(h) = holder {
        eprintln!(
            "note: {} was locked by a run that ended without releasing it ({h}); taken over",
            out_dir.display()
        );
    }
}

impl EvalArgs {
    /// Runs the campaign (or the merge) and prints its summary.
    pub fn execute(self) -> anyhow::Result<ExitCode> {
        match self.command {
            Some(EvalCommand::Merge(m)) => return m.execute(),
            Some(EvalCommand::Rerun(r)) => return r.execute(),
            None => {}
        }
        let Some(file) = self.campaign else {
            anyhow::bail!("no campaign file given");
        };
        let campaign = Campaign::load(&file).context("loading the campaign")?;
        if self.resume && self.out.is_none() {
            anyhow::bail!("--resume needs the --out directory of the campaign to continue");
        }
        let out_dir = self.out.clone().unwrap_or_else(|| {
            PathBuf::from("runs").join(format!(
                "eval-{}-{}",
                campaign.spec.name,
                super::run::timestamp()
            ))
        });
        // A resumed campaign's folder holds its results, and is written into.
        super::output::check_output_dir(
            "--out",
            &out_dir,
            super::output::Existing::forced(self.force || self.resume || holds_results(&out_dir)),
        )?;
        let options = RunOptions {
            force: self.force,
            trials: self.trials,
            jobs: self.jobs,
            resume: self.resume,
            shard: self.shard,
            keep_runs: self.keep_runs,
        };
        let progress = Progress::new("trials", true, self.quiet);
        let result = run_campaign(&campaign, &out_dir, &options, &|p| {
            let message = format!("success {}", success_so_far(p));
            progress.set(p.done as u64, p.total as u64, &message, || {
                progress_line(p, progress.elapsed().as_secs_f64())
            });
        });
        progress.finish();
        let outcome = result.with_context(|| format!("running {}", file.display()))?;
        note_taken_over(outcome.taken_over.as_deref(), &out_dir);
        print_summary(&outcome.summary, &out_dir)?;
        println!(
            "{} trials run now in {:.1} s wall time.",
            outcome.ran,
            progress.elapsed().as_secs_f64()
        );
        Ok(ExitCode::SUCCESS)
    }
}

impl MergeArgs {
    /// Merges the shard outputs and prints the summary.
    pub fn execute(self) -> anyhow::Result<ExitCode> {
        let out_dir = self.out.clone().unwrap_or_else(|| {
            let first = self.dirs[0]
                .to_string_lossy()
                .trim_end_matches('/')
                .to_string();
            PathBuf::from(format!("{first}-merged"))
        });
        super::output::check_output_dir(
            "--out",
            &out_dir,
            super::output::Existing::forced(self.force || holds_results(&out_dir)),
        )?;
        let outcome = merge_outputs(
            &self.dirs,
            &out_dir,
            self.campaign.as_deref(),
            self.partial,
            self.force,
        )
        .context("merging campaign outputs")?;
        note_taken_over(outcome.taken_over.as_deref(), &out_dir);
        print_summary(&outcome.summary, &out_dir)?;
        Ok(ExitCode::SUCCESS)
    }
}

impl RerunArgs {
    /// Reruns the trial, prints its run summary and whether it reproduces its record; exits
    /// 1 when it does not.
    pub fn execute(self) -> anyhow::Result<ExitCode> {
        let name = match self.trial.point {
            Some(p) => format!("p{p}-t{}", self.trial.index),
            None => format!("p0-t{}", self.trial.index),
        };
        let out_dir = self
            .out
            .clone()
            .unwrap_or_else(|| self.dir.join("reruns").join(&name));
        super::output::check_output_dir(
            "--out",
            &out_dir,
            super::output::Existing::forced(self.force),
        )?;
        let outcome = rerun_trial(&self.dir, self.campaign.as_deref(), self.trial, &out_dir)
            .with_context(|| format!("rerunning trial {name} of {}", self.dir.display()))?;
        super::run::print_summary(&outcome.summary, &out_dir)?;
        println!("Resolved mission: {}", outcome.mission_file.display());
        let trials = self.dir.join(quadboat::eval::runner::TRIALS_FILE);
        match (&outcome.recorded, outcome.first_difference()) {
            (None, _) => {
                println!(
                    "{} holds no record of this trial: nothing to compare.",
                    trials.display()
                );
                Ok(ExitCode::SUCCESS)
            }
            (Some((line, _)), None) => {
                println!("Reproduces {}:{line} byte for byte.", trials.display());
                Ok(ExitCode::SUCCESS)
            }
            (Some((line, _)), Some((at, recorded, rerun))) => {
                println!(
                    "DIFFERS from {}:{line} at byte {at}:\n  recorded: {recorded}\n  rerun:    {rerun}",
                    trials.display()
                );
                Ok(ExitCode::from(1))
            }
        }
    }
}
