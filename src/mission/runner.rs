//! The run loop: a fixed-step scheduler in simulated time that closes the loop through the
//! plant, the pose filter, the current step's logic, the MPC, the velocity loops, the thrust
//! allocation and the joint loops, and records everything.
//!
//! Rates: physics at `control.physics_rate_hz` inside the plant; the velocity and joint loops
//! and the step logic at `control.control_rate_hz` (50 Hz); the MPC every `control.mpc.ts_s`
//! (10 Hz); pose fixes at `localization.rate_hz`. Each component keeps its next due time in
//! integer nanoseconds, so a run is a pure function of the mission and its seed.
//!
//! Failures are values: a step that fails or times out follows its `on_failure`; a collision
//! (when `limits.abort_on_collision`), a geofence breach, the mission time limit or a diverging
//! simulation end the mission with a named reason. Whatever was recorded up to then is kept.

use crate::config::ConfigError;
use crate::control::allocation::pwm::duty_from_thrust;
use crate::control::allocation::{Allocator, AllocatorSettings, ThrusterLayout};
use crate::control::kinematics::{ik_leg, lep_leg0, LegId};
use crate::control::mpc::{Mpc, MpcError, MpcStatus};
use crate::control::pid::{Pid, PidConfig, PidGains};
use crate::control::posture::{solve_posture, FigureConstraints};
use crate::control::reference::{HeadingMode, Polyline};
use crate::control::reference::{LinearMove, RefPoint, Trajectory};
use crate::control::velocity::{PoseFilter, VelocityController};
use crate::mission::settle::{SettleMonitor, SettleState};
use crate::mission::spec::{
    LegPlane, MissionSpec, OnFailure, SearchPattern, SearchSpec, StepAction, StepSpec, TeleopSpec,
};
use crate::mission::vision::{RecordedFrame, Vision, VisionStats};
use crate::model::{wrap_angle, LegJoints, Period, Pose2, Posture, SimTime, Twist2, VehicleParams};
use crate::plant::{Commands, Plant, ThrusterCommand};
use crate::sim::plant::{SimParams, SimPlant};
use crate::sim::world::{Boundary, Contact, Obstacle};
use crate::telemetry::{Event, Scene, TelemetryRow};
use nalgebra::{Vector2, Vector3};
use serde::Serialize;
use std::path::Path;

/// An error that prevents a run from starting.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The vehicle file could not be loaded.
    #[error(transparent)]
    Vehicle(#[from] ConfigError),
    /// The simulator rejected a parameter.
    #[error("invalid simulation parameter: {0}")]
    Sim(#[from] crate::config::RangeError),
    /// The MPC could not be built.
    #[error("the MPC could not be built: {0}")]
    Mpc(#[from] MpcError),
    /// The thrust allocator could not be built.
    #[error("the allocator could not be built: {0}")]
    Allocation(#[from] crate::control::allocation::AllocationError),
}

/// How a mission or a step ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Done as asked.
    Success,
    /// Not done.
    Failure,
}

/// Why a mission failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureReason {
    /// A step failed and its `on_failure` (or its retries) ended the mission.
    StepFailed,
    /// A step ran past its timeout and its `on_failure` ended the mission.
    StepTimeout,
    /// The vehicle hit something.
    Collision,
    /// The vehicle left the geofence.
    GeofenceBreach,
    /// The mission ran past `limits.max_duration_s`.
    MissionTimeLimit,
    /// The simulation diverged.
    SimulationDiverged,
}

/// One step's record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepRecord {
    /// The step's name.
    pub name: String,
    /// Its kind (`approach`, `track`, ...).
    pub kind: String,
    /// How its last run ended.
    pub outcome: Outcome,
    /// Time spent in it over all its runs, s.
    pub duration_s: f64,
    /// How many times it was run again.
    pub retries: u32,
    /// Why it failed, when it did.
    pub detail: Option<String>,
}

/// MPC statistics of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MpcRunStats {
    /// Solves run.
    pub solves: u64,
    /// Of those, solves answered by the equality-constrained solve without Clarabel (no bound
    /// active).
    pub equality_solves: u64,
    /// Steps that fell back to the previous plan or a stop.
    pub fallbacks: u64,
    /// Mean interior-point iterations per Clarabel solve (0 without any).
    pub mean_iterations: f64,
    /// Largest iteration count.
    pub max_iterations: u32,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The mission's name.
    pub mission: String,
    /// The seed used.
    pub seed: u64,
    /// How it ended.
    pub outcome: Outcome,
    /// Why it failed, when it did.
    pub failure_reason: Option<FailureReason>,
    /// Detail of the failure.
    pub failure_detail: Option<String>,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// The steps, in mission order.
    pub steps: Vec<StepRecord>,
    /// MPC statistics.
    pub mpc: MpcRunStats,
    /// One row per control tick.
    pub rows: Vec<TelemetryRow>,
    /// Step transitions and notable events.
    pub events: Vec<Event>,
    /// Leg-end tracking errors `(time_s, step, error_m)` of `leg_track` steps.
    pub leg_errors: Vec<(f64, String, f64)>,
    /// Settling metrics of each settle step that finished.
    pub settle: Vec<(String, SettleMetrics)>,
    /// The static scene, for the top view.
    pub scene: Scene,
    /// Frame counts of the camera pipeline of the last tracked target (zero when no step used
    /// the camera).
    pub vision: VisionStats,
}

/// Progress while a mission runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// Simulated time, s.
    pub time_s: f64,
    /// The running step.
    pub step: String,
    /// Distance to the current reference, m.
    pub error_m: f64,
}

/// What the running step asks of the movement controller.
#[derive(Clone)]
enum Motion {
    /// Hold a pose.
    Hold(Pose2),
    /// Follow a trajectory started at `t0`.
    Follow {
        trajectory: std::sync::Arc<dyn Trajectory + Send + Sync>,
        t0: SimTime,
    },
    /// Apply a body velocity directly (teleop).
    Velocity(Twist2),
}

