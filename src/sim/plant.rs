//! [`SimPlant`]: the simulated vehicle, implementing [`Plant`].
//!
//! Each physics step (200 Hz by default) it advances the environment's random processes,
//! turns the thruster commands into forces (duty cycles through the regulators' PWM curve,
//! then the thrusters' lag and limits), moves the joints, rebuilds the thruster layout and the
//! collision footprint from the leg kinematics when the posture changed, integrates the rigid
//! body with RK4 under thrust, wind, waves and current, drifts the free targets, carries the
//! picked-up one, and records every new collision.
//!
//! Its sensors are what the real boat carries: the pose fix at its rate, the joint encoders,
//! the camera (frames or tag corners, [`crate::sim::camera`]) at its rate while the engine
//! streams it, the payload switch that closes while a target is held (the capture itself is
//! decided here, physically: [`CaptureParams`]) and bump sensors for hard contacts. The
//! truth (true state, targets, every contact) is offered apart, for scoring. A run is a pure function of the vehicle,
//! the world, the environment, the commands and the seed.

use crate::config::{check_range, RangeError, Validate};
use crate::control::allocation::{pwm::thrust_from_duty, ThrusterLayout};
use crate::control::kinematics::{hull_pose_body, posture_figures, LegId};
use crate::model::hydro::HydroParams;
use crate::model::ThrusterParams;
use crate::model::{Period, Pose2, Posture, SimTime, Twist2, VehicleParams};
use crate::perception::apriltag::TagFamily;
use crate::perception::pipeline::{CameraSpec, PerceptionSpec};
use crate::perception::render::TagInstance;
use crate::plant::{
    BodyPart, CaptureTruth, Commands, ContactTruth, ContactWith, Plant, PlantError, Sensors,
    Stamped, TargetTruth, ThrusterCommand, Truth, TruthEvent,
};
use crate::sim::actuators::{JointServos, ThrusterBank};
use crate::sim::camera::{RecordedFrame, SimCamera, T_target_tag};
use crate::sim::dynamics::{Dynamics, RigidBodyState};
use crate::sim::environment::{
    CurrentParams, Environment, EnvironmentParams, WaveMotion, WaveParams, WindParams,
};
use crate::sim::geometry::Obb;
use crate::sim::realism::{Disturbance, Realism};
use crate::sim::sensors::{body_pose_3d, PoseFixParams, PoseSensor};
use crate::sim::world::{Collision, Contact, VehicleFootprint, VehiclePart, World, WorldParams};
use nalgebra::{Isometry3, Matrix3x4, Translation3, UnitQuaternion, Vector2, Vector3, Vector4};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::str::FromStr;

/// Everything that configures a simulation besides the vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimParams {
    /// Physics rate, Hz (200 by default).
    pub physics_rate_hz: f64,
    /// The pose fix.
    pub pose_fix: PoseFixParams,
    /// Current, wind and waves.
    pub environment: EnvironmentParams,
    /// Pool or open water, shore, obstacles, targets.
    pub world: WorldParams,
    /// The camera: optics, rate, mount and image effects.
    pub camera: CameraSpec,
    /// What the camera delivers (`mode`) and the corner model's noise and detection rate.
    pub perception: PerceptionSpec,
    /// When a lowered body takes hold of a target.
    pub capture: CaptureParams,
    /// The sensing and actuation imperfections and the hydrodynamic uncertainty (none by
    /// default: [`Realism::ideal`]).
    pub realism: Realism,
}

impl Default for SimParams {
    fn default() -> Self {
        Self {
            physics_rate_hz: 200.0,
            pose_fix: PoseFixParams::default(),
            environment: EnvironmentParams::default(),
            world: WorldParams::default(),
            camera: CameraSpec::default(),
            perception: PerceptionSpec::default(),
            capture: CaptureParams::default(),
            realism: Realism::ideal(),
        }
    }
}

/// How a target comes to be held: the body is lowered over it until its top is at most
/// `max_body_top_m` above the water; when the legs start lifting again, a target whose centre
/// is within `radius_m` of the body centre is caught between the hulls and lifted with the
/// body, and the payload switch under the body closes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CaptureParams {
    /// Largest distance of the target's centre from the body centre that is caught, m.
    pub radius_m: f64,
    /// The body top must come down to this height above the water, m.
    pub max_body_top_m: f64,
}

