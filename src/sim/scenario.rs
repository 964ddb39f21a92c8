//! A mission run in the simulator.
//!
//! A mission file holds two readers' sections. The engine reads the mission
//! ([`MissionSpec`]: steps, control, camera, the shore and the targets by their tags); the
//! simulator reads its [`Scenario`] from the same file: the whole `world` section (boundary,
//! environment, obstacles, the targets' bodies) and the whole `localization` section (the
//! fix's noise and dropouts), and the `sim` section (the profile of imperfections:
//! [`crate::sim::realism`]). The engine's reader skips the simulator's keys in those two
//! sections and the simulator's rejects every key it does not know there, so a typo is caught
//! when the file is read both ways. [`SimMission`] is the file read both ways.
//!
//! [`build`] makes the [`SimPlant`] from the scenario, the camera and image effects and the
//! capture mechanism the mission's pickup describes, wraps it in the mission's sensor faults,
//! and [`run_mission`] hands it to the engine's run loop ([`crate::mission::runner::run`]),
//! which sees only the plant boundary.

use crate::config::{ConfigError, RangeError, Validate};
use crate::mission::runner::{run, Progress, RunError, RunOutput, RunStart};
use crate::mission::spec::{MissionSpec, StepAction};
use crate::model::Pose2;
use crate::perception::pipeline::PerceptionMode;
use crate::plant::faults::{FaultyPlant, Stream};
use crate::plant::Plant;
use crate::sim::camera::RecordedFrame;
use crate::sim::environment::EnvironmentParams;
use crate::sim::geometry::Obb;
use crate::sim::plant::{CaptureParams, SimParams, SimPlant};
use crate::sim::realism::SimSection;
use crate::sim::sensors::PoseFixParams;
use crate::sim::world::{Boundary, Obstacle, TargetParams, WorldParams, Zone};
use crate::telemetry::mcap_log::McapSetup;
use crate::telemetry::{McapLog, McapSettings, Scene, TelemetrySink, WriteError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The simulator's sections of a mission file. Top-level keys other than these three are the
/// mission's.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Scenario {
    /// The simulated world.
    #[serde(default)]
    pub world: WorldSpec,
    /// The simulated pose fix.
    #[serde(default)]
    pub localization: PoseFixParams,
    /// The imperfections of the simulated boat: a profile (calibrated unless given) and
    /// overrides.
    #[serde(default)]
    pub sim: SimSection,
}

/// The `world` section as the simulator reads it.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldSpec {
    /// Pool (default 6 m x 6 m) or open water.
    pub boundary: Boundary,
    /// The shore zone.
    pub shore: Option<Zone>,
    /// Current, wind, waves.
    pub environment: EnvironmentParams,
    /// Obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Floating targets.
    pub targets: Vec<TargetParams>,
}

impl WorldSpec {
    /// The simulator's world parameters.
    pub fn world_params(&self) -> WorldParams {
        WorldParams {
            boundary: self.boundary.clone(),
            shore: self.shore.clone(),
            obstacles: self.obstacles.clone(),
            targets: self.targets.clone(),
        }
    }
}

impl Validate for Scenario {
    fn validate(&self) -> Result<(), RangeError> {
        let w = &self.world;
        w.world_params().validate().map_err(|e| e.within("world"))?;
        w.environment
            .validate()
            .map_err(|e| e.within("world.environment"))?;
        self.localization
            .validate()
            .map_err(|e| e.within("localization"))?;
        self.sim.validate()
    }
}

/// A mission file read by the engine and by the simulator.
#[derive(Debug, Clone, PartialEq)]
pub struct SimMission {
    /// The engine's mission.
    pub mission: MissionSpec,
    /// The simulator's world and pose fix.
    pub scenario: Scenario,
}

