//! One type per step kind, each behind the small [`Step`] trait: [`start`] builds the
//! running step from its spec (and tells the engine what to do first), [`Step::tick`] moves
//! it on by one control tick and says whether it is done or failed.
//!
//! Steps act on the [`Engine`] only: the estimates, the joint encoders, the payload switch and
//! the camera pipeline in, the motion and joint targets and requests to the plant out.

use crate::control::kinematics::{ik_leg, lep_leg0, LegId};
use crate::control::posture::{solve_posture, FigureConstraints};
use crate::control::reference::{HeadingMode, LinearMove, Polyline, Trajectory};
use crate::mission::engine::Engine;
use crate::mission::motion::{drifting_hold, search_path, Drifting, Motion};
use crate::mission::settle::{SettleMonitor, SettleState};
use crate::mission::spec::{
    ApproachSpec, LegPlane, LegTrackSpec, PickupSpec, PostureSpec, SearchSpec, SettleSpec,
    StepAction, StepSpec, TeleopSpec, TrackSpec, TransportSpec,
};
use crate::model::{wrap_angle, LegJoints, Period, Pose2, Posture, SimTime, Twist2};
use crate::perception::pipeline::{body_error, goal_pose};
use crate::telemetry::EventKind;
use nalgebra::{Vector2, Vector3};
use std::sync::Arc;

/// The outcome of one step tick.
#[derive(Debug, Clone, PartialEq)]
pub enum Tick {
    /// Still running.
    Running,
    /// Done as asked.
    Done,
    /// Failed, with the reason.
    Failed(StepError),
}

/// Why a step failed. The messages start with a machine-readable word where a report groups
/// by it (`tag_lost`, `tag_not_found`, `capture_missed`, `failsafe`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The step could not start (a target without a tag, an unreachable posture, ...).
    #[error("{0}")]
    Start(String),
    /// The tag went out of view while servoing, and no search was asked for.
    #[error("tag_lost: the tag is out of view")]
    TagLost,
    /// The search for a lost tag ended without it.
    #[error("tag_lost: the search did not find the tag")]
    LostTagNotFound,
    /// A search pattern ended without the tag.
    #[error("tag_not_found: the search pattern ended")]
    TagNotFound,
    /// A search pattern could not be built.
    #[error("{0}")]
    Search(String),
    /// The payload switch did not close after the lowering.
    #[error("capture_missed: the payload switch did not close within {confirm_s} s of the lift")]
    CaptureMissed {
        /// How long the switch was given, s.
        confirm_s: f64,
    },
    /// At the shore with the payload switch open.
    #[error("nothing to release: no target carried")]
    NothingToRelease,
    /// The target was let go outside the shore zone.
    #[error("released outside the shore zone")]
    OutsideShore,
    /// A leg circle's point left the leg's workspace.
    #[error("leg {leg} target unreachable: {reason}")]
    LegUnreachable {
        /// Leg 1..4.
        leg: usize,
        /// What the inverse kinematics said.
        reason: String,
    },
    /// The step ran past its `timeout_s`.
    #[error("timed out after {after_s} s")]
    Timeout {
        /// The timeout, s.
        after_s: f64,
    },
    /// A sensor stream stayed stale past the failsafe's recovery time.
    #[error(transparent)]
    Failsafe(#[from] crate::mission::failsafe::FailsafeFailure),
}

impl From<String> for StepError {
    fn from(s: String) -> Self {
        Self::Start(s)
    }
}

impl From<&str> for StepError {
    fn from(s: &str) -> Self {
        Self::Start(s.to_string())
    }
}

/// A settle step's wanted offset and tolerances, for its metrics when it finishes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettleTargets {
    /// Wanted body-frame offset `[x, y]`, m.
    pub offset: [f64; 2],
    /// Tolerances `[x, y, psi]` (m, m, rad).
    pub tolerance: [f64; 3],
    /// Dwell, s.
    pub dwell_s: f64,
}