impl Default for CaptureParams {
    fn default() -> Self {
        Self {
            radius_m: 0.10,
            max_body_top_m: 0.32,
        }
    }
}

impl Validate for CaptureParams {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("radius_m", self.radius_m, 0.0, 2.0)?;
        check_range("max_body_top_m", self.max_body_top_m, 0.0, 2.0)
    }
}

impl SimParams {
    /// Rough open water with every disturbance on: a 0.05 m/s current varying by 0.02 m/s
    /// (30 s correlation), 6 m/s wind with 1.5 m/s gusts (3 s), 0.15 m significant waves of
    /// 2 s peak period. The simulator's determinism tests and its benchmark use it.
    pub fn stormy_open_water() -> Self {
        Self {
            world: WorldParams {
                boundary: crate::sim::world::Boundary::OpenWater,
                ..WorldParams::default()
            },
            environment: EnvironmentParams {
                current: CurrentParams {
                    speed_mps: 0.05,
                    direction_rad: 1.0,
                    variation_sigma_mps: 0.02,
                    variation_tau_s: 30.0,
                },
                wind: WindParams {
                    mean_speed_mps: 6.0,
                    direction_rad: -0.5,
                    gust_sigma_mps: 1.5,
                    gust_tau_s: 3.0,
                },
                waves: WaveParams {
                    significant_height_m: 0.15,
                    peak_period_s: 2.0,
                    ..WaveParams::default()
                },
                ..EnvironmentParams::default()
            },
            ..Self::default()
        }
    }
}

impl Validate for SimParams {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("physics_rate_hz", self.physics_rate_hz, 10.0, 10_000.0)?;
        self.pose_fix.validate().map_err(|e| e.within("pose_fix"))?;
        self.environment
            .validate()
            .map_err(|e| e.within("environment"))?;
        self.world.validate().map_err(|e| e.within("world"))?;
        self.camera.validate().map_err(|e| e.within("camera"))?;
        self.perception
            .validate()
            .map_err(|e| e.within("perception"))?;
        self.capture.validate().map_err(|e| e.within("capture"))?;
        self.realism.validate().map_err(|e| e.within("sim"))
    }
}

/// A collision and when it started.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CollisionEvent {
    /// When the contact began.
    pub time: SimTime,
    /// What touched what.
    pub collision: Collision,
}

/// The vehicle's collision footprint in a posture, from the leg kinematics: the body box, one
/// box per hull (its length along its heading, its beam across) and the heights.
pub fn footprint(params: &VehicleParams, posture: &Posture) -> VehicleFootprint {
    let fig = posture_figures(params, posture);
    let b = &params.body;
    let hulls = std::array::from_fn(|j| {
        let hull = hull_pose_body(params, LegId::ALL[j], &posture.legs[j]);
        Obb::new(
            hull.position_body_m.xy(),
            params.hull.length_m,
            params.hull.beam_m,
            hull.heading_rad,
        )
    });
    VehicleFootprint {
        body: Obb::new(
            Vector2::zeros(),
            2.0 * b.half_length_m,
            2.0 * b.half_width_m,
            0.0,
        ),
        hulls,
        body_top_m: fig.body_top_m,
        body_underside_m: fig.body_underside_m,
        hull_top_m: params.hull.lep_above_waterline_m,
    }
}

