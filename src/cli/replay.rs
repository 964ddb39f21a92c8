//! `quadboat replay`: reruns perception (and optionally a mission's settle decision) over a
//! recorded dataset and writes `detections.csv`, `errors.csv` and `summary.json`.

use anyhow::Context;
use clap::Args;
use quadboat::dataset::annotate::{annotated_name, write_annotated};
use quadboat::dataset::open_loop::{settle_decisions, DecisionSample};
use quadboat::dataset::replay::{replay, FrameRecord, ReplayProgress, ReplaySettings};
use quadboat::dataset::{open, OpenOptions, TagOption};
use quadboat::sim::scenario::SimMission;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `quadboat replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// A dataset folder (EuRoC layout), a `.mcap` bag or a video file (bags and videos need
    /// a sidecar `NAME.yaml`, or `--family` and `--tag-size`; a video's sidecar also gives
    /// its camera).
    pub dataset: PathBuf,
    /// Output directory (default `replays/<dataset name>-<UTC timestamp>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The image topic of a bag.
    #[arg(long)]
    pub topic: Option<String>,
    /// The tag family to look for in a bag or video without a sidecar YAML (with
    /// `--tag-size`; a sidecar, when present, names the tags instead).
    #[arg(long, requires = "tag_size")]
    pub family: Option<String>,
    /// The tag's size, m (outer edge of the black border), with `--family`.
    #[arg(long, requires = "family")]
    pub tag_size: Option<f64>,
    /// The tag's id, with `--family`.
    #[arg(long, default_value_t = 0, requires = "family")]
    pub tag_id: u32,
    /// Use every N-th frame.
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// Write annotated frames into `OUT/annotated/`.
    #[arg(long)]
    pub annotate: bool,
    /// Quad decimation factor of the detector (1 = full resolution).
    #[arg(long, default_value_t = 2.0)]
    pub decimate: f32,
    /// Worker threads, by default one per core of this machine (0: one per core too).
    #[arg(long, default_value_t = super::output::cores())]
    pub threads: usize,
    /// A mission whose settle/pickup decision to run open loop on the recorded errors (its
    /// estimator settings are used too).
    #[arg(long)]
    pub mission: Option<PathBuf>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// Write into the output folder even when it holds files (files of the same names are
    /// replaced).
    #[arg(long)]
    pub force: bool,
}

const DETECTIONS_HEADER: [&str; 23] = [
    "frame",
    "timestamp_ns",
    "id",
    "hamming",
    "decision_margin",
    "p0_x_px",
    "p0_y_px",
    "p1_x_px",
    "p1_y_px",
    "p2_x_px",
    "p2_y_px",
    "p3_x_px",
    "p3_y_px",
    "center_x_px",
    "center_y_px",
    "t_x_m",
    "t_y_m",
    "t_z_m",
    "q_w",
    "q_x",
    "q_y",
    "q_z",
    "reprojection_error_px",
];

const ERRORS_HEADER: [&str; 16] = [
    "frame",
    "timestamp_ns",
    "detected",
    "x_e_m",
    "y_e_m",
    "z_m",
    "psi_e_rad",
    "est_x_e_m",
    "est_y_e_m",
    "est_psi_e_rad",
    "est_x_e_rate_mps",
    "est_y_e_rate_mps",
    "est_psi_e_rate_radps",
    "true_x_e_m",
    "true_y_e_m",
    "true_psi_e_rad",
];

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| x.to_string())
}

/// The `detections.csv` rows of one frame.
pub fn detection_rows(r: &FrameRecord) -> Vec<Vec<String>> {
    r.detections
        .iter()
        .map(|d| {
            let det = &d.detection;
            let mut row = vec![
                r.index.to_string(),
                r.timestamp_ns.to_string(),
                det.id.to_string(),
                det.hamming.to_string(),
                det.decision_margin.to_string(),
            ];
            for c in &det.corners_px {
                row.push(c.x.to_string());
                row.push(c.y.to_string());
            }
            row.push(det.center_px.x.to_string());
            row.push(det.center_px.y.to_string());
            let pose = d.pose.as_ref();
            let t = pose.map(|p| p.T_cam_tag.translation.vector);
            let q = pose.map(|p| p.T_cam_tag.rotation);
            row.extend([
                opt(t.map(|t| t.x)),
                opt(t.map(|t| t.y)),
                opt(t.map(|t| t.z)),
                opt(q.map(|q| q.w)),
                opt(q.map(|q| q.i)),
                opt(q.map(|q| q.j)),
                opt(q.map(|q| q.k)),
                opt(pose.map(|p| p.reprojection_error_px)),
            ]);
            row
        })
        .collect()
}