/// A step's state while it runs.
enum Running {
    Approach {
        goal: Pose2,
        arrive: SimTime,
        tolerance_m: f64,
        tolerance_rad: f64,
    },
    Track {
        trajectory: std::sync::Arc<dyn Trajectory + Send + Sync>,
        duration: Period,
        lead_in: Option<(Pose2, SimTime)>,
        t0: SimTime,
    },
    Posture {
        target: Posture,
        tolerance_rad: f64,
    },
    LegTrack {
        leg: LegId,
        /// The joints to reach first, then the circle's start time once reached.
        start_q: LegJoints,
        circle_t0: Option<SimTime>,
        start_leg0: Vector3<f64>,
        axes: (Vector3<f64>, Vector3<f64>),
        radius_m: f64,
        period_s: f64,
        duration: Period,
        hold: Posture,
    },
    Teleop {
        script: TeleopSpec,
    },
    Wait {
        until: SimTime,
    },
    Settle {
        offset: [f64; 2],
        tolerance_m: f64,
        tolerance_rad: f64,
        dwell: Period,
        monitor: SettleMonitor,
        search: Option<SearchSpec>,
        searching: Option<SimTime>,
    },
    Search {
        until: SimTime,
    },
    Pickup {
        target: usize,
        drift: Vector2<f64>,
        started_at: SimTime,
        phase: PickupPhase,
        capture_radius_m: f64,
        lowered: Posture,
        hold: Posture,
        tolerance_rad: f64,
    },
    Transport {
        goal: Pose2,
        arrive: SimTime,
    },
}

/// The phases of a pickup.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PickupPhase {
    /// Bring the target under the body centre.
    Advance { goal: Pose2, arrive: SimTime },
    /// Lower the body.
    Lower { goal: Pose2 },
    /// Lift with the target.
    Lift { goal: Pose2 },
}

/// Settling metrics of a settle step: errors relative to the wanted offset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SettleMetrics {
    /// Mean absolute error `[x, y, psi]` over the step (m, m, rad).
    pub mae: [f64; 3],
    /// Time from the step's start after which each axis stayed within tolerance, s.
    pub settling_time_s: [Option<f64>; 3],
}

/// The outcome of one step tick.
enum Tick {
    Running,
    Done,
    Failed(String),
}

fn secs(t: f64) -> Period {
    Period(SimTime::from_secs_f64(t).0.max(1))
}

fn leg_plane_axes(plane: LegPlane) -> (Vector3<f64>, Vector3<f64>) {
    match plane {
        LegPlane::X0z0 => (Vector3::x(), Vector3::z()),
        LegPlane::X0y0 => (Vector3::x(), Vector3::y()),
        LegPlane::Y0z0 => (Vector3::y(), Vector3::z()),
    }
}

/// The scene of the world, for plots.
fn scene_of(spec: &MissionSpec) -> Scene {
    let mut scene = Scene::default();
    if let Boundary::Pool { size_x_m, size_y_m } = spec.world.boundary {
        scene.pool = Some([0.0, 0.0, size_x_m, size_y_m]);
    }
    let poly = |o: &crate::sim::geometry::Obb| o.corners().map(|c| [c.x, c.y]).to_vec();
    if let Some(z) = &spec.world.shore {
        scene.polygons.push(("shore".into(), poly(&z.obb())));
    }
    for (i, o) in spec.world.obstacles.iter().enumerate() {
        use crate::sim::geometry::Obb;
        match o {
            Obstacle::NarrowPassage {
                centre_m,
                yaw_rad,
                width_m,
                length_m,
                wall_thickness_m,
            } => {
                let c = Vector2::from(*centre_m);
                let across = Vector2::new(-yaw_rad.sin(), yaw_rad.cos());
                for side in [1.0, -1.0] {
                    let w = c + across * side * (width_m / 2.0 + wall_thickness_m / 2.0);
                    let b = Obb::new(w, *length_m, *wall_thickness_m, *yaw_rad);
                    scene.polygons.push((format!("passage {i}"), poly(&b)));
                }
            }
            Obstacle::Crossbar {
                centre_m,
                yaw_rad,
                span_m,
                thickness_m,
                ..
            } => {
                let b = Obb::new(Vector2::from(*centre_m), *thickness_m, *span_m, *yaw_rad);
                scene.polygons.push((format!("crossbar {i}"), poly(&b)));
            }
            Obstacle::Low {
                centre_m,
                yaw_rad,
                size_m,
                ..
            } => {
                let b = Obb::new(Vector2::from(*centre_m), size_m[0], size_m[1], *yaw_rad);
                scene.polygons.push((format!("low obstacle {i}"), poly(&b)));
            }
        }
    }
    for t in &spec.world.targets {
        scene
            .discs
            .push((t.name.clone(), t.position_m, t.diameter_m / 2.0));
    }
    scene
}

/// Everything the loop carries between ticks.
struct Loop<'a> {
    spec: &'a MissionSpec,
    vehicle: VehicleParams,
    plant: SimPlant,
    mpc: Mpc,
    velocity: VelocityController,
    allocator: Allocator,
    allocator_posture: Posture,
    joint_pids: Vec<Pid>,
    filter: PoseFilter,
    motion: Motion,
    joint_target: Posture,
    v_cmd: Twist2,
    last_duty: [f64; 4],
    rows: Vec<TelemetryRow>,
    events: Vec<Event>,
    leg_errors: Vec<(f64, String, f64)>,
    collisions_seen: usize,
    vision: Option<(usize, Vision)>,
    seed: u64,
    start_posture: Posture,
}

/// A pose held still (zero feed-forward velocity).
struct Still(Pose2);

impl Trajectory for Still {
    fn sample(&self, _t_s: f64) -> RefPoint {
        RefPoint::new(self.0, Twist2::default())
    }

    fn duration_s(&self) -> f64 {
        0.0
    }
}

/// Holding `goal` while it drifts at `drift` (inertial, m/s): the MPC gets the drift as
/// feed-forward instead of lagging behind a floating target.
fn drifting_hold(goal: Pose2, drift: Vector2<f64>, now: SimTime) -> Motion {
    Motion::Follow {
        trajectory: std::sync::Arc::new(Drifting {
            inner: Still(goal),
            drift,
        }),
        t0: now,
    }
}

/// A trajectory carried along by a constant drift (a search pattern around a drifting datum).
struct Drifting<T> {
    inner: T,
    drift: Vector2<f64>,
}

impl<T: Trajectory> Trajectory for Drifting<T> {
    fn sample(&self, t_s: f64) -> RefPoint {
        let mut r = self.inner.sample(t_s);
        r.pose.x_m += self.drift.x * t_s;
        r.pose.y_m += self.drift.y * t_s;
        // The drift adds to the feed-forward velocity, seen in the desired body frame.
        let (s, c) = r.pose.yaw_rad.sin_cos();
        r.twist.u_mps += c * self.drift.x + s * self.drift.y;
        r.twist.v_mps += -s * self.drift.x + c * self.drift.y;
        r
    }