/// The simulated vehicle in its world.
#[derive(Debug, Clone)]
pub struct SimPlant {
    vehicle: VehicleParams,
    /// The plant's own hydrodynamics (the vehicle file's, perturbed by the realism's
    /// uncertainty): the dynamics and the wind and wave loads use these.
    hydro: HydroParams,
    /// The plant's speed controllers: the vehicle file's, with the realism's extra dead band.
    esc: ThrusterParams,
    /// The realism's duty resolution, percent (0: continuous).
    duty_step_pct: f64,
    /// Frame drops: the probability and their random stream.
    frame_drop: Option<(f64, ChaCha8Rng)>,
    /// The unmodelled force and moment (none in the ideal twin).
    disturbance: Option<Disturbance>,
    dynamics: Dynamics,
    environment: Environment,
    world: World,
    thrusters: ThrusterBank,
    joints: JointServos,
    pose_sensor: PoseSensor,
    state: RigidBodyState,
    time: SimTime,
    period: Period,
    commands: Commands,
    layout_posture: Posture,
    mapping: Matrix3x4<f64>,
    footprint: VehicleFootprint,
    active_contacts: Vec<Collision>,
    collisions: Vec<CollisionEvent>,
    carried: Option<usize>,
    wave_wrench: Vector3<f64>,
    camera: SimCamera,
    camera_period: Period,
    next_frame: SimTime,
    fix_period: Period,
    next_fix: SimTime,
    capture: CaptureState,
    /// Collisions already reported by the bump sensors.
    bumps_reported: usize,
    /// Contacts begun and captures judged, for the truth channel.
    truth_events: Vec<TruthEvent>,
    /// Each target's tags: family and `T_target_tag` (`None` for an unknown family, which
    /// the mission check rejects).
    tag_mounts: Vec<Vec<Option<TagMount>>>,
}

/// A tag's family and its pose on its target, `T_target_tag`.
type TagMount = (TagFamily, Isometry3<f64>);

/// The capture mechanism's state (see [`CaptureParams`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct CaptureState {
    params: CaptureParams,
    /// The body top at the last layout rebuild (the lowest since it last rose), m.
    body_top_m: f64,
    /// Where the body is in a lowering.
    phase: CapturePhase,
}

/// The phases of one lowering: a capture is judged once, when a lowered body starts rising,
/// and again only after the body has been up and come down again.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CapturePhase {
    /// Above the capture height.
    Up,
    /// Down at the capture height, not yet rising.
    Lowered,
    /// Rising from the capture height: judged.
    Judged,
}

/// The first-order wave force is refreshed at this period and held in between (evaluated at
/// the middle of each hold). Waves here have periods of 0.5 s and more, so 20 ms holds change
/// the force by under 1 % of its amplitude, and the sea's tens of sines leave the 200 Hz
/// physics loop.
const WAVE_FORCE_PERIOD: Period = Period(20_000_000);

/// Joint motion below which the thruster layout and the footprint are not rebuilt, rad. The
/// joint loops keep the joints creeping by tiny amounts; rebuilding the layout from the leg
/// kinematics at every physics step for them cost a third of a mission's run time, while a
/// 1e-4 rad change moves a thrust direction by 1e-4 rad and a hull by under 0.1 mm.
const LAYOUT_REBUILD_RAD: f64 = 1e-4;

fn posture_moved(a: &Posture, b: &Posture) -> bool {
    a.legs.iter().zip(&b.legs).any(|(p, q)| {
        (p.hee_rad - q.hee_rad).abs() > LAYOUT_REBUILD_RAD
            || (p.hfe_rad - q.hfe_rad).abs() > LAYOUT_REBUILD_RAD
            || (p.kfe_rad - q.kfe_rad).abs() > LAYOUT_REBUILD_RAD
            || (p.aee_rad - q.aee_rad).abs() > LAYOUT_REBUILD_RAD
    })
}

/// How far a lowered body must rise again before the hulls have closed around a target, m:
/// more than the joint loops' overshoot at the bottom of a lowering.
const CAPTURE_RISE_M: f64 = 0.003;

/// Mixed into the run seed for the camera's noise streams.
const CAMERA_SEED: u64 = 0xC0FFEE;