fn error_row(r: &FrameRecord) -> Vec<String> {
    let e = r.error.as_ref();
    let est = r.estimate.as_ref();
    let t = r.true_error.as_ref();
    vec![
        r.index.to_string(),
        r.timestamp_ns.to_string(),
        u8::from(r.target_detected).to_string(),
        opt(e.map(|e| e.x_e_m)),
        opt(e.map(|e| e.y_e_m)),
        opt(e.map(|e| e.z_m)),
        opt(e.map(|e| e.psi_e_rad)),
        opt(est.map(|e| e.error.x)),
        opt(est.map(|e| e.error.y)),
        opt(est.map(|e| e.error.z)),
        opt(est.map(|e| e.rate.x)),
        opt(est.map(|e| e.rate.y)),
        opt(est.map(|e| e.rate.z)),
        opt(t.map(|t| t.x_e_m)),
        opt(t.map(|t| t.y_e_m)),
        opt(t.map(|t| t.psi_e_rad)),
    ]
}

fn csv_writer(path: &Path, header: &[&str]) -> anyhow::Result<csv::Writer<std::fs::File>> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("creating {}", path.display()))?;
    w.write_record(header)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(w)
}

/// A one-line progress report: entries, frame rate, ETA.
fn progress_line(p: &ReplayProgress, expected: Option<usize>) -> String {
    let rate = if p.elapsed_s > 0.0 {
        p.frames as f64 / p.elapsed_s
    } else {
        0.0
    };
    match expected {
        Some(n) if n > 0 => {
            let left = n.saturating_sub(p.done);
            let per_entry = if p.done > 0 {
                p.elapsed_s / p.done as f64
            } else {
                0.0
            };
            let filled = (p.done.min(n) * 30) / n;
            format!(
                "[{}{}] {}/{n}  {rate:.0} frames/s  ETA {:.0} s",
                "#".repeat(filled),
                "-".repeat(30 - filled),
                p.done,
                left as f64 * per_entry
            )
        }
        _ => format!("{} entries  {rate:.0} frames/s", p.done),
    }
}

impl ReplayArgs {
    /// The tag `--family`, `--tag-size` and `--tag-id` name, when given (clap requires the
    /// first two together).
    ///
    /// # Errors
    /// An unknown family, or a size outside 5 mm to 5 m.
    fn tag_option(&self) -> anyhow::Result<Option<TagOption>> {
        let (Some(family), Some(size_m)) = (&self.family, self.tag_size) else {
            return Ok(None);
        };
        quadboat::config::check_range("--tag-size", size_m, 0.005, 5.0)?;
        Ok(Some(TagOption {
            family: family
                .parse()
                .map_err(|e| anyhow::anyhow!("--family {family}: {e}"))?,
            id: self.tag_id,
            size_m,
        }))
    }