/// A running step.
pub trait Step {
    /// One control tick at `now`; the step started at `started`.
    fn tick(&mut self, engine: &mut Engine<'_>, name: &str, started: SimTime, now: SimTime)
        -> Tick;

    /// The vehicle is held in its safe state this tick (a failsafe) and the step is not
    /// ticked: a step that measures over time starts measuring again.
    fn hold(&mut self, _now: SimTime) {}

    /// A phase to add to the step's name in telemetry (`lead_in` before tracking starts).
    fn phase_label(&self) -> Option<&'static str> {
        None
    }

    /// The step relies on the camera stream.
    fn uses_camera(&self) -> bool {
        false
    }

    /// The step reads the payload switch.
    fn uses_payload(&self) -> bool {
        false
    }

    /// A settle step's targets, for its metrics.
    fn settle_targets(&self) -> Option<SettleTargets> {
        None
    }
}

/// A duration in whole nanoseconds, at least one.
pub fn secs(t: f64) -> Period {
    Period(SimTime::from_secs_f64(t).0.max(1))
}

/// Starts `step` at `now`: its running state.
///
/// # Errors
/// [`StepError::Start`]: why the step cannot start.
pub fn start(
    step: &StepSpec,
    engine: &mut Engine<'_>,
    now: SimTime,
) -> Result<Box<dyn Step>, StepError> {
    Ok(match &step.action {
        StepAction::Approach(a) => Box::new(Approach::start(a, engine, now)?),
        StepAction::Track(t) => Box::new(Track::start(t, engine, now)?),
        StepAction::Posture(p) => Box::new(PostureChange::start(p, engine)?),
        StepAction::LegTrack(l) => Box::new(LegTrack::start(l, engine)?),
        StepAction::Teleop(t) => Box::new(Teleop { script: t.clone() }),
        StepAction::Wait(w) => {
            engine.motion = Motion::Hold(engine.pose());
            Box::new(Wait {
                until: now.after(secs(w.duration_s)),
            })
        }
        StepAction::Settle(st) => Box::new(Settle::start(st, engine)?),
        StepAction::Search(sp) => {
            let target = engine
                .spec
                .target_index(&sp.target)
                .ok_or("unknown target")?;
            engine.ensure_vision(target)?;
            let until = start_search(engine, sp, now)?;
            Box::new(Search { until })
        }
        StepAction::Pickup(p) => Box::new(Pickup::start(p, engine, now)?),
        StepAction::Transport(t) => Box::new(Transport::start(t, engine, now)?),
    })
}

/// Starts a search pattern around the estimated pose: when it ends.
fn start_search(engine: &mut Engine<'_>, s: &SearchSpec, now: SimTime) -> Result<SimTime, String> {
    let pose = engine.pose();
    let pts = search_path(s, &pose);
    let path = Polyline::new(&pts, s.speed_mps, HeadingMode::Fixed(pose.yaw_rad))
        .map_err(|e| e.to_string())?;
    let until = now.after(secs(path.duration_s()));
    engine.motion = Motion::follow(
        Drifting {
            inner: path,
            drift: Vector2::from(s.drift_mps),
        },
        now,
    );
    Ok(until)
}

/// A straight move to `goal`; when it should arrive.
fn move_to(
    engine: &mut Engine<'_>,
    goal: Pose2,
    speed_mps: f64,
    turn_radps: f64,
    now: SimTime,
) -> Result<SimTime, String> {
    let mv =
        LinearMove::new(engine.pose(), goal, speed_mps, turn_radps).map_err(|e| e.to_string())?;
    let arrive = now.after(secs(mv.duration_s()));
    engine.motion = Motion::follow(mv, now);
    Ok(arrive)
}

/// Drive to a point or a standoff from a target.
struct Approach {
    goal: Pose2,
    arrive: SimTime,
    tolerance_m: f64,
    tolerance_rad: f64,
}