    fn duration_s(&self) -> f64 {
        self.inner.duration_s()
    }
}

/// The waypoints of a search pattern around `centre`.
fn search_path(s: &SearchSpec, centre: &Pose2) -> Vec<Vector2<f64>> {
    let c = centre.position();
    let mut pts = vec![c];
    match s.pattern {
        SearchPattern::ExpandingSquare => {
            let dirs = [
                Vector2::new(1.0, 0.0),
                Vector2::new(0.0, 1.0),
                Vector2::new(-1.0, 0.0),
                Vector2::new(0.0, -1.0),
            ];
            let mut p = c;
            let mut k = 0;
            loop {
                let len = s.spacing_m * (k / 2 + 1) as f64;
                p += dirs[k % 4] * len;
                if (p - c).abs().max() > s.extent_m {
                    break;
                }
                pts.push(p);
                k += 1;
            }
        }
        SearchPattern::Lawnmower => {
            let mut y = -s.extent_m;
            let mut right = true;
            while y <= s.extent_m + 1e-9 {
                let (a, b) = if right {
                    (-s.extent_m, s.extent_m)
                } else {
                    (s.extent_m, -s.extent_m)
                };
                pts.push(c + Vector2::new(a, y));
                pts.push(c + Vector2::new(b, y));
                right = !right;
                y += s.spacing_m;
            }
        }
    }
    pts
}