/// Derives independent stream seeds from one run seed (SplitMix64 finaliser), so that adding
/// a random source never shifts another's stream.
fn stream_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl SimPlant {
    /// A simulation of `vehicle` in `sim`, starting at `start` in `posture`, seeded by `seed`.
    ///
    /// # Errors
    /// [`RangeError`] for invalid parameters (the physics rate among them).
    pub fn new(
        vehicle: VehicleParams,
        sim: SimParams,
        start: Pose2,
        posture: Posture,
        seed: u64,
    ) -> Result<Self, RangeError> {
        vehicle.validate()?;
        sim.validate()?;
        let period = Period::from_hz(sim.physics_rate_hz)
            .ok_or_else(|| RangeError::new("physics_rate_hz", sim.physics_rate_hz, "> 0"))?;
        let realism = sim.realism;
        let joints = JointServos::new(&vehicle.joint_limits, &vehicle.actuators, &posture)
            .with_backlash(realism.joint_backlash_rad);
        let posture = *joints.posture();
        let camera_period = Period::from_hz(sim.camera.rate_hz)
            .ok_or_else(|| RangeError::new("camera.rate_hz", sim.camera.rate_hz, "> 0"))?;
        let fix_period = Period::from_hz(sim.pose_fix.rate_hz)
            .ok_or_else(|| RangeError::new("pose_fix.rate_hz", sim.pose_fix.rate_hz, "> 0"))?;
        let footprint = footprint(&vehicle, &posture);
        let hydro = realism.plant_hydro(
            &vehicle.hydro,
            &mut ChaCha8Rng::seed_from_u64(stream_seed(seed, 4)),
        );
        let mut esc = vehicle.thruster.clone();
        esc.pwm.deadband_pct += realism.thruster_extra_deadband_pct;
        esc.validate().map_err(|e| {
            RangeError::new(
                "sim.thruster_extra_deadband_pct",
                realism.thruster_extra_deadband_pct,
                format!("a dead band the vehicle's PWM map leaves room for ({e})"),
            )
        })?;
        Ok(Self {
            camera: SimCamera::new(&sim.camera, &sim.perception, seed ^ CAMERA_SEED)
                .with_exposure_smear(realism.camera_exposure_s, stream_seed(seed, 6)),
            camera_period,
            next_frame: SimTime::ZERO,
            fix_period,
            next_fix: SimTime::ZERO,
            capture: CaptureState {
                params: sim.capture,
                body_top_m: footprint.body_top_m,
                phase: CapturePhase::Up,
            },

            bumps_reported: 0,
            truth_events: Vec::new(),
            tag_mounts: sim
                .world
                .targets
                .iter()
                .map(|t| {
                    t.tags
                        .iter()
                        .map(|tag| {
                            let family = TagFamily::from_str(&tag.family).ok()?;
                            Some((family, T_target_tag(tag)))
                        })
                        .collect()
                })
                .collect(),
            dynamics: Dynamics::new(hydro.clone(), vehicle.mass_kg),
            hydro,
            esc,
            duty_step_pct: realism.pwm_duty_step_pct,
            frame_drop: (realism.camera_frame_drop_probability > 0.0).then(|| {
                (
                    realism.camera_frame_drop_probability,
                    ChaCha8Rng::seed_from_u64(stream_seed(seed, 5)),
                )
            }),
            disturbance: Disturbance::new(&realism, stream_seed(seed, 7)),
            environment: Environment::new(sim.environment, stream_seed(seed, 1)),
            world: World::new(sim.world),
            thrusters: ThrusterBank::new(&vehicle.thruster, &vehicle.actuators)
                .with_realism(&realism, stream_seed(seed, 3)),
            pose_sensor: PoseSensor::new(sim.pose_fix, stream_seed(seed, 2)),
            joints,
            state: RigidBodyState {
                pose: start,
                twist: Twist2::default(),
            },
            time: SimTime::ZERO,
            period,
            commands: Commands::stop(),
            layout_posture: posture,
            mapping: ThrusterLayout::from_kinematics(&vehicle, &posture).mapping_matrix(),
            footprint,
            active_contacts: Vec::new(),
            collisions: Vec::new(),
            carried: None,
            wave_wrench: Vector3::zeros(),
            vehicle,
        })
    }

    /// The true rigid-body state.
    pub fn state(&self) -> &RigidBodyState {
        &self.state
    }

    /// The true posture (joint angles).
    pub fn posture(&self) -> &Posture {
        self.joints.posture()
    }

    /// The forces the thrusters produce now, N.
    pub fn thrust_n(&self) -> [f64; 4] {
        self.thrusters.thrust_n()
    }

    /// The body-frame wrench the thrusters apply now, `[X, Y, N]`.
    pub fn thruster_wrench(&self) -> Vector3<f64> {
        self.mapping * Vector4::from(self.thrusters.thrust_n())
    }

    /// The world (targets, obstacles).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The environment.
    pub fn environment(&self) -> &Environment {
        &self.environment
    }

    /// The collision footprint of the current posture.
    pub fn footprint(&self) -> &VehicleFootprint {
        &self.footprint
    }

    /// Every collision that has begun so far, in order.
    pub fn collisions(&self) -> &[CollisionEvent] {
        &self.collisions
    }

    /// The physics period.
    pub fn period(&self) -> Period {
        self.period
    }

    /// The wave motion of the body now.
    pub fn wave_motion(&self) -> WaveMotion {
        self.environment
            .wave_motion(self.time.as_secs_f64(), &self.state)
    }

    /// The body's 3-D pose in the inertial frame now (`T_world_body`), waves included.
    pub fn body_pose_3d(&self) -> Isometry3<f64> {
        body_pose_3d(&self.state.pose, &self.wave_motion())
    }

    /// Lifts target `i` onto the vehicle: it moves with the body and its mass is added to
    /// the vehicle's (a disc of its diameter about the centre for the yaw inertia). Returns
    /// false if there is no such target or one is already carried.
    pub fn attach_target(&mut self, i: usize) -> bool {
        if self.carried.is_some() {
            return false;
        }
        let Some(p) = self.world.params().targets.get(i).cloned() else {
            return false;
        };
        if let Some(t) = self.world.target_mut(i) {
            t.carried = true;
        }
        let r = p.diameter_m / 2.0;
        self.dynamics
            .set_payload(p.mass_kg, 0.5 * p.mass_kg * r * r);
        self.carried = Some(i);
        true
    }

    /// Puts the carried target down at the vehicle's position; it counts as delivered when
    /// that is inside the shore zone. Returns the target's index, if one was carried.
    pub fn release_target(&mut self) -> Option<usize> {
        let i = self.carried.take()?;
        let in_shore = self.world.in_shore(&self.state.pose.position());
        if let Some(t) = self.world.target_mut(i) {
            t.carried = false;
            t.delivered = in_shore;
        }
        self.dynamics.set_payload(0.0, 0.0);
        Some(i)
    }

    /// The camera.
    pub fn camera(&self) -> &SimCamera {
        &self.camera
    }

    /// Keeps the last whole camera frame drawn, for [`SimPlant::take_recorded_frame`].
    pub fn record_frames(&mut self) {
        self.camera.record_frames();
    }

    /// The last whole camera frame drawn since recording started, with its truth.
    pub fn take_recorded_frame(&mut self) -> Option<RecordedFrame> {
        self.camera.take_recorded()
    }

    /// `T_world_body` now, from the simulator's truth: the body raised by its posture and
    /// shaken by the waves.
    #[allow(non_snake_case)]
    pub fn true_T_world_body(&self) -> Isometry3<f64> {
        let fig = posture_figures(&self.vehicle, self.joints.posture());
        let base_height = fig.body_top_m - self.vehicle.body.top_above_base_m;
        let mut T_world_body = self.body_pose_3d();
        T_world_body.translation.vector.z += base_height;
        T_world_body
    }

    /// Every tag of every target as the camera sees it now (`T_cam_tag`); tags of an unknown
    /// family are left out (the mission check rejects them).
    #[allow(non_snake_case)]
    fn camera_scene(&self, T_world_body: &Isometry3<f64>) -> Vec<TagInstance> {
        let T_cam_world = (T_world_body * self.camera.spec().mount().T_body_cam).inverse();
        let t = self.time.as_secs_f64();
        let mut tags = Vec::new();
        let targets = self.world.params().targets.iter().zip(self.world.targets());
        for (i, (params, state)) in targets.enumerate() {
            let p = state.pose;
            let z = self
                .environment
                .wave_elevation(t, &Vector2::new(p.x_m, p.y_m));
            let T_world_target = Isometry3::from_parts(
                Translation3::new(p.x_m, p.y_m, z),
                UnitQuaternion::from_euler_angles(0.0, 0.0, p.yaw_rad),
            );
            for (tag, mounted) in params.tags.iter().zip(&self.tag_mounts[i]) {
                let Some((family, T_target_tag)) = mounted else {
                    continue;
                };
                tags.push(TagInstance {
                    family: *family,
                    id: tag.id,
                    size_m: tag.size_m,
                    T_cam_tag: T_cam_world * T_world_target * T_target_tag,
                    occluder: None,
                });
            }
        }
        tags
    }

    /// The capture mechanism after a posture change (see [`CaptureParams`]): a body that
    /// came down low enough and starts rising takes hold of a target under it.
    fn capture_after_posture_change(&mut self, body_top_m: f64) {
        let c = &mut self.capture;
        let rising = body_top_m > c.body_top_m + CAPTURE_RISE_M;
        if rising || body_top_m < c.body_top_m {
            c.body_top_m = body_top_m;
        }
        let low = body_top_m <= c.params.max_body_top_m;
        let before = c.phase;
        c.phase = match (before, low, rising) {
            (_, false, _) => CapturePhase::Up,
            (CapturePhase::Up, true, _) => CapturePhase::Lowered,
            (CapturePhase::Lowered, true, true) => CapturePhase::Judged,
            (phase, true, _) => phase,
        };
        let judge = before == CapturePhase::Lowered && c.phase == CapturePhase::Judged;
        if !judge || self.carried.is_some() {
            return;
        }
        let centre = self.state.pose.position();
        let radius = c.params.radius_m;
        let nearest = self
            .world
            .targets()
            .iter()
            .enumerate()
            .filter(|(_, t)| !t.carried && !t.delivered)
            .map(|(i, t)| (i, (t.pose.position() - centre).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let held = nearest.is_some_and(|(i, miss)| miss <= radius && self.attach_target(i));
        self.truth_events.push(TruthEvent::Capture(CaptureTruth {
            time: self.time,
            target: nearest.map(|n| n.0),
            miss_m: nearest.map_or(f64::INFINITY, |n| n.1),
            radius_m: radius,
            held,
        }));
    }

    /// What the joint encoders read now (no pose fix is drawn).
    pub fn encoder_posture(&self) -> Posture {
        self.joints.encoders()
    }

    /// The index of the carried target, if any.
    pub fn carried_target(&self) -> Option<usize> {
        self.carried
    }

    /// Whether the frame due now is lost (drawn only when frames can be lost).
    fn frame_dropped(&mut self) -> bool {
        match &mut self.frame_drop {
            Some((p, rng)) => rng.gen::<f64>() < *p,
            None => false,
        }
    }

    fn step_physics(&mut self) -> Result<(), PlantError> {
        let dt = self.period.as_secs_f64();
        let t = self.time.as_secs_f64();
        self.environment.advance(dt);
        let thrust_cmd = match self.commands.thrusters {
            ThrusterCommand::ThrustN(f) => f,
            ThrusterCommand::DutyPct(d) => {
                let step = self.duty_step_pct;
                d.map(|duty| {
                    let duty = if step > 0.0 {
                        (duty / step).round() * step
                    } else {
                        duty
                    };
                    thrust_from_duty(&self.esc, duty)
                })
            }
        };
        self.thrusters.step(&thrust_cmd, dt);
        self.joints.step(&self.commands.joint_rates, dt);
        if posture_moved(self.joints.posture(), &self.layout_posture) {
            self.layout_posture = *self.joints.posture();
            self.mapping = ThrusterLayout::from_kinematics(&self.vehicle, &self.layout_posture)
                .mapping_matrix();
            self.footprint = footprint(&self.vehicle, &self.layout_posture);
            self.capture_after_posture_change(self.footprint.body_top_m);
        }
        let tau_thrusters = self.mapping * Vector4::from(self.thrusters.thrust_n());
        if self.time.0 % WAVE_FORCE_PERIOD.0 < self.period.0 {
            self.wave_wrench = self.environment.wave_wrench_body(
                t + 0.5 * WAVE_FORCE_PERIOD.as_secs_f64(),
                &self.state,
                self.dynamics.mass_kg(),
                &self.hydro,
            );
        }
        // The waves' and the unmodelled disturbance's wrench, held over the step.
        let mut tau_held = self.wave_wrench;
        if let Some(d) = &mut self.disturbance {
            d.advance(dt);
            tau_held += d.wrench_body(self.state.pose.yaw_rad);
        }
        let current = self.environment.current_inertial();
        let env = &self.environment;
        let hydro = &self.hydro;
        self.state = self.dynamics.rk4_step(&self.state, t, dt, |_, s| {
            (
                tau_thrusters + tau_held + env.wind_wrench_body(s, hydro),
                current,
            )
        });
        let s = &self.state;
        let finite = [
            s.pose.x_m,
            s.pose.y_m,
            s.pose.yaw_rad,
            s.twist.u_mps,
            s.twist.v_mps,
            s.twist.r_radps,
        ]
        .iter()
        .all(|v| v.is_finite());
        self.time = self.time.after(self.period);
        if !finite {
            return Err(PlantError::NonFinite {
                time: self.time,
                what: format!("{:?}", self.state),
            });
        }
        let wind = self.environment.wind_inertial();
        self.world.drift_targets(dt, &current, &wind);
        if let Some(i) = self.carried {
            let pose = self.state.pose;
            if let Some(target) = self.world.target_mut(i) {
                target.pose = pose;
            }
        }
        let contacts = self.world.collisions(&self.state.pose, &self.footprint);
        for c in &contacts {
            if !self.active_contacts.contains(c) {
                self.collisions.push(CollisionEvent {
                    time: self.time,
                    collision: *c,
                });
                self.truth_events.push(TruthEvent::Contact(ContactTruth {
                    time: self.time,
                    part: body_part(c.part),
                    with: match c.contact {
                        Contact::PoolWall => ContactWith::Wall,
                        Contact::Obstacle(i) => ContactWith::Obstacle(i),
                        Contact::Target(i) => ContactWith::Target(i),
                    },
                }));
            }
        }
        self.active_contacts = contacts;
        Ok(())
    }
}

impl Plant for SimPlant {
    fn time(&self) -> SimTime {
        self.time
    }

    fn sense(&mut self) -> Sensors {
        let time = self.time;
        let pose_fix = if time >= self.next_fix {
            self.next_fix = self.next_fix.after(self.fix_period);
            self.pose_sensor
                .measure(&self.state.pose)
                .map(|p| Stamped::new(time, p))
        } else {
            None
        };
        let camera = if time >= self.next_frame {
            self.next_frame = self.next_frame.after(self.camera_period);
            if self.camera.streaming() && !self.frame_dropped() {
                let body = self.true_T_world_body();
                let scene = self.camera_scene(&body);
                self.camera.capture(time, scene, body)
            } else {
                None
            }
        } else {
            None
        };
        let bumps = self.collisions[self.bumps_reported..]
            .iter()
            .filter(|c| !matches!(c.collision.contact, Contact::Target(_)))
            .map(|c| Stamped::new(c.time, body_part(c.collision.part)))
            .collect();
        self.bumps_reported = self.collisions.len();
        Sensors {
            time,
            pose_fix,
            joints: Some(Stamped::new(time, self.joints.encoders())),
            camera,
            payload_held: Some(Stamped::new(time, self.carried.is_some())),
            bumps,
        }
    }

    fn actuate(&mut self, commands: &Commands) {
        self.commands = *commands;
        if commands.release_payload {
            self.release_target();
        }
    }

    fn advance_to(&mut self, t: SimTime) -> Result<(), PlantError> {
        if t < self.time {
            return Err(PlantError::TimeBackwards {
                now: self.time,
                requested: t,
            });
        }
        while self.time.after(self.period) <= t {
            self.step_physics()?;
        }
        Ok(())
    }

    fn stream_camera(&mut self, on: bool) {
        // A renderer that cannot be built (its settings were validated at construction)
        // leaves the camera dark: the engine sees no frames and its camera failsafe acts.
        let _ = self.camera.set_streaming(on);
    }

    fn truth(&self) -> Option<Truth> {
        Some(Truth {
            pose: self.state.pose,
            twist: self.state.twist,
            posture: *self.joints.posture(),
            thrust_n: self.thrusters.thrust_n(),
            targets: self
                .world
                .targets()
                .iter()
                .map(|t| TargetTruth {
                    pose: t.pose,
                    carried: t.carried,
                    delivered: t.delivered,
                })
                .collect(),
            events: self.truth_events.len(),
        })
    }

    fn truth_events_since(&self, seen: usize) -> Vec<TruthEvent> {
        self.truth_events.get(seen..).unwrap_or_default().to_vec()
    }
}

fn body_part(part: VehiclePart) -> BodyPart {
    match part {
        VehiclePart::Body => BodyPart::Body,
        VehiclePart::Hull(j) => BodyPart::Hull(j),
    }
}