impl SimMission {
    /// Loads a mission file for the simulator: the mission (and the vehicle file it names),
    /// then the scenario.
    ///
    /// # Errors
    /// [`ConfigError`] with the file, line and column, from whichever reader rejects it.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        Self::parse(&crate::config::read_text(path)?, path)
    }

    /// [`SimMission::load`] of a file's `text` already read from `path` (which locates the
    /// vehicle file and names the file in errors).
    ///
    /// # Errors
    /// As [`SimMission::load`].
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let mission = MissionSpec::parse(text, path)?;
        let scenario = crate::config::parse_yaml(text, path)?;
        let file = Self { mission, scenario };
        file.check_in_pool()
            .map_err(|error| ConfigError::range_in(text, path, error))?;
        Ok(file)
    }

    /// In a pool, the start and every target lie inside its walls (a start outside passed
    /// `check` and failed the run at once).
    ///
    /// # Errors
    /// A [`RangeError`] at the position outside.
    pub fn check_in_pool(&self) -> Result<(), RangeError> {
        let Boundary::Pool { size_x_m, size_y_m } = self.scenario.world.boundary else {
            return Ok(());
        };
        let inside =
            |p: &[f64; 2]| (0.0..=size_x_m).contains(&p[0]) && (0.0..=size_y_m).contains(&p[1]);
        let expected =
            format!("a point inside the pool: x in [0, {size_x_m}], y in [0, {size_y_m}] m");
        let start = &self.mission.start.position_m;
        if !inside(start) {
            return Err(RangeError::new(
                "start.position_m",
                format!("[{}, {}]", start[0], start[1]),
                expected,
            ));
        }
        for (i, t) in self.mission.world.targets.iter().enumerate() {
            if !inside(&t.position_m) {
                return Err(RangeError::new(
                    format!("world.targets[{i}].position_m"),
                    format!("[{}, {}]", t.position_m[0], t.position_m[1]),
                    expected,
                ));
            }
        }
        Ok(())
    }

    /// Reads a mission document (a YAML tree) both ways and checks both.
    ///
    /// # Errors
    /// serde's message (unknown field, wrong type) or the range error.
    pub fn from_value(value: &serde_yaml::Value) -> Result<Self, String> {
        if let Some(e) = crate::config::number_error_in(value) {
            return Err(e.to_string());
        }
        fn read<T: serde::de::DeserializeOwned + Validate>(
            value: &serde_yaml::Value,
        ) -> Result<T, String> {
            let spec: T = serde_yaml::from_value(value.clone()).map_err(|e| e.to_string())?;
            spec.validate().map_err(|e| e.to_string())?;
            Ok(spec)
        }
        let file = Self {
            mission: read(value)?,
            scenario: read(value)?,
        };
        file.check_in_pool().map_err(|e| e.to_string())?;
        Ok(file)
    }
}

/// Mixed into the run seed for the fault noise.
const FAULT_SEED: u64 = 0xFA17;

/// How far above a pickup's lowered body top the body may stop and still take hold, m.
const CAPTURE_HEIGHT_MARGIN_M: f64 = 0.02;

/// The simulator's parameters for `file`.
pub fn sim_params(file: &SimMission) -> SimParams {
    let spec = &file.mission;
    SimParams {
        physics_rate_hz: spec.control.physics_rate_hz,
        pose_fix: file.scenario.localization.clone(),
        environment: file.scenario.world.environment.clone(),
        world: file.scenario.world.world_params(),
        camera: spec.camera.clone(),
        perception: spec.perception.clone(),
        capture: capture_params(spec),
        realism: file.scenario.sim.realism(),
    }
}

/// The capture mechanism the mission's first pickup step describes (its capture radius, its
/// lowered height), or the default one.
fn capture_params(spec: &MissionSpec) -> CaptureParams {
    spec.steps
        .iter()
        .find_map(|s| match &s.action {
            StepAction::Pickup(p) => Some(p),
            _ => None,
        })
        .map_or_else(CaptureParams::default, |p| CaptureParams {
            radius_m: p.capture_radius_m,
            max_body_top_m: p.lowered_body_top_m + CAPTURE_HEIGHT_MARGIN_M,
        })
}

/// The mission's start pose.
pub fn start_pose(spec: &MissionSpec) -> Pose2 {
    Pose2::new(
        spec.start.position_m[0],
        spec.start.position_m[1],
        spec.start.yaw_rad,
    )
}

/// The scene of the world, for plots.
pub fn scene_of(world: &WorldSpec) -> Scene {
    let mut scene = Scene::default();
    if let Boundary::Pool { size_x_m, size_y_m } = world.boundary {
        scene.pool = Some([0.0, 0.0, size_x_m, size_y_m]);
    }
    let poly = |o: &Obb| o.corners().map(|c| [c.x, c.y]).to_vec();
    if let Some(z) = &world.shore {
        scene
            .polygons
            .push(("shore".into(), poly(&Obb::of_zone(z))));
    }
    for (i, o) in world.obstacles.iter().enumerate() {
        for b in o.plan_boxes() {
            scene
                .polygons
                .push((format!("{} {i}", o.label()), poly(&b)));
        }
    }
    for t in &world.targets {
        scene
            .discs
            .push((t.name.clone(), t.position_m, t.diameter_m / 2.0));
    }
    scene
}

/// The body's and hulls' plan-view boxes of `footprint` as polygons in the body frame.
fn footprint_outline(footprint: &crate::sim::world::VehicleFootprint) -> Vec<Vec<[f64; 2]>> {
    std::iter::once(&footprint.body)
        .chain(&footprint.hulls)
        .map(|b| b.corners().map(|c| [c.x, c.y]).to_vec())
        .collect()
}