impl Loop<'_> {
    /// Makes sure the camera pipeline tracks target `index`.
    fn ensure_vision(&mut self, index: usize) -> Result<(), String> {
        if self.vision.as_ref().is_some_and(|(i, _)| *i == index) {
            return Ok(());
        }
        let v = Vision::new(
            &self.spec.camera,
            &self.spec.perception,
            &self.plant,
            index,
            self.seed ^ 0xC0FFEE,
        )
        .map_err(|e| e.to_string())?;
        self.vision = Some((index, v));
        Ok(())
    }

    /// The camera estimate of the tracked target, when it is tracked (not lost).
    fn tracked(&self, now: SimTime) -> Option<crate::perception::estimator::TargetEstimate> {
        self.vision
            .as_ref()
            .and_then(|(_, v)| v.estimate(now))
            .filter(|e| !e.lost)
    }

    fn start_search(&mut self, s: &SearchSpec, now: SimTime) -> Result<SimTime, String> {
        let pose = self.pose();
        let pts = search_path(s, &pose);
        let path = Polyline::new(&pts, s.speed_mps, HeadingMode::Fixed(pose.yaw_rad))
            .map_err(|e| e.to_string())?;
        let until = now.after(secs(path.duration_s()));
        self.motion = Motion::Follow {
            trajectory: std::sync::Arc::new(Drifting {
                inner: path,
                drift: Vector2::from(s.drift_mps),
            }),
            t0: now,
        };
        Ok(until)
    }

    fn joints_reached(&self, target: &Posture, tolerance_rad: f64) -> bool {
        let q = self.plant.encoder_posture();
        q.legs.iter().zip(&target.legs).all(|(a, b)| {
            [
                a.hee_rad - b.hee_rad,
                a.hfe_rad - b.hfe_rad,
                a.kfe_rad - b.kfe_rad,
                a.aee_rad - b.aee_rad,
            ]
            .iter()
            .all(|d| d.abs() <= tolerance_rad)
        })
    }

    fn event(&mut self, t: SimTime, kind: &str, step: Option<&str>, detail: String) {
        self.events.push(Event {
            time_s: t.as_secs_f64(),
            kind: kind.to_string(),
            step: step.map(str::to_string),
            detail,
        });
    }

    fn pose(&self) -> Pose2 {
        self.filter.pose().unwrap_or(self.plant.state().pose)
    }

    /// Starts a step: returns its running state.
    fn start_step(&mut self, step: &StepSpec, now: SimTime) -> Result<Running, String> {
        let pose = self.pose();
        let action = step.action().ok_or("the step has no action")?;
        Ok(match action {
            StepAction::Approach(a) => {
                let goal_point = match (&a.target, a.point_m) {
                    (Some(name), _) => {
                        let t = self
                            .spec
                            .world
                            .targets
                            .iter()
                            .find(|t| &t.name == name)
                            .ok_or_else(|| format!("no target named {name}"))?;
                        Vector2::from(t.position_m)
                    }
                    (None, Some(p)) => Vector2::from(p),
                    (None, None) => return Err("approach needs a target or a point".into()),
                };
                let to_goal = goal_point - pose.position();
                let dist = to_goal.norm();
                let facing = if dist > 1e-9 {
                    to_goal.y.atan2(to_goal.x)
                } else {
                    pose.yaw_rad
                };
                let yaw = a.yaw_rad.unwrap_or(facing);
                let stop = if dist > a.standoff_m {
                    goal_point - to_goal / dist * a.standoff_m
                } else {
                    pose.position()
                };
                let goal = Pose2::new(stop.x, stop.y, wrap_angle(yaw));
                let mv =
                    LinearMove::new(pose, goal, a.speed_mps, 0.3).map_err(|e| e.to_string())?;
                let arrive = now.after(secs(mv.duration_s()));
                self.motion = Motion::Follow {
                    trajectory: std::sync::Arc::new(mv),
                    t0: now,
                };
                Running::Approach {
                    goal,
                    arrive,
                    tolerance_m: a.tolerance_m,
                    tolerance_rad: a.tolerance_rad,
                }
            }
            StepAction::Track(t) => {
                let trajectory: std::sync::Arc<dyn Trajectory + Send + Sync> =
                    std::sync::Arc::from(t.trajectory().map_err(|e| e.to_string())?);
                let duration = secs(t.duration_s().map_err(|e| e.to_string())?);
                let start = trajectory.sample(0.0).pose;
                let lead_in = if t.approach_start {
                    let mv = LinearMove::new(pose, start, 0.15, 0.3).map_err(|e| e.to_string())?;
                    let arrive = now.after(secs(mv.duration_s() + 3.0));
                    self.motion = Motion::Follow {
                        trajectory: std::sync::Arc::new(mv),
                        t0: now,
                    };
                    Some((start, arrive))
                } else {
                    self.motion = Motion::Follow {
                        trajectory: trajectory.clone(),
                        t0: now,
                    };
                    None
                };
                Running::Track {
                    trajectory,
                    duration,
                    lead_in,
                    t0: now,
                }
            }
            StepAction::Posture(p) => {
                let current = *self.plant.posture();
                let target = match (p.mode, p.constraints) {
                    (Some(mode), _) => mode.posture(&self.vehicle),
                    (None, Some(c)) => {
                        let fc = FigureConstraints {
                            max_width_m: c.max_width_m,
                            max_body_top_m: c.max_body_top_m,
                            min_underside_m: c.min_underside_m,
                        };
                        solve_posture(&self.vehicle, &fc, &current)
                            .map_err(|e| e.to_string())?
                            .0
                    }
                    (None, None) => return Err("posture needs a mode or constraints".into()),
                };
                self.joint_target = target;
                self.motion = Motion::Hold(pose);
                Running::Posture {
                    target,
                    tolerance_rad: p.tolerance_rad,
                }
            }
            StepAction::LegTrack(l) => {
                let leg = LegId::from_index(l.leg - 1).map_err(|e| e.to_string())?;
                let j = l.start_joints_rad;
                let start_q = LegJoints::new(j[0], j[1], j[2], j[3]);
                if !self.vehicle.joint_limits.contains(&start_q, 0.0) {
                    return Err(format!(
                        "start_joints_deg {:?} outside the joint limits",
                        j.map(f64::to_degrees)
                    ));
                }
                let hold = self.joint_target;
                // The circle is centred on the leg end at the start joints; the leg first
                // moves (in joint space, not scored) to the circle's first point.
                let centre = lep_leg0(&self.vehicle.leg, &start_q);
                let axes = leg_plane_axes(l.plane);
                let first = centre + axes.0 * (l.diameter_m / 2.0);
                let start_q = ik_leg(
                    &self.vehicle.leg,
                    &self.vehicle.joint_limits,
                    &first,
                    start_q.aee_rad,
                    &start_q,
                )
                .map_err(|e| format!("the circle's first point is unreachable: {e}"))?;
                self.joint_target.legs[leg.index()] = start_q;
                self.motion = Motion::Hold(pose);
                Running::LegTrack {
                    leg,
                    start_q,
                    circle_t0: None,
                    start_leg0: centre,
                    axes,
                    radius_m: l.diameter_m / 2.0,
                    period_s: l.period_s,
                    duration: secs(l.period_s * l.laps),
                    hold,
                }
            }
            StepAction::Teleop(t) => Running::Teleop { script: t.clone() },
            StepAction::Wait(w) => {
                self.motion = Motion::Hold(pose);
                Running::Wait {
                    until: now.after(secs(w.duration_s)),
                }
            }
            StepAction::Settle(st) => {
                let target = self.spec.target_index(&st.target).ok_or("unknown target")?;
                self.ensure_vision(target)?;
                self.joint_target = self.start_posture;
                self.motion = Motion::Hold(pose);
                Running::Settle {
                    offset: st.offset_m,
                    tolerance_m: st.tolerance_m,
                    tolerance_rad: st.tolerance_rad,
                    dwell: secs(st.dwell_s),
                    monitor: SettleMonitor::new(st),
                    search: st.search_when_lost.clone(),
                    searching: None,
                }
            }
            StepAction::Search(sp) => {
                let target = self.spec.target_index(&sp.target).ok_or("unknown target")?;
                self.ensure_vision(target)?;
                let until = self.start_search(sp, now)?;
                Running::Search { until }
            }
            StepAction::Pickup(p) => {
                let target = self.spec.target_index(&p.target).ok_or("unknown target")?;
                self.ensure_vision(target)?;
                let est = self.tracked(now).ok_or("the tag is not in view")?;
                let goal = Vision::goal_pose(&est.error, [0.0, 0.0]);
                let drift = Vector2::new(est.rate.x, est.rate.y);
                let mv = LinearMove::new(pose, goal, p.advance_speed_mps, 0.2)
                    .map_err(|e| e.to_string())?;
                let arrive = now.after(secs(mv.duration_s()));
                // The target keeps drifting while it passes under the body and while the body
                // lowers: the goal moves with the last estimated drift.
                self.motion = Motion::Follow {
                    trajectory: std::sync::Arc::new(Drifting { inner: mv, drift }),
                    t0: now,
                };
                let hold = self.joint_target;
                let lowered = solve_posture(
                    &self.vehicle,
                    &FigureConstraints {
                        max_body_top_m: Some(p.lowered_body_top_m),
                        ..FigureConstraints::default()
                    },
                    &hold,
                )
                .map_err(|e| e.to_string())?
                .0;
                Running::Pickup {
                    target,
                    drift,
                    started_at: now,
                    phase: PickupPhase::Advance { goal, arrive },
                    capture_radius_m: p.capture_radius_m,
                    lowered,
                    hold,
                    tolerance_rad: 1f64.to_radians(),
                }
            }
            StepAction::Transport(t) => {
                let shore = self.spec.world.shore.as_ref().ok_or("no shore zone")?;
                let c = Vector2::from(shore.centre_m);
                let d = c - pose.position();
                let goal = Pose2::new(c.x, c.y, d.y.atan2(d.x));
                let mv =
                    LinearMove::new(pose, goal, t.speed_mps, 0.3).map_err(|e| e.to_string())?;
                let arrive = now.after(secs(mv.duration_s()));
                self.motion = Motion::Follow {
                    trajectory: std::sync::Arc::new(mv),
                    t0: now,
                };
                Running::Transport { goal, arrive }
            }
        })
    }

    /// One tick of the running step's logic.
    fn tick_step(
        &mut self,
        running: &mut Running,
        name: &str,
        started: SimTime,
        now: SimTime,
    ) -> Tick {
        let pose = self.pose();
        match running {
            Running::Approach {
                goal,
                arrive,
                tolerance_m,
                tolerance_rad,
            } => {
                let close = (pose.position() - goal.position()).norm() <= *tolerance_m
                    && wrap_angle(pose.yaw_rad - goal.yaw_rad).abs() <= *tolerance_rad;
                if now >= *arrive && close {
                    Tick::Done
                } else {
                    Tick::Running
                }
            }
            Running::Track {
                trajectory,
                duration,
                lead_in,
                t0,
            } => {
                if let Some((start, arrive)) = *lead_in {
                    let close = (pose.position() - start.position()).norm() < 0.03
                        && wrap_angle(pose.yaw_rad - start.yaw_rad).abs() < 0.05;
                    if close || now >= arrive {
                        *lead_in = None;
                        *t0 = now;
                        self.motion = Motion::Follow {
                            trajectory: trajectory.clone(),
                            t0: now,
                        };
                        self.event(now, "tracking_started", Some(name), String::new());
                    }
                    return Tick::Running;
                }
                if now.0 >= t0.0 + duration.0 {
                    Tick::Done
                } else {
                    Tick::Running
                }
            }
            Running::Posture {
                target,
                tolerance_rad,
            } => {
                if self.joints_reached(target, *tolerance_rad) {
                    Tick::Done
                } else {
                    Tick::Running
                }
            }
            Running::LegTrack {
                leg,
                start_q,
                circle_t0,
                start_leg0,
                axes,
                radius_m,
                period_s,
                duration,
                hold,
            } => {
                let i = leg.index();
                let measured = self.plant.encoder_posture().legs[i];
                let Some(t0) = *circle_t0 else {
                    // Positioning: wait until the leg stands at its start joints.
                    let d = [
                        measured.hee_rad - start_q.hee_rad,
                        measured.hfe_rad - start_q.hfe_rad,
                        measured.kfe_rad - start_q.kfe_rad,
                        measured.aee_rad - start_q.aee_rad,
                    ];
                    if d.iter().all(|x| x.abs() < 0.2f64.to_radians()) {
                        *circle_t0 = Some(now);
                        self.event(now, "leg_circle_started", Some(name), String::new());
                    }
                    return Tick::Running;
                };
                let t = (now.0 - t0.0) as f64 / 1e9;
                let phase = 2.0 * std::f64::consts::PI * t / *period_s;
                let target_leg0 = *start_leg0
                    + axes.0 * (*radius_m * phase.cos())
                    + axes.1 * (*radius_m * phase.sin());
                let err = (lep_leg0(&self.vehicle.leg, &measured) - target_leg0).norm();
                self.leg_errors
                    .push((now.as_secs_f64(), name.to_string(), err));
                let near = self.joint_target.legs[i];
                match ik_leg(
                    &self.vehicle.leg,
                    &self.vehicle.joint_limits,
                    &target_leg0,
                    near.aee_rad,
                    &near,
                ) {
                    Ok(q) => self.joint_target.legs[i] = q,
                    Err(e) => {
                        return Tick::Failed(format!("leg {} target unreachable: {e}", i + 1))
                    }
                }
                if now.0 >= t0.0 + duration.0 {
                    self.joint_target = *hold;
                    Tick::Done
                } else {
                    Tick::Running
                }
            }
            Running::Teleop { script } => {
                let t = (now.0 - started.0) as f64 / 1e9;
                let mut acc = 0.0;
                for seg in &script.script {
                    acc += seg.duration_s;
                    if t < acc {
                        self.motion =
                            Motion::Velocity(Twist2::new(seg.u_mps, seg.v_mps, seg.r_radps));
                        return Tick::Running;
                    }
                }
                self.motion = Motion::Hold(pose);
                Tick::Done
            }
            Running::Wait { until } => {
                if now >= *until {
                    Tick::Done
                } else {
                    Tick::Running
                }
            }
            Running::Settle {
                offset,
                monitor,
                search,
                searching,
                ..
            } => {
                let t_s = now.as_secs_f64();
                if let Some(est) = self.tracked(now) {
                    if searching.take().is_some() {
                        self.event(now, "tag_reacquired", Some(name), String::new());
                    }
                    let drift = Vector2::new(est.rate.x, est.rate.y);
                    self.motion = drifting_hold(Vision::goal_pose(&est.error, *offset), drift, now);
                    let e = Vision::body_error(&est.error, &pose);
                    if monitor.update(t_s, e.into(), true) == SettleState::Settled {
                        return Tick::Done;
                    }
                    return Tick::Running;
                }
                monitor.update(t_s, Vector3::zeros().into(), false);
                let lost_after = secs(self.spec.perception.estimator.lost_after_s);
                if now.0 - started.0 < lost_after.0 {
                    return Tick::Running;
                }
                match (search.clone(), *searching) {
                    (None, _) => Tick::Failed("tag_lost: the tag is out of view".into()),
                    (Some(sp), None) => {
                        self.event(now, "tag_lost", Some(name), "searching".into());
                        match self.start_search(&sp, now) {
                            Ok(until) => {
                                *searching = Some(until);
                                Tick::Running
                            }
                            Err(e) => Tick::Failed(e),
                        }
                    }
                    (Some(_), Some(until)) if now >= until => {
                        Tick::Failed("tag_lost: the search did not find the tag".into())
                    }
                    _ => Tick::Running,
                }
            }
            Running::Search { until, .. } => {
                if self.tracked(now).is_some() {
                    Tick::Done
                } else if now >= *until {
                    Tick::Failed("tag_not_found: the search pattern ended".into())
                } else {
                    Tick::Running
                }
            }
            Running::Pickup {
                target,
                drift,
                started_at,
                phase,
                capture_radius_m,
                lowered,
                hold,
                tolerance_rad,
            } => match *phase {
                PickupPhase::Advance { goal, arrive } => {
                    let elapsed = (now.0 - started_at.0) as f64 / 1e9;
                    let moved = goal.position() + *drift * elapsed;
                    let close = (pose.position() - moved).norm() < 0.02;
                    if now >= arrive && close {
                        self.joint_target = *lowered;
                        let here = Pose2::new(moved.x, moved.y, goal.yaw_rad);
                        self.motion = drifting_hold(here, *drift, now);
                        *phase = PickupPhase::Lower { goal: here };
                    }
                    Tick::Running
                }
                PickupPhase::Lower { goal } => {
                    if !self.joints_reached(lowered, *tolerance_rad) {
                        return Tick::Running;
                    }
                    let t = self.plant.world().targets()[*target].pose.position();
                    let miss = (t - self.plant.state().pose.position()).norm();
                    self.joint_target = *hold;
                    if miss <= *capture_radius_m && self.plant.attach_target(*target) {
                        self.event(
                            now,
                            "captured",
                            Some(name),
                            format!("{miss:.3} m off centre"),
                        );
                        *phase = PickupPhase::Lift { goal };
                        Tick::Running
                    } else {
                        Tick::Failed(format!(
                            "capture_missed: the target was {miss:.3} m from the body centre"
                        ))
                    }
                }
                PickupPhase::Lift { .. } => {
                    if self.joints_reached(hold, *tolerance_rad) {
                        Tick::Done
                    } else {
                        Tick::Running
                    }
                }
            },
            Running::Transport { goal, arrive } => {
                let close = (pose.position() - goal.position()).norm() < 0.1;
                if now >= *arrive && close {
                    match self.plant.release_target() {
                        Some(i) if self.plant.world().targets()[i].delivered => Tick::Done,
                        Some(_) => Tick::Failed("released outside the shore zone".into()),
                        None => Tick::Failed("nothing to release: no target carried".into()),
                    }
                } else {
                    Tick::Running
                }
            }
        }
    }

    /// `n` reference points from now, at the MPC's step (`n = 1`: the reference now).
    fn horizon(&self, now: SimTime, n: usize) -> Vec<RefPoint> {
        let ts = self.mpc.settings().ts_s;
        match &self.motion {
            Motion::Hold(p) => vec![RefPoint::new(*p, Twist2::default()); n],
            Motion::Follow { trajectory, t0 } => {
                let t = (now.0.saturating_sub(t0.0)) as f64 / 1e9;
                trajectory.horizon(t, ts, n)
            }
            _ => vec![RefPoint::new(self.pose(), Twist2::default()); n],
        }
    }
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
    run_mission_recording(spec, mission_dir, seed, progress, |_| {})
}

