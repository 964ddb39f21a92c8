//! `quadboat record`: runs a mission with rendered perception and writes its camera frames
//! and ground truth as a dataset folder (EuRoC layout, see `quadboat::dataset::euroc`), or
//! with `--bag` as a ROS 2 bag (see `quadboat::dataset::bag`).

use anyhow::Context;
use clap::Args;
use quadboat::dataset::bag::BagWriter;
use quadboat::dataset::euroc::{EurocWriter, ImageFormat, SensorYaml};
use quadboat::dataset::{
    DatasetSpec, FrameTruth, FrameWriter, SidecarYaml, TagGroundTruth, TagSpec,
};
use quadboat::perception::pipeline::PerceptionMode;
use quadboat::sim::scenario::{run_mission_recording, SimMission};
use quadboat::telemetry::Discard;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `quadboat record`.
#[derive(Debug, Args)]
pub struct RecordArgs {
    /// The mission file (YAML); its perception runs in `rendered` mode whatever it says.
    pub mission: PathBuf,
    /// The dataset folder to write (must not hold a dataset yet); with `--bag`, the bag file
    /// (`NAME.mcap`, its sidecar `NAME.yaml` beside it; neither may exist yet).
    #[arg(long)]
    pub out: PathBuf,
    /// Write a ROS 2 bag (MCAP, CDR): `png` frames as `sensor_msgs/Image` (mono8), `jpg` as
    /// `sensor_msgs/CompressedImage`, with `CameraInfo` and the body pose ground truth.
    #[arg(long)]
    pub bag: bool,
    /// Seed, instead of the mission's.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Keep every N-th camera frame (1 = all).
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// Image files: `jpg` (smaller) or `png` (lossless).
    #[arg(long, default_value = "jpg", value_parser = ["jpg", "png"])]
    pub format: String,
    /// JPEG quality, 1-100.
    #[arg(long, default_value_t = 90)]
    pub quality: u8,
    /// Write into an output folder that holds files: a dataset in it is replaced (its
    /// `cam0/` and `groundtruth/` are removed first).
    #[arg(long)]
    pub force: bool,
}

impl RecordArgs {
    /// Runs the mission and writes the dataset.
    ///
    /// # Errors
    /// A bad mission file or arguments, a mission that cannot start, or a failed write.
    pub fn execute(self) -> anyhow::Result<ExitCode> {
        if self.every == 0 {
            anyhow::bail!("--every 0: keep every N-th frame with N >= 1");
        }
        if !(1..=100).contains(&self.quality) {
            anyhow::bail!("--quality {}: expected 1 to 100", self.quality);
        }
        let mut file = SimMission::load(&self.mission).context("loading the mission")?;
        self.check_output()?;
        let perception = &mut file.mission.perception;
        perception.mode = PerceptionMode::Rendered;
        // Every camera frame drawn whole: no tracking window, no skipped search frames.
        perception.roi_tracking = false;
        perception.search_every_frames = 1;
        let spec = &file.mission;
        let cam = &spec.camera;
        let camera = quadboat::sim::camera::camera_model(cam);
        let mount = cam.mount();
        let rate_hz = cam.rate_hz / self.every as f64;
        let dataset = self.dataset_spec(spec)?;
        let sensor = SensorYaml::new(
            &camera,
            &mount,
            rate_hz,
            &format!("synthetic camera of mission {}", spec.name),
        );
        let format = if self.format == "png" {
            ImageFormat::Png
        } else {
            ImageFormat::Jpeg(self.quality)
        };
        if self.force {
            remove_old_recording(&self.out, self.bag)?;
        }
        let mut writer: Box<dyn FrameWriter> = if self.bag {
            Box::new(BagWriter::create(&self.out, &dataset, &sensor, format)?)
        } else {
            Box::new(EurocWriter::create(&self.out, &dataset, &sensor, format)?)
        };
        let mut seen = 0usize;
        let mut write_error: Option<anyhow::Error> = None;
        let output = run_mission_recording(
            &file,
            &super::run::mission_dir(&self.mission),
            self.seed,
            &mut Discard,
            |_| {},
            |f| {
                seen += 1;
                if write_error.is_some() || !(seen - 1).is_multiple_of(self.every) {
                    return;
                }
                let truth = FrameTruth {
                    T_world_body: Some(f.T_world_body),
                    tags: f
                        .frame
                        .truth
                        .iter()
                        .filter(|t| t.in_view)
                        .map(|t| TagGroundTruth {
                            id: t.id,
                            corners_px: t.corners_px,
                            T_cam_tag: t.T_cam_tag,
                        })
                        .collect(),
                };
                if let Err(e) = writer.write(f.time.0, &f.frame.image, &truth) {
                    write_error = Some(e.into());
                }
            },
        )
        .with_context(|| format!("starting {}", self.mission.display()))?;
        let frames = writer.finish()?;
        if let Some(e) = write_error {
            return Err(e.context(format!("writing {}", self.out.display())));
        }
        let mut out = std::io::stdout().lock();
        writeln!(
            out,
            "mission {} {:?}: {frames} frames ({seen} rendered) written to {}",
            spec.name,
            output.outcome,
            self.out.display()
        )?;
        if frames == 0 {
            eprintln!(
                "error: the mission rendered no camera frame (no step tracked a tagged target)"
            );
            return Ok(ExitCode::from(1));
        }
        Ok(ExitCode::SUCCESS)
    }
}