/// The simulated plant of `spec` with its sensor faults, and where the run starts.
///
/// # Errors
/// [`RunError`] for a bad vehicle file or invalid simulation parameters.
pub fn build(
    file: &SimMission,
    mission_dir: &Path,
    seed: u64,
) -> Result<(FaultyPlant<SimPlant>, RunStart), RunError> {
    let spec = &file.mission;
    let start = run_start(file, mission_dir, seed)?;
    let plant = SimPlant::new(
        start.vehicle.clone(),
        sim_params(file),
        start.pose,
        start.posture,
        seed,
    )?;
    let realism = file.scenario.sim.realism();
    let plant = FaultyPlant::new(plant, spec.faults.clone(), seed ^ FAULT_SEED)
        .with_latency(Stream::Camera, realism.camera_latency_s)
        .with_latency(Stream::PoseFix, realism.pose_fix_latency_s);
    Ok((plant, start))
}

/// Where a run of `file` starts, whatever plant it runs on: the vehicle, the mission's start
/// pose and posture, and the scene (the file's world, for the top view).
///
/// # Errors
/// [`RunError`] for a bad vehicle file.
pub fn run_start(file: &SimMission, mission_dir: &Path, seed: u64) -> Result<RunStart, RunError> {
    start_in(
        &file.mission,
        scene_of(&file.scenario.world),
        mission_dir,
        seed,
    )
}

/// The radius a target of unknown size is drawn with in the top view of a run on a plant
/// other than the simulator, m.
pub const TARGET_MARKER_RADIUS_M: f64 = 0.1;

/// Where a run of `spec` starts on a plant other than the simulator, which knows of the
/// world only what the mission says: the shore and the targets' reported positions (drawn
/// [`TARGET_MARKER_RADIUS_M`] wide).
///
/// # Errors
/// [`RunError`] for a bad vehicle file.
pub fn engine_run_start(
    spec: &MissionSpec,
    mission_dir: &Path,
    seed: u64,
) -> Result<RunStart, RunError> {
    let mut scene = Scene::default();
    if let Some(z) = &spec.world.shore {
        let corners = Obb::of_zone(z).corners().map(|c| [c.x, c.y]).to_vec();
        scene.polygons.push(("shore".into(), corners));
    }
    for t in &spec.world.targets {
        scene
            .discs
            .push((t.name.clone(), t.position_m, TARGET_MARKER_RADIUS_M));
    }
    start_in(spec, scene, mission_dir, seed)
}

/// The start of `spec` in `scene`, with the vehicle's footprint at its start posture.
fn start_in(
    spec: &MissionSpec,
    scene: Scene,
    mission_dir: &Path,
    seed: u64,
) -> Result<RunStart, RunError> {
    let vehicle = spec.resolve_vehicle(mission_dir)?;
    let posture = spec.start.posture.posture(&vehicle);
    let pose = start_pose(spec);
    let scene = Scene {
        footprint: footprint_outline(&crate::sim::plant::footprint(&vehicle, &posture)),
        ..scene
    };
    Ok(RunStart {
        vehicle,
        pose,
        posture,
        seed,
        scene,
    })
}

/// Runs a mission in the simulator. `mission_dir` resolves relative paths; `seed` overrides
/// the mission's; the telemetry streams into `sink`; `progress` is called about once per
/// simulated second.
///
/// # Errors
/// [`RunError`] when the run cannot start (bad vehicle file, invalid parameters). A mission
/// that starts always returns its output, failed or not.
pub fn run_mission(
    file: &SimMission,
    mission_dir: &Path,
    seed: Option<u64>,
    sink: &mut dyn TelemetrySink,
    progress: impl FnMut(&Progress),
) -> Result<RunOutput, RunError> {
    let spec = &file.mission;
    let (plant, start) = build(file, mission_dir, seed.unwrap_or(spec.seed))?;
    run(spec, start, plant, sink, progress, |_, _| {})
}

/// [`run_mission`], handing each whole rendered camera frame (rendered perception mode)
/// with its truth to `on_frame`, for `quadboat record`.
///
/// # Errors
/// As [`run_mission`].
pub fn run_mission_recording(
    file: &SimMission,
    mission_dir: &Path,
    seed: Option<u64>,
    sink: &mut dyn TelemetrySink,
    progress: impl FnMut(&Progress),
    mut on_frame: impl FnMut(RecordedFrame),
) -> Result<RunOutput, RunError> {
    let spec = &file.mission;
    let (mut plant, start) = build(file, mission_dir, seed.unwrap_or(spec.seed))?;
    plant.inner_mut().record_frames();
    run(spec, start, plant, sink, progress, |p, _| {
        if let Some(frame) = p.inner_mut().take_recorded_frame() {
            on_frame(frame);
        }
    })
}