/// [`run_mission`], handing each rendered camera frame (rendered perception mode) with its
/// truth to `on_frame`, for `quadboat record`.
///
/// # Errors
/// As [`run_mission`].
pub fn run_mission_recording(
    spec: &MissionSpec,
    mission_dir: &Path,
    seed: Option<u64>,
    mut progress: impl FnMut(&Progress),
    mut on_frame: impl FnMut(RecordedFrame),
) -> Result<RunOutput, RunError> {
    let seed = seed.unwrap_or(spec.seed);
    let vehicle = spec.resolve_vehicle(mission_dir)?;
    let start_posture = spec.start.posture.posture(&vehicle);
    let start = Pose2::new(
        spec.start.position_m[0],
        spec.start.position_m[1],
        spec.start.yaw_rad,
    );
    let sim = SimParams {
        physics_rate_hz: spec.control.physics_rate_hz,
        pose_fix: spec.localization.clone(),
        environment: spec.world.environment.clone(),
        world: spec.world.world_params(),
    };
    let plant = SimPlant::new(vehicle.clone(), sim, start, start_posture, seed)?;
    let layout = ThrusterLayout::from_kinematics(&vehicle, &start_posture);
    let allocator = Allocator::new(&layout, &vehicle.thruster, &AllocatorSettings::default())?;
    let c = &spec.control;
    let joint_gains = PidGains {
        kp: c.joint_kp_per_s,
        ki: c.joint_ki_per_s2,
        kd: 0.0,
    };
    let mut lp = Loop {
        spec,
        mpc: Mpc::new(c.mpc.clone())?,
        velocity: VelocityController::new(
            &vehicle.hydro,
            vehicle.mass_kg,
            c.velocity_time_constant_s,
            2.0,
        ),
        allocator,
        allocator_posture: start_posture,
        joint_pids: (0..16)
            .map(|_| Pid::new(PidConfig::new(joint_gains)))
            .collect(),
        filter: PoseFilter::for_fix_rate(spec.localization.rate_hz),
        motion: Motion::Hold(start),
        joint_target: start_posture,
        v_cmd: Twist2::default(),
        last_duty: [vehicle.thruster.pwm.duty_neutral_pct; 4],
        rows: Vec::new(),
        events: Vec::new(),
        leg_errors: Vec::new(),
        collisions_seen: 0,
        vision: None,
        seed,
        start_posture,
        plant,
        vehicle,
    };
    let camera_period = Period::from_hz(spec.camera.rate_hz).unwrap_or(Period(66_666_667));
    let mut next_frame = SimTime::ZERO;
    let mut settle_metrics: Vec<(String, SettleMetrics)> = Vec::new();
    let control_period = Period::from_hz(c.control_rate_hz).unwrap_or(Period(20_000_000));
    let mpc_period = secs(c.mpc.ts_s);
    let fix_period = Period::from_hz(spec.localization.rate_hz).unwrap_or(control_period);
    let dt = control_period.as_secs_f64();
    let max_time = SimTime::from_secs_f64(spec.limits.max_duration_s);

    let mut records: Vec<StepRecord> = spec
        .steps
        .iter()
        .map(|s| StepRecord {
            name: s.name.clone(),
            kind: s.kind().to_string(),
            outcome: Outcome::Failure,
            duration_s: 0.0,
            retries: 0,
            detail: None,
        })
        .collect();
    let mut step_index = 0usize;
    let mut now = SimTime::ZERO;
    let mut next_mpc = SimTime::ZERO;
    let mut next_fix = SimTime::ZERO;
    let mut next_progress = SimTime::ZERO;
    let mut failure: Option<(FailureReason, String)> = None;
    let mut running: Option<(Running, SimTime)> = None;

    'mission: while step_index < spec.steps.len() {
        let step = &spec.steps[step_index];
        if running.is_none() {
            lp.event(
                now,
                "step_started",
                Some(&step.name),
                step.kind().to_string(),
            );
            match lp.start_step(step, now) {
                Ok(r) => running = Some((r, now)),
                Err(reason) => {
                    let outcome =
                        fail_step(&mut lp, &mut records, step_index, now, now, reason, false);
                    match outcome {
                        Next::Goto(i) => {
                            step_index = i;
                            continue 'mission;
                        }
                        Next::Abort(reason, detail) => {
                            failure = Some((reason, detail));
                            break 'mission;
                        }
                    }
                }
            }
        }
        // One control tick.
        now = now.after(control_period);
        if let Err(e) = lp.plant.advance_to(now) {
            failure = Some((FailureReason::SimulationDiverged, e.to_string()));
            break;
        }
        let fix = if now >= next_fix {
            next_fix = next_fix.after(fix_period);
            lp.plant.sense().pose_fix
        } else {
            None
        };
        lp.filter.update(fix.as_ref(), dt);
        let mut frame = None;
        if now >= next_frame {
            next_frame = next_frame.after(camera_period);
            if let Some((_, v)) = lp.vision.as_mut() {
                let pose = lp.filter.pose().unwrap_or(lp.plant.state().pose);
                frame = Some(v.frame(&lp.plant, &lp.vehicle, &pose));
                if let Some(rendered) = v.take_rendered() {
                    on_frame(RecordedFrame {
                        time: now,
                        T_world_body: Vision::true_T_world_body(&lp.plant, &lp.vehicle),
                        frame: rendered,
                    });
                }
            }
        }

        let Some((state, started)) = running.as_mut() else {
            continue;
        };
        let started = *started;
        let tick = lp.tick_step(state, &step.name, started, now);

        // Movement control.
        let pose = lp.pose();
        // The full horizon only when the MPC runs (10 Hz); the reference now every tick.
        let reference_now = lp.horizon(now, 1)[0];
        if let Motion::Velocity(v) = lp.motion {
            lp.v_cmd = v;
        } else if now >= next_mpc {
            next_mpc = next_mpc.after(mpc_period);
            let refs = lp.horizon(now, lp.mpc.settings().horizon_steps + 1);
            let eta_e = pose.error_to(&refs[0].pose);
            match lp.mpc.step(&eta_e, &refs) {
                Ok(out) => {
                    if !matches!(out.status, MpcStatus::Solved | MpcStatus::AlmostSolved) {
                        lp.event(
                            now,
                            "mpc_fallback",
                            Some(&step.name),
                            format!("{:?}", out.status),
                        );
                    }
                    lp.v_cmd = Twist2::from_vector(&out.command);
                }
                Err(e) => {
                    lp.event(now, "mpc_error", Some(&step.name), e.to_string());
                    lp.v_cmd = Twist2::default();
                }
            }
        }
        let wrench = lp.velocity.update(&lp.v_cmd, &lp.filter.twist(), dt);
        let encoders = lp.plant.encoder_posture();
        if encoders != lp.allocator_posture {
            let layout = ThrusterLayout::from_kinematics(&lp.vehicle, &encoders);
            if let Ok(a) =
                Allocator::new(&layout, &lp.vehicle.thruster, &AllocatorSettings::default())
            {
                lp.allocator = a;
                lp.allocator_posture = encoders;
            }
        }
        let thrust = lp
            .allocator
            .min_peak(&wrench)
            .map(|a| a.thrust_n)
            .unwrap_or([0.0; 4]);
        let duty = thrust.map(|f| duty_from_thrust(&lp.vehicle.thruster, f));
        lp.last_duty = duty;
        // Joint loops: position PIDs give rate commands.
        let mut joint_rates = [LegJoints::default(); 4];
        for (leg, rates) in joint_rates.iter_mut().enumerate() {
            let q = encoders.legs[leg];
            let d = lp.joint_target.legs[leg];
            let pairs = [
                (d.hee_rad, q.hee_rad),
                (d.hfe_rad, q.hfe_rad),
                (d.kfe_rad, q.kfe_rad),
                (d.aee_rad, q.aee_rad),
            ];
            let r: Vec<f64> = pairs
                .iter()
                .enumerate()
                .map(|(j, (want, have))| lp.joint_pids[leg * 4 + j].update(*want, *have, dt))
                .collect();
            *rates = LegJoints::new(r[0], r[1], r[2], r[3]);
        }
        lp.plant.actuate(&Commands {
            thrusters: ThrusterCommand::DutyPct(duty),
            joint_rates,
        });

        // Telemetry.
        let truth = *lp.plant.state();
        let scored_ref = !matches!(lp.motion, Motion::Velocity(_));
        let lead_in = matches!(
            state,
            Running::Track {
                lead_in: Some(_),
                ..
            }
        );
        let step_label = if lead_in {
            format!("{}:lead_in", step.name)
        } else {
            step.name.clone()
        };
        let reference = scored_ref.then_some(reference_now.pose);
        let row = TelemetryRow {
            time_s: now.as_secs_f64(),
            step: step_label,
            pose: truth.pose.as_vector().into(),
            pose_estimate: pose.as_vector().into(),
            reference: reference.map(|r| r.as_vector().into()),
            error_body: reference.map(|r| truth.pose.error_to(&r).into()),
            velocity: truth.twist.as_vector().into(),
            velocity_command: lp.v_cmd.as_vector().into(),
            thrust_n: lp.plant.thrust_n(),
            duty_pct: duty,
            joints_rad: lp
                .plant
                .posture()
                .legs
                .map(|q| [q.hee_rad, q.hfe_rad, q.kfe_rad, q.aee_rad]),
            tag_detected: frame.is_some_and(|f| f.detected),
            target_tracked: lp.tracked(now).is_some(),
            target_error_body: lp
                .tracked(now)
                .map(|e| Vision::body_error(&e.error, &pose).into()),
        };
        if now >= next_progress {
            next_progress = next_progress.after(Period(1_000_000_000));
            progress(&Progress {
                time_s: row.time_s,
                step: step.name.clone(),
                error_m: row
                    .error_body
                    .map_or(0.0, |e| Vector2::new(e[0], e[1]).norm()),
            });
        }
        lp.rows.push(row);

        // Abort conditions.
        let new_collisions: Vec<_> = lp.plant.collisions()[lp.collisions_seen..].to_vec();
        lp.collisions_seen = lp.plant.collisions().len();
        for c in &new_collisions {
            let what = match c.collision.contact {
                Contact::PoolWall => "the pool wall".to_string(),
                Contact::Obstacle(i) => format!("obstacle {i}"),
                Contact::Target(i) => format!("target {i}"),
            };
            let detail = format!("{:?} hit {what}", c.collision.part);
            // Bumping a floating target is recorded, not fatal (the simulated target keeps its
            // drift: the hull does not push it). Walls and
            // obstacles end the mission when `limits.abort_on_collision` is set.
            let bump = matches!(c.collision.contact, Contact::Target(_));
            let kind = if bump { "target_bumped" } else { "collision" };
            lp.event(now, kind, Some(&step.name), detail.clone());
            if !bump && spec.limits.abort_on_collision && failure.is_none() {
                failure = Some((FailureReason::Collision, detail));
            }
        }
        if let Some(fence) = &spec.limits.geofence {
            if !fence.obb().contains(&truth.pose.position()) && failure.is_none() {
                failure = Some((
                    FailureReason::GeofenceBreach,
                    format!(
                        "left the geofence at ({:.2}, {:.2})",
                        truth.pose.x_m, truth.pose.y_m
                    ),
                ));
            }
        }
        if now >= max_time && failure.is_none() {
            failure = Some((
                FailureReason::MissionTimeLimit,
                format!("{} s limit reached", spec.limits.max_duration_s),
            ));
        }
        if failure.is_some() {
            records[step_index].duration_s += (now.0 - started.0) as f64 / 1e9;
            records[step_index].detail = failure.as_ref().map(|f| f.1.clone());
            break;
        }

        // Step transitions.
        let timed_out = step
            .timeout_s
            .is_some_and(|t| now.0 - started.0 >= SimTime::from_secs_f64(t).0);
        // A step still running past its timeout fails like any other failure.
        let (tick, timeout) = match tick {
            Tick::Running if timed_out => (
                Tick::Failed(format!(
                    "timed out after {} s",
                    step.timeout_s.unwrap_or(0.0)
                )),
                true,
            ),
            other => (other, false),
        };
        match tick {
            Tick::Done => {
                if let Running::Settle {
                    offset,
                    tolerance_m,
                    tolerance_rad,
                    dwell,
                    ..
                } = state
                {
                    let m = settle_metrics_of(
                        &lp.rows,
                        &step.name,
                        started,
                        *offset,
                        [*tolerance_m, *tolerance_m, *tolerance_rad],
                        dwell.as_secs_f64(),
                    );
                    settle_metrics.push((step.name.clone(), m));
                }
                records[step_index].outcome = Outcome::Success;
                records[step_index].detail = None;
                records[step_index].duration_s += (now.0 - started.0) as f64 / 1e9;
                lp.event(now, "step_done", Some(&step.name), String::new());
                running = None;
                step_index += 1;
            }
            Tick::Failed(reason) => {
                running = None;
                match fail_step(
                    &mut lp,
                    &mut records,
                    step_index,
                    started,
                    now,
                    reason,
                    timeout,
                ) {
                    Next::Goto(i) => step_index = i,
                    Next::Abort(r, d) => {
                        failure = Some((r, d));
                        break;
                    }
                }
            }
            Tick::Running => {}
        }
    }

    let stats = *lp.mpc.stats();
    lp.event(
        now,
        "mission_end",
        None,
        failure
            .as_ref()
            .map_or("success".to_string(), |f| f.1.clone()),
    );
    let vision = lp
        .vision
        .as_ref()
        .map(|(_, v)| v.stats())
        .unwrap_or_default();
    Ok(RunOutput {
        mission: spec.name.clone(),
        seed,
        outcome: if failure.is_none() {
            Outcome::Success
        } else {
            Outcome::Failure
        },
        failure_reason: failure.as_ref().map(|f| f.0),
        failure_detail: failure.map(|f| f.1),
        duration_s: now.as_secs_f64(),
        steps: records,
        mpc: MpcRunStats {
            solves: stats.solves,
            equality_solves: stats.equality_solves,
            fallbacks: stats.fallbacks,
            mean_iterations: match stats.solves - stats.equality_solves {
                0 => 0.0,
                clarabel => stats.iterations as f64 / clarabel as f64,
            },
            max_iterations: stats.max_iterations,
        },
        rows: lp.rows,
        events: lp.events,
        leg_errors: lp.leg_errors,
        settle: settle_metrics,
        scene: scene_of(spec),
        vision,
    })
}