    /// Replays the dataset and writes the outputs.
    ///
    /// # Errors
    /// Output failures and bad settings; an unreadable dataset gives the bad-input exit code
    /// with `summary.json` naming the reason.
    pub fn execute(self) -> anyhow::Result<ExitCode> {
        let out_dir = self.out.clone().unwrap_or_else(|| {
            let name = self
                .dataset
                .file_stem()
                .map_or("dataset".into(), |n| n.to_string_lossy().into_owned());
            PathBuf::from("replays").join(format!("{name}-{}", super::run::timestamp()))
        });
        // Checked before anything is read or written.
        quadboat::config::worker_count("--threads", self.threads, usize::MAX)?;
        super::output::check_output_dir(
            "--out",
            &out_dir,
            super::output::Existing::forced(self.force),
        )?;
        let mission = match &self.mission {
            Some(p) => Some(SimMission::load(p).context("--mission")?.mission),
            None => None,
        };
        let options = OpenOptions {
            topic: self.topic.clone(),
            tag: self.tag_option()?,
        };
        let dataset = match open(&self.dataset, &options) {
            Ok(d) => d,
            Err(e) => {
                // Nothing can be read: say why, in the summary too, and exit non-zero.
                std::fs::create_dir_all(&out_dir)
                    .with_context(|| format!("creating {}", out_dir.display()))?;
                let summary = serde_json::json!({
                    "dataset": self.dataset.display().to_string(),
                    "frames_read": 0,
                    "error": e.to_string(),
                });
                std::fs::write(
                    out_dir.join("summary.json"),
                    serde_json::to_string_pretty(&summary)?,
                )?;
                eprintln!("error: {e}");
                return Ok(ExitCode::from(super::EXIT_BAD_INPUT));
            }
        };
        std::fs::create_dir_all(&out_dir)
            .with_context(|| format!("creating the output directory {}", out_dir.display()))?;
        let annotate_dir = out_dir.join("annotated");
        if self.annotate {
            std::fs::create_dir_all(&annotate_dir)
                .with_context(|| format!("creating {}", annotate_dir.display()))?;
        }
        let det_path = out_dir.join("detections.csv");
        let err_path = out_dir.join("errors.csv");
        let mut det_csv = csv_writer(&det_path, &DETECTIONS_HEADER)?;
        let mut err_csv = csv_writer(&err_path, &ERRORS_HEADER)?;
        let mut settings = ReplaySettings {
            decimate: self.decimate,
            every: self.every,
            threads: self.threads,
            ..ReplaySettings::default()
        };
        if let Some(m) = &mission {
            settings.estimator = m.perception.estimator.clone();
        }
        let mut samples: Vec<DecisionSample> = Vec::new();
        let camera = dataset.camera.clone();
        let spec = dataset.spec.clone();
        let expected = dataset.expected_entries;
        let progress = super::progress::Progress::new("frames", expected.is_some(), self.quiet);
        let annotate = self.annotate;
        let summary = replay(
            dataset,
            &settings,
            |record, frame| {
                for row in detection_rows(record) {
                    det_csv
                        .write_record(&row)
                        .map_err(|e| format!("{}: {e}", det_path.display()))?;
                }
                err_csv
                    .write_record(error_row(record))
                    .map_err(|e| format!("{}: {e}", err_path.display()))?;
                samples.push(DecisionSample {
                    timestamp_ns: record.timestamp_ns,
                    estimate: record.estimate.as_ref().map(|e| e.error),
                });
                if annotate {
                    let path = annotate_dir.join(annotated_name(record.timestamp_ns));
                    write_annotated(&path, frame, record, &camera, &spec)?;
                }
                Ok(())
            },
            |p| {
                let rate = p.frames as f64 / p.elapsed_s.max(1e-9);
                progress.set(
                    p.done as u64,
                    expected.unwrap_or(0) as u64,
                    &format!("{rate:.0} frames/s"),
                    || progress_line(p, expected),
                );
            },
        )?;
        progress.finish();
        det_csv.flush()?;
        err_csv.flush()?;
        let decisions = mission.as_ref().map(|m| settle_decisions(m, &samples));
        let mut json = serde_json::to_value(&summary)?;
        if let (Some(d), Some(obj)) = (&decisions, json.as_object_mut()) {
            obj.insert("mission".into(), serde_json::to_value(d)?);
        }
        let summary_path = out_dir.join("summary.json");
        std::fs::write(&summary_path, serde_json::to_string_pretty(&json)?)
            .with_context(|| format!("writing {}", summary_path.display()))?;

        let mut stdout = std::io::stdout().lock();
        writeln!(
            stdout,
            "{}: {} frames read, {} skipped, target detected in {} ({}), {:.0} frames/s. \
             Outputs: {}",
            summary.dataset,
            summary.frames_read,
            summary.skipped.total,
            summary.frames_target_detected,
            match (summary.detection_rate, &summary.truth) {
                (None, _) => "no rate".to_string(),
                (Some(r), Some(t)) => format!(
                    "{:.1} % of the {} frames the ground truth has it in view",
                    r * 100.0,
                    t.frames_target_in_truth
                ),
                (Some(r), None) => format!("{:.1} % of the frames read", r * 100.0),
            },
            summary.frames_per_s,
            out_dir.display()
        )?;
        if let Some(t) = &summary.truth {
            if let (Some(c), Some(tr)) = (&t.corner_error_px, &t.translation_error_m) {
                writeln!(
                    stdout,
                    "vs ground truth: corner error median {:.3} px (p95 {:.3}), translation \
                     error median {:.1} mm (p95 {:.1})",
                    c.stats.median,
                    c.p95,
                    tr.stats.median * 1e3,
                    tr.p95 * 1e3
                )?;
            }
        }
        for d in decisions.iter().flatten() {
            match d.settled_after_s {
                Some(t) => writeln!(
                    stdout,
                    "step {}: settled {t:.2} s after the first frame{}",
                    d.step,
                    d.pickup_step.as_ref().map_or(String::new(), |p| format!(
                        "; pickup `{p}` would start then"
                    ))
                )?,
                None => writeln!(
                    stdout,
                    "step {}: not settled{} (longest hold {:.2} s of {:.2} s)",
                    d.step,
                    if d.timed_out { ", timed out" } else { "" },
                    d.longest_hold_s,
                    d.dwell_s
                )?,
            }
        }
        for s in &summary.skipped.entries {
            eprintln!("skipped {}: {}: {}", s.place, s.reason.name(), s.detail);
        }
        Ok(if summary.frames_read == 0 {
            eprintln!("error: no frame of {} could be read", summary.dataset);
            ExitCode::from(super::EXIT_BAD_INPUT)
        } else {
            ExitCode::SUCCESS
        })
    }
}