/// Starts `dir/run.mcap` for a run of `spec` from `start`: its scene, the camera model and
/// mount of the mission's camera section.
///
/// # Errors
/// [`WriteError`] naming the file.
pub fn create_mcap_log(
    dir: &Path,
    spec: &MissionSpec,
    start: &RunStart,
    settings: McapSettings,
) -> Result<McapLog, WriteError> {
    let camera = crate::sim::camera::camera_model(&spec.camera);
    let setup = McapSetup {
        scene: &start.scene,
        camera: &camera,
        T_body_cam: spec.camera.mount().T_body_cam,
        settings,
    };
    McapLog::create(dir, &setup)
}

/// Runs `spec` on a plant [`build`] made, as [`run_mission`] does, and hands every whole
/// rendered camera frame (rendered perception mode) to `sink` as well
/// ([`TelemetrySink::camera_frame`]), for `run.mcap`. Keeping the frames changes nothing
/// else of the run.
///
/// # Errors
/// As [`run_mission`].
pub fn run_with_frames(
    spec: &MissionSpec,
    start: RunStart,
    mut plant: FaultyPlant<SimPlant>,
    sink: &mut dyn TelemetrySink,
    progress: impl FnMut(&Progress),
) -> Result<RunOutput, RunError> {
    if spec.perception.mode == PerceptionMode::Rendered {
        plant.inner_mut().record_frames();
    }
    run(spec, start, plant, sink, progress, |p, sink| {
        if let Some(f) = p.inner_mut().take_recorded_frame() {
            sink.camera_frame(p.time().0, f.time.0, &f.frame.image);
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::sensors::PoseFixKind;

    fn missions_dir() -> &'static Path {
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/missions"))
    }

    #[test]
    fn the_engine_and_the_simulator_each_read_their_part_of_one_file() {
        let file = SimMission::load(&missions_dir().join("pickup-outdoor.yaml")).unwrap();
        let (mission, scenario) = (&file.mission, &file.scenario);
        // The engine: the target by its tag and reported position, the shore, the fix rate.
        assert_eq!(mission.world.targets.len(), 1);
        let target = &mission.world.targets[0];
        assert_eq!(target.name, "buoy");
        assert_eq!(target.position_m, [2.5, 0.8]);
        assert_eq!(target.tags[0].size_m, 0.12);
        assert_eq!(mission.world.shore.as_ref().unwrap().centre_m, [6.0, 0.0]);
        assert_eq!(mission.localization.rate_hz, 10.0);
        // The simulator: the same target's body, the water, the wind and the fix's noise.
        let body = &scenario.world.targets[0];
        assert_eq!((body.name.as_str(), body.position_m), ("buoy", [2.5, 0.8]));
        assert_eq!((body.mass_kg, body.diameter_m), (2.0, 0.14));
        assert_eq!(scenario.world.boundary, Boundary::OpenWater);
        assert_eq!(scenario.world.environment.wind.mean_speed_mps, 3.0);
        assert_eq!(scenario.localization.kind, PoseFixKind::Gps);
        assert_eq!(scenario.localization.position_noise_m, 0.02);
        assert_eq!(scenario.world.shore, mission.world.shore);
    }

    #[test]
    fn a_mission_without_a_simulated_world_reads_the_same_for_both() {
        let text = "name: bare\nsteps:\n  - name: hold\n    wait: {duration_s: 1}\n";
        let value: serde_yaml::Value = serde_yaml::from_str(text).unwrap();
        let file = SimMission::from_value(&value).unwrap();
        assert!(file.mission.world.targets.is_empty());
        assert_eq!(file.mission.localization.rate_hz, 100.0);
        assert_eq!(file.scenario, Scenario::default());
        assert_eq!(
            file.mission.localization.rate_hz,
            file.scenario.localization.rate_hz
        );
    }

    #[test]
    fn a_value_the_simulator_rejects_is_an_error_of_the_whole_file() {
        let text = "name: bad\nworld: {environment: {wind: {mean_speed_mps: -1}}}\n\
                    steps:\n  - name: hold\n    wait: {duration_s: 1}\n";
        let value: serde_yaml::Value = serde_yaml::from_str(text).unwrap();
        let err = SimMission::from_value(&value).unwrap_err();
        assert!(
            err.contains("world.environment.wind.mean_speed_mps"),
            "{err}"
        );
        // The engine alone has no opinion on the wind.
        assert!(serde_yaml::from_value::<MissionSpec>(value).is_ok());
    }
}