/// Settling metrics from the rows of a settle step.
fn settle_metrics_of(
    rows: &[TelemetryRow],
    step: &str,
    started: SimTime,
    offset: [f64; 2],
    tolerance: [f64; 3],
    dwell_s: f64,
) -> SettleMetrics {
    let t0 = started.as_secs_f64();
    let samples: Vec<(f64, [f64; 3])> = rows
        .iter()
        .filter(|r| r.step == step)
        .filter_map(|r| {
            r.target_error_body
                .map(|e| (r.time_s - t0, [e[0] - offset[0], e[1] - offset[1], e[2]]))
        })
        .collect();
    let times: Vec<f64> = samples.iter().map(|s| s.0).collect();
    let mut mae = [0.0; 3];
    let mut settling = [None; 3];
    for axis in 0..3 {
        let e: Vec<f64> = samples.iter().map(|s| s.1[axis]).collect();
        if !e.is_empty() {
            mae[axis] = e.iter().map(|x| x.abs()).sum::<f64>() / e.len() as f64;
        }
        settling[axis] =
            crate::telemetry::stats::settling_time_s(&times, &e, tolerance[axis], dwell_s)
                .ok()
                .flatten();
    }
    SettleMetrics {
        mae,
        settling_time_s: settling,
    }
}

enum Next {
    Goto(usize),
    Abort(FailureReason, String),
}