impl Approach {
    fn start(a: &ApproachSpec, engine: &mut Engine<'_>, now: SimTime) -> Result<Self, String> {
        let pose = engine.pose();
        let goal_point = match (&a.target, a.point_m) {
            (Some(name), _) => {
                let t = engine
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
        let turn = engine.spec.tuning.turn_rate_radps;
        let arrive = move_to(engine, goal, a.speed_mps, turn, now)?;
        Ok(Self {
            goal,
            arrive,
            tolerance_m: a.tolerance_m,
            tolerance_rad: a.tolerance_rad,
        })
    }
}

impl Step for Approach {
    fn tick(&mut self, engine: &mut Engine<'_>, _: &str, _: SimTime, now: SimTime) -> Tick {
        let pose = engine.pose();
        let close = (pose.position() - self.goal.position()).norm() <= self.tolerance_m
            && wrap_angle(pose.yaw_rad - self.goal.yaw_rad).abs() <= self.tolerance_rad;
        if now >= self.arrive && close {
            Tick::Done
        } else {
            Tick::Running
        }
    }
}

/// Follow a trajectory, after an unscored lead-in to its start.
struct Track {
    trajectory: Arc<dyn Trajectory + Send + Sync>,
    duration: Period,
    lead_in: Option<(Pose2, SimTime)>,
    t0: SimTime,
}

impl Track {
    fn start(t: &TrackSpec, engine: &mut Engine<'_>, now: SimTime) -> Result<Self, String> {
        let trajectory: Arc<dyn Trajectory + Send + Sync> =
            Arc::from(t.trajectory().map_err(|e| e.to_string())?);
        let duration = secs(t.duration_s().map_err(|e| e.to_string())?);
        let start = trajectory.sample(0.0).pose;
        let lead_in = if t.approach_start {
            let tuning = &engine.spec.tuning;
            let mv = LinearMove::new(
                engine.pose(),
                start,
                tuning.lead_in_speed_mps,
                tuning.turn_rate_radps,
            )
            .map_err(|e| e.to_string())?;
            let arrive = now.after(secs(mv.duration_s() + tuning.lead_in_margin_s));
            engine.motion = Motion::follow(mv, now);
            Some((start, arrive))
        } else {
            engine.motion = Motion::Follow {
                trajectory: trajectory.clone(),
                t0: now,
            };
            None
        };
        Ok(Self {
            trajectory,
            duration,
            lead_in,
            t0: now,
        })
    }
}

impl Step for Track {
    fn tick(&mut self, engine: &mut Engine<'_>, name: &str, _: SimTime, now: SimTime) -> Tick {
        if let Some((start, arrive)) = self.lead_in {
            let pose = engine.pose();
            let tuning = &engine.spec.tuning;
            let close = (pose.position() - start.position()).norm() < tuning.lead_in_tolerance_m
                && wrap_angle(pose.yaw_rad - start.yaw_rad).abs() < tuning.lead_in_tolerance_rad;
            if close || now >= arrive {
                self.lead_in = None;
                self.t0 = now;
                engine.motion = Motion::Follow {
                    trajectory: self.trajectory.clone(),
                    t0: now,
                };
                engine.event(now, EventKind::TrackingStarted, Some(name), String::new());
            }
            return Tick::Running;
        }
        if now.0 >= self.t0.0 + self.duration.0 {
            Tick::Done
        } else {
            Tick::Running
        }
    }

    fn phase_label(&self) -> Option<&'static str> {
        self.lead_in.map(|_| "lead_in")
    }
}

/// Change posture and hold position meanwhile.
struct PostureChange {
    target: Posture,
    tolerance_rad: f64,
}

impl PostureChange {
    fn start(p: &PostureSpec, engine: &mut Engine<'_>) -> Result<Self, String> {
        let target = match (p.mode, p.constraints) {
            (Some(mode), _) => mode.posture(engine.vehicle),
            (None, Some(c)) => {
                let fc = FigureConstraints {
                    max_width_m: c.max_width_m,
                    max_body_top_m: c.max_body_top_m,
                    min_underside_m: c.min_underside_m,
                };
                solve_posture(engine.vehicle, &fc, &engine.encoders)
                    .map_err(|e| e.to_string())?
                    .0
            }
            (None, None) => return Err("posture needs a mode or constraints".into()),
        };
        engine.joint_target = target;
        engine.motion = Motion::Hold(engine.pose());
        Ok(Self {
            target,
            tolerance_rad: p.tolerance_rad,
        })
    }
}

impl Step for PostureChange {
    fn tick(&mut self, engine: &mut Engine<'_>, _: &str, _: SimTime, _: SimTime) -> Tick {
        if engine.joints_reached(&self.target, self.tolerance_rad) {
            Tick::Done
        } else {
            Tick::Running
        }
    }
}

fn leg_plane_axes(plane: LegPlane) -> (Vector3<f64>, Vector3<f64>) {
    match plane {
        LegPlane::X0z0 => (Vector3::x(), Vector3::z()),
        LegPlane::X0y0 => (Vector3::x(), Vector3::y()),
        LegPlane::Y0z0 => (Vector3::y(), Vector3::z()),
    }
}

/// Move one leg end along a circle in a leg-frame plane.
struct LegTrack {
    leg: LegId,
    /// The joints to reach first; then the circle's start time once reached.
    start_q: LegJoints,
    circle_t0: Option<SimTime>,
    centre_leg0: Vector3<f64>,
    axes: (Vector3<f64>, Vector3<f64>),
    radius_m: f64,
    period_s: f64,
    duration: Period,
    hold: Posture,
}

impl LegTrack {
    fn start(l: &LegTrackSpec, engine: &mut Engine<'_>) -> Result<Self, String> {
        let leg = LegId::from_index(l.leg - 1).map_err(|e| e.to_string())?;
        let j = l.start_joints_rad;
        let start_q = LegJoints::new(j[0], j[1], j[2], j[3]);
        let vehicle = engine.vehicle;
        if !vehicle.joint_limits.contains(&start_q, 0.0) {
            return Err(format!(
                "start_joints_deg {:?} outside the joint limits",
                j.map(f64::to_degrees)
            ));
        }
        let hold = engine.joint_target;
        // The circle is centred on the leg end at the start joints; the leg first moves (in
        // joint space, not scored) to the circle's first point.
        let centre = lep_leg0(&vehicle.leg, &start_q);
        let axes = leg_plane_axes(l.plane);
        let first = centre + axes.0 * (l.diameter_m / 2.0);
        let start_q = ik_leg(
            &vehicle.leg,
            &vehicle.joint_limits,
            &first,
            start_q.aee_rad,
            &start_q,
        )
        .map_err(|e| format!("the circle's first point is unreachable: {e}"))?;
        engine.joint_target.legs[leg.index()] = start_q;
        engine.motion = Motion::Hold(engine.pose());
        Ok(Self {
            leg,
            start_q,
            circle_t0: None,
            centre_leg0: centre,
            axes,
            radius_m: l.diameter_m / 2.0,
            period_s: l.period_s,
            duration: secs(l.period_s * l.laps),
            hold,
        })
    }

