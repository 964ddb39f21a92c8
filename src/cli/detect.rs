//! `quadboat detect`: AprilTag detections (and tag poses, given a camera) of image files.

use anyhow::Context;
use clap::Args;
use quadboat::perception::apriltag::{DetectorBuilder, DetectorSettings, TagDetection};
use quadboat::perception::camera::CameraModel;
use quadboat::perception::error::CameraMount;
use quadboat::perception::pose::{choose_pose, estimate_tag_pose_refined, AmbiguitySettings};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `quadboat detect`.
#[derive(Debug, Args)]
pub struct DetectArgs {
    /// Image files (PNG or JPEG; colour images are converted to grey).
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// Tag family to detect; repeat for several.
    #[arg(long = "family", default_value = "tag36h11")]
    pub families: Vec<String>,
    /// Quad decimation factor (1 = full resolution).
    #[arg(long, default_value_t = 2.0)]
    pub decimate: f32,
    /// Camera calibration (ROS camera_info, OpenCV YAML, or a dataset's cam0/sensor.yaml as
    /// `record` writes it), to estimate tag poses.
    #[arg(long, requires = "tag_size")]
    pub camera: Option<PathBuf>,
    /// Tag size in metres (outer edge of the black border), to estimate tag poses.
    #[arg(long, requires = "camera")]
    pub tag_size: Option<f64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// One image's result, as printed with `--json`.
#[derive(Debug, Serialize)]
struct ImageReport {
    image: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<String>,
    detections: Vec<DetectionReport>,
}

#[derive(Debug, Serialize)]
struct DetectionReport {
    id: u32,
    family: String,
    hamming: u32,
    decision_margin: f32,
    center: [f64; 2],
    corners: [[f64; 2]; 4],
    pose: Option<PoseReport>,
}

/// `T_cam_tag`: translation in metres, rotation as a unit quaternion `[w, x, y, z]`.
#[derive(Debug, Serialize)]
struct PoseReport {
    t: [f64; 3],
    q: [f64; 4],
}

/// An image file as grey, with the size limits of replayed frames (checked from the file's
/// size and the image header before decoding).
fn read_gray(path: &Path) -> anyhow::Result<image::GrayImage> {
    let gray = quadboat::dataset::read_image(path).map_err(|(reason, detail)| {
        anyhow::anyhow!("{}: {}: {detail}", path.display(), reason.name())
    })?;
    if gray.width() == 0 || gray.height() == 0 {
        anyhow::bail!("{}: the image has zero size", path.display());
    }
    Ok(gray)
}

impl DetectArgs {
    /// Detects tags in every image and prints them; a failed image is reported and the others
    /// still run.
    ///
    /// # Errors
    /// Bad arguments (unknown family, unreadable camera file, bad tag size or decimation)
    /// and output failures.
    pub fn execute(self) -> anyhow::Result<ExitCode> {
        let mut builder = DetectorBuilder::new().settings(DetectorSettings {
            quad_decimate: self.decimate,
            ..Default::default()
        });
        for name in &self.families {
            builder = builder.family_named(name, 2).context("--family")?;
        }
        let mut detector = builder.build().context("building the detector")?;
        let camera = match &self.camera {
            Some(path) => Some(load_camera(path).context("--camera")?),
            None => None,
        };
        if let Some(s) = self.tag_size {
            // As a mission's tags: from 5 mm to 5 m.
            quadboat::config::check_range("--tag-size", s, 0.005, 5.0)?;
        }
        let mount = CameraMount::default();
        let ambiguity = AmbiguitySettings::default();
        let mut reports = Vec::with_capacity(self.images.len());
        let mut failed = 0usize;
        for path in &self.images {
            let name = path.display().to_string();
            match read_gray(path) {
                Ok(image) => {
                    let detections = detector.detect(&image);
                    let items = detections
                        .iter()
                        .map(|d| {
                            let pose = match (&camera, self.tag_size) {
                                (Some(cam), Some(size)) => {
                                    pose_of(d, cam, size, &mount, &ambiguity)
                                }
                                _ => None,
                            };
                            DetectionReport {
                                id: d.id,
                                family: d.family.name().to_string(),
                                hamming: d.hamming,
                                decision_margin: d.decision_margin,
                                center: [d.center_px.x, d.center_px.y],
                                corners: d.corners_px.map(|p| [p.x, p.y]),
                                pose,
                            }
                        })
                        .collect();
                    reports.push(ImageReport {
                        image: name,
                        error: None,
                        detections: items,
                    });
                }
                Err(err) => {
                    failed += 1;
                    reports.push(ImageReport {
                        image: name,
                        error: Some(format!("{err:#}")),
                        detections: Vec::new(),
                    });
                }
            }
        }
        let stdout = std::io::stdout();
        let mut out = stdout.lock();
        if self.json {
            serde_json::to_writer_pretty(&mut out, &reports)?;
            writeln!(out)?;
        } else {
            print_table(&mut out, &reports)?;
        }
        out.flush()?;
        for r in reports.iter().filter(|r| r.error.is_some()) {
            eprintln!("error: {}", r.error.as_deref().unwrap_or_default());
        }
        Ok(if failed > 0 {
            ExitCode::from(super::EXIT_BAD_INPUT)
        } else {
            ExitCode::SUCCESS
        })
    }
}

fn pose_of(
    det: &TagDetection,
    camera: &CameraModel,
    tag_size_m: f64,
    mount: &CameraMount,
    ambiguity: &AmbiguitySettings,
) -> Option<PoseReport> {
    let candidates = estimate_tag_pose_refined(det, camera, tag_size_m).ok()?;
    let chosen = choose_pose(&candidates, None, &mount.T_body_cam, ambiguity).pose;
    let t = chosen.T_cam_tag.translation.vector;
    let q = chosen.T_cam_tag.rotation;
    Some(PoseReport {
        t: [t.x, t.y, t.z],
        q: [q.w, q.i, q.j, q.k],
    })
}

fn print_table(out: &mut impl Write, reports: &[ImageReport]) -> std::io::Result<()> {
    for r in reports {
        if let Some(err) = &r.error {
            writeln!(out, "{}: ERROR {err}", r.image)?;
            continue;
        }
        writeln!(out, "{}: {} tag(s)", r.image, r.detections.len())?;
        if r.detections.is_empty() {
            continue;
        }
        writeln!(
            out,
            "  {:>5} {:<16} {:>3} {:>7} {:>17}  {:<40}",
            "id", "family", "ham", "margin", "center (x, y)", "pose t (m) / q (w, x, y, z)"
        )?;
        for d in &r.detections {
            let pose = d.pose.as_ref().map_or_else(
                || "-".to_string(),
                |p| {
                    format!(
                        "[{:.4}, {:.4}, {:.4}] / [{:.4}, {:.4}, {:.4}, {:.4}]",
                        p.t[0], p.t[1], p.t[2], p.q[0], p.q[1], p.q[2], p.q[3]
                    )
                },
            );
            writeln!(
                out,
                "  {:>5} {:<16} {:>3} {:>7.1} {:>8.2},{:>8.2}  {pose}",
                d.id, d.family, d.hamming, d.decision_margin, d.center[0], d.center[1]
            )?;
        }
    }
    Ok(())
}

/// A camera calibration file: a dataset's `sensor.yaml` (told by its `sensor_type` key), or
/// a ROS `camera_info` or OpenCV calibration.
fn load_camera(path: &Path) -> anyhow::Result<CameraModel> {
    let text = quadboat::config::read_text(path)?;
    if text.lines().any(|l| l.starts_with("sensor_type:")) {
        let sensor = quadboat::dataset::euroc::SensorYaml::load(path)?;
        return Ok(sensor.to_camera(path)?.0);
    }
    Ok(CameraModel::parse(&text, path)?)
}