/// Applies a failed step's `on_failure`.
fn fail_step(
    lp: &mut Loop<'_>,
    records: &mut [StepRecord],
    index: usize,
    started: SimTime,
    now: SimTime,
    reason: String,
    timeout: bool,
) -> Next {
    let step = &lp.spec.steps[index];
    records[index].outcome = Outcome::Failure;
    records[index].duration_s += (now.0 - started.0) as f64 / 1e9;
    records[index].detail = Some(reason.clone());
    lp.event(now, "step_failed", Some(&step.name), reason.clone());
    let kind = if timeout {
        FailureReason::StepTimeout
    } else {
        FailureReason::StepFailed
    };
    match &step.on_failure {
        OnFailure::Abort => Next::Abort(kind, format!("step {}: {reason}", step.name)),
        OnFailure::Retry { times, from } => {
            if records[index].retries < *times {
                records[index].retries += 1;
                let target = from
                    .as_ref()
                    .and_then(|f| lp.spec.steps.iter().position(|s| &s.name == f))
                    .unwrap_or(index);
                lp.event(
                    now,
                    "retry",
                    Some(&step.name),
                    format!("retry {} of {}", records[index].retries, times),
                );
                Next::Goto(target)
            } else {
                Next::Abort(
                    kind,
                    format!("step {}: {reason} (after {times} retries)", step.name),
                )
            }
        }
        OnFailure::Goto(name) => {
            let target = lp
                .spec
                .steps
                .iter()
                .position(|s| &s.name == name)
                .unwrap_or(index + 1);
            Next::Goto(target)
        }
    }
}