    /// Positioning: the circle starts once the leg stands at its start joints.
    fn positioned(&self, measured: &LegJoints, tolerance_rad: f64) -> bool {
        let s = &self.start_q;
        [
            measured.hee_rad - s.hee_rad,
            measured.hfe_rad - s.hfe_rad,
            measured.kfe_rad - s.kfe_rad,
            measured.aee_rad - s.aee_rad,
        ]
        .iter()
        .all(|x| x.abs() < tolerance_rad)
    }
}

impl Step for LegTrack {
    fn tick(&mut self, engine: &mut Engine<'_>, name: &str, _: SimTime, now: SimTime) -> Tick {
        let i = self.leg.index();
        let measured = engine.encoders.legs[i];
        let Some(t0) = self.circle_t0 else {
            if self.positioned(&measured, engine.spec.tuning.leg_start_tolerance_rad) {
                self.circle_t0 = Some(now);
                engine.event(now, EventKind::LegCircleStarted, Some(name), String::new());
            }
            return Tick::Running;
        };
        let t = (now.0 - t0.0) as f64 / 1e9;
        let phase = 2.0 * std::f64::consts::PI * t / self.period_s;
        let target_leg0 = self.centre_leg0
            + self.axes.0 * (self.radius_m * phase.cos())
            + self.axes.1 * (self.radius_m * phase.sin());
        let vehicle = engine.vehicle;
        let measured_leg0 = lep_leg0(&vehicle.leg, &measured);
        let err = (measured_leg0 - target_leg0).norm();
        engine.leg_end = Some(crate::mission::engine::LegEndSample {
            measured_m: measured_leg0.into(),
            reference_m: target_leg0.into(),
        });
        engine
            .leg_errors
            .push((now.as_secs_f64(), name.to_string(), err));
        let near = engine.joint_target.legs[i];
        match ik_leg(
            &vehicle.leg,
            &vehicle.joint_limits,
            &target_leg0,
            near.aee_rad,
            &near,
        ) {
            Ok(q) => engine.joint_target.legs[i] = q,
            Err(e) => {
                return Tick::Failed(StepError::LegUnreachable {
                    leg: i + 1,
                    reason: e.to_string(),
                })
            }
        }
        if now.0 >= t0.0 + self.duration.0 {
            engine.joint_target = self.hold;
            Tick::Done
        } else {
            Tick::Running
        }
    }
}

/// Timed velocity commands.
struct Teleop {
    script: TeleopSpec,
}

impl Step for Teleop {
    fn tick(&mut self, engine: &mut Engine<'_>, _: &str, started: SimTime, now: SimTime) -> Tick {
        let t = (now.0 - started.0) as f64 / 1e9;
        let mut acc = 0.0;
        for seg in &self.script.script {
            acc += seg.duration_s;
            if t < acc {
                engine.motion = Motion::Velocity(Twist2::new(seg.u_mps, seg.v_mps, seg.r_radps));
                return Tick::Running;
            }
        }
        engine.motion = Motion::Hold(engine.pose());
        Tick::Done
    }
}

/// Hold position for a while.
struct Wait {
    until: SimTime,
}

impl Step for Wait {
    fn tick(&mut self, _: &mut Engine<'_>, _: &str, _: SimTime, now: SimTime) -> Tick {
        if now >= self.until {
            Tick::Done
        } else {
            Tick::Running
        }
    }
}

/// Visual servoing until the camera errors stay within tolerance.
struct Settle {
    targets: SettleTargets,
    monitor: SettleMonitor,
    search: Option<SearchSpec>,
    /// While searching for a lost tag: when the search ends.
    searching: Option<SimTime>,
}

impl Settle {
    fn start(st: &SettleSpec, engine: &mut Engine<'_>) -> Result<Self, String> {
        let target = engine
            .spec
            .target_index(&st.target)
            .ok_or("unknown target")?;
        engine.ensure_vision(target)?;
        engine.joint_target = engine.start_posture;
        engine.motion = Motion::Hold(engine.pose());
        Ok(Self {
            targets: SettleTargets {
                offset: st.offset_m,
                tolerance: [st.tolerance_m, st.tolerance_m, st.tolerance_rad],
                dwell_s: secs(st.dwell_s).as_secs_f64(),
            },
            monitor: SettleMonitor::new(st),
            search: st.search_when_lost.clone(),
            searching: None,
        })
    }