impl RecordArgs {
    /// Refuses an output that cannot take the recording: for a bag its folder (which may
    /// hold other files; the bag itself is never overwritten unless forced), for a dataset
    /// the folder under the output-folder policy.
    fn check_output(&self) -> anyhow::Result<()> {
        if self.bag {
            // A bag is a file: its folder may hold others; the bag itself is never overwritten
            // unless forced.
            let parent = self.out.parent().filter(|p| !p.as_os_str().is_empty());
            super::output::check_output_dir(
                "--out",
                parent.unwrap_or(Path::new(".")),
                super::output::Existing::WriteInto,
            )?;
        } else {
            super::output::check_output_dir(
                "--out",
                &self.out,
                super::output::Existing::forced(self.force),
            )?;
        }
        Ok(())
    }

    /// The dataset's description: its name, how it was recorded, the tags of the first
    /// tagged target's family.
    fn dataset_spec(
        &self,
        spec: &quadboat::mission::spec::MissionSpec,
    ) -> anyhow::Result<DatasetSpec> {
        let targets = &spec.world.targets;
        let tags: Vec<_> = targets.iter().flat_map(|t| t.tags.iter()).collect();
        let first = tags
            .first()
            .with_context(|| format!("{}: no target has a tag", self.mission.display()))?;
        let family = first
            .family
            .parse()
            .with_context(|| format!("{}: tag family", self.mission.display()))?;
        Ok(DatasetSpec {
            name: spec.name.clone(),
            description: format!(
                "recorded by `quadboat record {} --every {} --format {}{}{}` (seed {})",
                self.mission.display(),
                self.every,
                self.format,
                if self.bag { " --bag" } else { "" },
                if self.format == "png" {
                    String::new()
                } else {
                    format!(" --quality {}", self.quality)
                },
                self.seed.unwrap_or(spec.seed)
            ),
            tag_family: family,
            tags: tags
                .iter()
                .filter(|t| t.family == first.family)
                .map(|t| TagSpec {
                    id: t.id,
                    size_m: t.size_m,
                })
                .collect(),
            target_id: Some(first.id),
        })
    }
}

/// Removes what an earlier `record` wrote at `out`, for `--force`: a bag and its sidecar
/// (`--bag`), or a dataset folder's `cam0/` and `groundtruth/`; other files are left.
fn remove_old_recording(out: &Path, bag: bool) -> anyhow::Result<()> {
    if bag {
        for file in [out.to_path_buf(), SidecarYaml::path_for(out)] {
            if file.is_file() {
                std::fs::remove_file(&file)
                    .with_context(|| format!("removing the old bag's {}", file.display()))?;
            }
        }
        return Ok(());
    }
    for sub in ["cam0", "groundtruth"] {
        let path = out.join(sub);
        if path.is_dir() {
            std::fs::remove_dir_all(&path)
                .with_context(|| format!("removing the old dataset's {}", path.display()))?;
        }
    }
    Ok(())
}
