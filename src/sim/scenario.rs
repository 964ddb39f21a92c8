//! A mission run in the simulator: the [`SimPlant`] built from the parts of a mission file
//! that describe the simulated world (world, localisation, camera and image effects, the
//! capture mechanism), wrapped in the mission's sensor faults, and handed to the engine's run
//! loop ([`crate::mission::runner::run`]), which sees only the plant boundary.

use crate::mission::runner::{run, Progress, RunError, RunOutput, RunStart};
use crate::mission::spec::{MissionSpec, StepAction};
use crate::model::Pose2;
use crate::plant::faults::FaultyPlant;
use crate::sim::camera::RecordedFrame;
use crate::sim::geometry::Obb;
use crate::sim::plant::{CaptureParams, SimParams, SimPlant};
use crate::sim::world::Boundary;
use crate::telemetry::Scene;
use std::path::Path;

/// Mixed into the run seed for the fault noise.
const FAULT_SEED: u64 = 0xFA17;

/// How far above a pickup's lowered body top the body may stop and still take hold, m.
const CAPTURE_HEIGHT_MARGIN_M: f64 = 0.02;

/// The simulator's parameters for `spec`.
pub fn sim_params(spec: &MissionSpec) -> SimParams {
    SimParams {
        physics_rate_hz: spec.control.physics_rate_hz,
        pose_fix: spec.localization.clone(),
        environment: spec.world.environment.clone(),
        world: spec.world.world_params(),
        camera: spec.camera.clone(),
        perception: spec.perception.clone(),
        capture: capture_params(spec),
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
pub fn scene_of(spec: &MissionSpec) -> Scene {
    let mut scene = Scene::default();
    if let Boundary::Pool { size_x_m, size_y_m } = spec.world.boundary {
        scene.pool = Some([0.0, 0.0, size_x_m, size_y_m]);
    }
    let poly = |o: &Obb| o.corners().map(|c| [c.x, c.y]).to_vec();
    if let Some(z) = &spec.world.shore {
        scene.polygons.push(("shore".into(), poly(&z.obb())));
    }
    for (i, o) in spec.world.obstacles.iter().enumerate() {
        for b in o.plan_boxes() {
            scene
                .polygons
                .push((format!("{} {i}", o.label()), poly(&b)));
        }
    }
    for t in &spec.world.targets {
        scene
            .discs
            .push((t.name.clone(), t.position_m, t.diameter_m / 2.0));
    }
    scene
}

/// The simulated plant of `spec` with its sensor faults, and where the run starts.
///
/// # Errors
/// [`RunError`] for a bad vehicle file or invalid simulation parameters.
pub fn build(
    spec: &MissionSpec,
    mission_dir: &Path,
    seed: u64,
) -> Result<(FaultyPlant<SimPlant>, RunStart), RunError> {
    let vehicle = spec.resolve_vehicle(mission_dir)?;
    let posture = spec.start.posture.posture(&vehicle);
    let pose = start_pose(spec);
    let plant = SimPlant::new(vehicle.clone(), sim_params(spec), pose, posture, seed)?;
    let plant = FaultyPlant::new(plant, spec.faults.clone(), seed ^ FAULT_SEED);
    let start = RunStart {
        vehicle,
        pose,
        posture,
        seed,
        scene: scene_of(spec),
    };
    Ok((plant, start))
}

/// Runs a mission in the simulator. `mission_dir` resolves relative paths; `seed` overrides
/// the mission's; `progress` is called about once per simulated second.
///
/// # Errors
/// [`RunError`] when the run cannot start (bad vehicle file, invalid parameters). A mission
/// that starts always returns its output, failed or not.
pub fn run_mission(
    spec: &MissionSpec,
    mission_dir: &Path,
    seed: Option<u64>,
    progress: impl FnMut(&Progress),
) -> Result<RunOutput, RunError> {
    let (plant, start) = build(spec, mission_dir, seed.unwrap_or(spec.seed))?;
    run(spec, start, plant, progress, |_| {})
}

/// [`run_mission`], handing each whole rendered camera frame (rendered perception mode)
/// with its truth to `on_frame`, for `quadboat record`.
///
/// # Errors
/// As [`run_mission`].
pub fn run_mission_recording(
    spec: &MissionSpec,
    mission_dir: &Path,
    seed: Option<u64>,
    progress: impl FnMut(&Progress),
    mut on_frame: impl FnMut(RecordedFrame),
) -> Result<RunOutput, RunError> {
    let (mut plant, start) = build(spec, mission_dir, seed.unwrap_or(spec.seed))?;
    plant.inner_mut().record_frames();
    run(spec, start, plant, progress, |p| {
        if let Some(frame) = p.inner_mut().take_recorded_frame() {
            on_frame(frame);
        }
    })
}