    /// The tag is lost: search, or fail.
    fn lost(
        &mut self,
        engine: &mut Engine<'_>,
        name: &str,
        started: SimTime,
        now: SimTime,
    ) -> Tick {
        let lost_after = secs(engine.spec.perception.estimator.lost_after_s);
        if now.0 - started.0 < lost_after.0 {
            return Tick::Running;
        }
        match (self.search.clone(), self.searching) {
            (None, _) => Tick::Failed(StepError::TagLost),
            (Some(sp), None) => {
                engine.event(now, EventKind::TagLost, Some(name), "searching".into());
                match start_search(engine, &sp, now) {
                    Ok(until) => {
                        self.searching = Some(until);
                        Tick::Running
                    }
                    Err(e) => Tick::Failed(StepError::Search(e)),
                }
            }
            (Some(_), Some(until)) if now >= until => Tick::Failed(StepError::LostTagNotFound),
            _ => Tick::Running,
        }
    }
}

impl Step for Settle {
    fn tick(
        &mut self,
        engine: &mut Engine<'_>,
        name: &str,
        started: SimTime,
        now: SimTime,
    ) -> Tick {
        let t_s = now.as_secs_f64();
        let Some(est) = engine.tracked(now) else {
            self.monitor.update(t_s, Vector3::zeros().into(), false);
            return self.lost(engine, name, started, now);
        };
        if self.searching.take().is_some() {
            engine.event(now, EventKind::TagReacquired, Some(name), String::new());
        }
        let drift = Vector2::new(est.rate.x, est.rate.y);
        engine.motion = drifting_hold(goal_pose(&est.error, self.targets.offset), drift, now);
        let e = body_error(&est.error, &engine.pose());
        if self.monitor.update(t_s, e.into(), true) == SettleState::Settled {
            Tick::Done
        } else {
            Tick::Running
        }
    }

    fn uses_camera(&self) -> bool {
        true
    }

    fn hold(&mut self, now: SimTime) {
        // No data while held: the dwell restarts.
        self.monitor
            .update(now.as_secs_f64(), Vector3::zeros().into(), false);
    }

    fn settle_targets(&self) -> Option<SettleTargets> {
        Some(self.targets)
    }
}

/// A search pattern until the tag is in view.
struct Search {
    until: SimTime,
}

impl Step for Search {
    fn tick(&mut self, engine: &mut Engine<'_>, _: &str, _: SimTime, now: SimTime) -> Tick {
        if engine.tracked(now).is_some() {
            Tick::Done
        } else if now >= self.until {
            Tick::Failed(StepError::TagNotFound)
        } else {
            Tick::Running
        }
    }

    fn uses_camera(&self) -> bool {
        true
    }
}

/// The phases of a pickup.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PickupPhase {
    /// Bring the target under the body centre.
    Advance { goal: Pose2, arrive: SimTime },
    /// Lower the body.
    Lower,
    /// Lift again and wait for the payload switch to close, until `confirm_by`.
    Engage { confirm_by: SimTime },
    /// Lift with the target.
    Lift,
}

/// Lower the body over the target, capture it and lift it.
struct Pickup {
    drift: Vector2<f64>,
    started_at: SimTime,
    phase: PickupPhase,
    lowered: Posture,
    hold: Posture,
}

impl Pickup {
    fn start(p: &PickupSpec, engine: &mut Engine<'_>, now: SimTime) -> Result<Self, String> {
        let target = engine
            .spec
            .target_index(&p.target)
            .ok_or("unknown target")?;
        engine.ensure_vision(target)?;
        let est = engine.tracked(now).ok_or("the tag is not in view")?;
        let goal = goal_pose(&est.error, [0.0, 0.0]);
        let drift = Vector2::new(est.rate.x, est.rate.y);
        let mv = LinearMove::new(
            engine.pose(),
            goal,
            p.advance_speed_mps,
            engine.spec.tuning.pickup_turn_rate_radps,
        )
        .map_err(|e| e.to_string())?;
        let arrive = now.after(secs(mv.duration_s()));
        // The target keeps drifting while it passes under the body and while the body lowers:
        // the goal moves with the last estimated drift.
        engine.motion = Motion::follow(Drifting { inner: mv, drift }, now);
        let hold = engine.joint_target;
        let lowered = solve_posture(
            engine.vehicle,
            &FigureConstraints {
                max_body_top_m: Some(p.lowered_body_top_m),
                ..FigureConstraints::default()
            },
            &hold,
        )
        .map_err(|e| e.to_string())?
        .0;
        Ok(Self {
            drift,
            started_at: now,
            phase: PickupPhase::Advance { goal, arrive },
            lowered,
            hold,
        })
    }
}

impl Step for Pickup {
    fn tick(&mut self, engine: &mut Engine<'_>, name: &str, _: SimTime, now: SimTime) -> Tick {
        let tolerance = engine.spec.tuning.pickup_joint_tolerance_rad;
        match self.phase {
            PickupPhase::Advance { goal, arrive } => {
                let elapsed = (now.0 - self.started_at.0) as f64 / 1e9;
                let moved = goal.position() + self.drift * elapsed;
                let close = (engine.pose().position() - moved).norm()
                    < engine.spec.tuning.pickup_advance_tolerance_m;
                if now >= arrive && close {
                    engine.joint_target = self.lowered;
                    let here = Pose2::new(moved.x, moved.y, goal.yaw_rad);
                    engine.motion = drifting_hold(here, self.drift, now);
                    self.phase = PickupPhase::Lower;
                }
                Tick::Running
            }
            PickupPhase::Lower => {
                if engine.joints_reached(&self.lowered, tolerance) {
                    engine.joint_target = self.hold;
                    let confirm_by = now.after(secs(engine.spec.tuning.capture_confirm_s));
                    self.phase = PickupPhase::Engage { confirm_by };
                }
                Tick::Running
            }
            PickupPhase::Engage { confirm_by } => {
                if engine.payload_held {
                    engine.event(
                        now,
                        EventKind::Captured,
                        Some(name),
                        "payload switch closed".into(),
                    );
                    self.phase = PickupPhase::Lift;
                    Tick::Running
                } else if now >= confirm_by {
                    Tick::Failed(StepError::CaptureMissed {
                        confirm_s: engine.spec.tuning.capture_confirm_s,
                    })
                } else {
                    Tick::Running
                }
            }
            PickupPhase::Lift => {
                if engine.joints_reached(&self.hold, tolerance) {
                    Tick::Done
                } else {
                    Tick::Running
                }
            }
        }
    }

    fn uses_camera(&self) -> bool {
        matches!(self.phase, PickupPhase::Advance { .. })
    }

    fn uses_payload(&self) -> bool {
        matches!(self.phase, PickupPhase::Engage { .. } | PickupPhase::Lift)
    }
}

/// Carry the target to the shore zone and let go of it there.
struct Transport {
    goal: Pose2,
    arrive: SimTime,
}

impl Transport {
    fn start(t: &TransportSpec, engine: &mut Engine<'_>, now: SimTime) -> Result<Self, String> {
        let shore = engine.spec.world.shore.as_ref().ok_or("no shore zone")?;
        let c = Vector2::from(shore.centre_m);
        let d = c - engine.pose().position();
        let goal = Pose2::new(c.x, c.y, d.y.atan2(d.x));
        let turn = engine.spec.tuning.turn_rate_radps;
        let arrive = move_to(engine, goal, t.speed_mps, turn, now)?;
        Ok(Self { goal, arrive })
    }
}

impl Step for Transport {
    fn tick(&mut self, engine: &mut Engine<'_>, _: &str, _: SimTime, now: SimTime) -> Tick {
        let pose = engine.pose();
        let close = (pose.position() - self.goal.position()).norm()
            < engine.spec.tuning.transport_tolerance_m;
        if now < self.arrive || !close {
            return Tick::Running;
        }
        if !engine.payload_held {
            return Tick::Failed(StepError::NothingToRelease);
        }
        engine.release_payload = true;
        let in_shore = engine
            .spec
            .world
            .shore
            .as_ref()
            .is_some_and(|z| z.contains(&pose.position()));
        if in_shore {
            Tick::Done
        } else {
            Tick::Failed(StepError::OutsideShore)
        }
    }

    fn uses_payload(&self) -> bool {
        true
    }
}
