//! The run loop: a fixed-step scheduler that closes the loop through any [`Plant`]: it reads
//! the sensors into the engine (pose filter, joint encoders, payload switch, camera pipeline),
//! checks the failsafes, ticks the current step, ticks the control stack, actuates, streams
//! the tick's telemetry row and events into the run's [`TelemetrySink`] (keeping only the
//! samples the step metrics need, [`crate::mission::metrics`]) and decides what comes next.
//!
//! Rates: the step logic and the control stack at `control.control_rate_hz` (50 Hz), the MPC
//! every `control.mpc.ts_s` (10 Hz) inside the stack; the sensors deliver at their own rates
//! (the plant's business). Every due time is kept in integer nanoseconds, so a run with a
//! deterministic plant is a pure function of the mission and its seed.
//!
//! Decisions use the sensors only. The plant's ground truth ([`Plant::truth`], a
//! simulator's) reaches the telemetry and the report and nothing else: a plant without truth
//! runs the same mission to the same decisions.
//!
//! Failures are values: a step that fails or times out follows its `on_failure`; a bump
//! sensor (when `limits.abort_on_collision`), a geofence breach of the estimated position, the
//! mission time limit or a diverging plant end the mission with a named reason. Whatever was
//! recorded up to then is kept.

use crate::config::ConfigError;
use crate::control::mpc::MpcError;
use crate::mission::control_stack::{
    ControlFaults, ControlInput, ControlStack, MpcNote, VelocityDemand,
};
use crate::mission::engine::Engine;
use crate::mission::failsafe::{Failsafes, Verdict};
use crate::mission::metrics::{MetricsRecorder, StepMetrics};
use crate::mission::motion::Motion;
use crate::mission::spec::{MissionSpec, OnFailure};
use crate::mission::steps::{self, Step, StepError, Tick};
use crate::model::{Period, Pose2, Posture, SimTime, VehicleParams};
use crate::perception::pipeline::{body_error, FrameResult, VisionStats};
use crate::plant::faults::Stream;
use crate::plant::{
    BodyPart, CaptureTruth, Commands, ContactTruth, ContactWith, Plant, TruthEvent,
};
use crate::telemetry::stats::ErrorStats;
use crate::telemetry::{Event, EventKind, Scene, TagSighting, TelemetryRow, TelemetrySink};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

pub use crate::mission::metrics::SettleMetrics;

/// An error that prevents a run from starting.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The vehicle file could not be loaded.
    #[error(transparent)]
    Vehicle(#[from] ConfigError),
    /// The plant rejected a parameter.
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Done as asked.
    Success,
    /// Not done.
    Failure,
}

impl Outcome {
    /// The outcome as written in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Success => "success",
            Self::Failure => "failure",
        }
    }
}

/// Why a mission failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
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

impl FailureReason {
    /// The reason as written in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::StepFailed => "step_failed",
            Self::StepTimeout => "step_timeout",
            Self::Collision => "collision",
            Self::GeofenceBreach => "geofence_breach",
            Self::MissionTimeLimit => "mission_time_limit",
            Self::SimulationDiverged => "simulation_diverged",
        }
    }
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
    /// Its metrics (tracking, settling, leg-end errors), once the run is over.
    pub metrics: StepMetrics,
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
    /// Failures of the control stack.
    pub control_faults: ControlFaults,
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

/// Where a run starts, and what it is called.
#[derive(Debug, Clone)]
pub struct RunStart {
    /// The vehicle.
    pub vehicle: VehicleParams,
    /// The start pose (the estimate until the first pose fix).
    pub pose: Pose2,
    /// The start posture (the encoders' reading until the first one).
    pub posture: Posture,
    /// The seed the plant was built with, for the record.
    pub seed: u64,
    /// The scene, for the top view.
    pub scene: Scene,
}

/// Runs `spec` on `plant`. Every tick's telemetry row and every event go to `sink` as they
/// are made; `progress` is called about once per second of mission time; `after_tick` after
/// every control tick, with the sink (to take recorded frames out of a simulator and hand
/// them on, say).
///
/// # Errors
/// [`RunError`] when the controllers cannot be built. A mission that starts always returns
/// its output, failed or not.
pub fn run<P: Plant>(
    spec: &MissionSpec,
    start: RunStart,
    plant: P,
    sink: &mut dyn TelemetrySink,
    mut progress: impl FnMut(&Progress),
    mut after_tick: impl FnMut(&mut P, &mut dyn TelemetrySink),
) -> Result<RunOutput, RunError> {
    let control_period =
        Period::from_hz(spec.control.control_rate_hz).unwrap_or(Period(20_000_000));
    let control = ControlStack::new(
        &spec.control,
        &start.vehicle,
        &start.posture,
        control_period,
    )?;
    let engine = Engine::new(spec, &start.vehicle, start.pose, start.posture);
    let mut run = Run {
        spec,
        plant,
        engine,
        control,
        failsafes: Failsafes::new(spec.failsafe),
        period: control_period,
        now: SimTime::ZERO,
        next_progress: SimTime::ZERO,
        records: spec.steps.iter().map(StepRecord::new).collect(),
        sink,
        events_sent: 0,
        metrics: MetricsRecorder::new(spec),
        settle: Vec::new(),
        truth_events_seen: 0,
        bumps: Vec::new(),
        streaming: false,
        step_index: 0,
        current: None,
        failure: None,
    };
    while run.step_index < spec.steps.len() {
        if run.current.is_none() && !run.start_step() {
            if run.failure.is_some() {
                break;
            }
            continue;
        }
        let alive = run.tick(&mut progress);
        if alive {
            after_tick(&mut run.plant, &mut *run.sink);
        }
        if !alive || run.failure.is_some() {
            break;
        }
    }
    Ok(run.finish(start.seed, start.scene))
}

impl StepRecord {
    fn new(step: &crate::mission::spec::StepSpec) -> Self {
        Self {
            name: step.name.clone(),
            kind: step.kind().to_string(),
            outcome: Outcome::Failure,
            duration_s: 0.0,
            retries: 0,
            detail: None,
            metrics: StepMetrics::default(),
        }
    }
}

/// The running step and when it started.
struct Current {
    step: Box<dyn Step>,
    started: SimTime,
}

/// A run in progress.
struct Run<'a, P> {
    spec: &'a MissionSpec,
    /// Where the rows and events go.
    sink: &'a mut dyn TelemetrySink,
    /// Events already handed to the sink.
    events_sent: usize,
    /// The samples of the steps' metrics.
    metrics: MetricsRecorder,
    plant: P,
    engine: Engine<'a>,
    control: ControlStack,
    failsafes: Failsafes,
    period: Period,
    now: SimTime,
    next_progress: SimTime,
    records: Vec<StepRecord>,
    settle: Vec<(String, SettleMetrics)>,
    /// Events of the truth channel already turned into run events.
    truth_events_seen: usize,
    /// Bump sensors that closed this tick.
    bumps: Vec<BodyPart>,
    streaming: bool,
    step_index: usize,
    current: Option<Current>,
    failure: Option<(FailureReason, String)>,
}

/// What follows a failed step.
enum Next {
    Goto(usize),
    Abort(FailureReason, String),
}

impl<P: Plant> Run<'_, P> {
    /// Starts the step at `step_index`; false when it could not start (the failure was
    /// handled: another step is next, or the mission ends).
    fn start_step(&mut self) -> bool {
        let step = &self.spec.steps[self.step_index];
        let now = self.now;
        self.engine.event(
            now,
            EventKind::StepStarted,
            Some(&step.name),
            step.kind().to_string(),
        );
        self.metrics.started(self.step_index, now);
        let started = steps::start(step, &mut self.engine, now);
        let ok = match started {
            Ok(s) => {
                self.current = Some(Current {
                    step: s,
                    started: now,
                });
                self.failsafes.step_started(now);
                if self.engine.stream_camera && !self.streaming {
                    self.streaming = true;
                    self.plant.stream_camera(true);
                    self.failsafes.watch_from(Stream::Camera, now);
                }
                true
            }
            Err(reason) => {
                self.fail_step(now, reason, false);
                false
            }
        };
        self.send_events();
        ok
    }

    /// One control tick; false when the plant failed and the mission ends.
    fn tick(&mut self, progress: &mut impl FnMut(&Progress)) -> bool {
        self.now = self.now.after(self.period);
        if let Err(e) = self.plant.advance_to(self.now) {
            self.failure = Some((FailureReason::SimulationDiverged, e.to_string()));
            return false;
        }
        let frame = self.sense();
        let (tick, safe) = self.tick_step();
        let reference_now = self.reference_now();
        let commands = if safe {
            self.control.safe_state()
        } else {
            self.control_tick()
        };
        let commands = Commands {
            release_payload: std::mem::take(&mut self.engine.release_payload),
            ..commands
        };
        self.plant.actuate(&commands);
        self.record_tick(frame, reference_now, progress);
        self.check_limits();
        if let Some((_, detail)) = &self.failure {
            let detail = detail.clone();
            let started = self.current.as_ref().map_or(self.now, |c| c.started);
            let record = &mut self.records[self.step_index];
            record.duration_s += (self.now.0 - started.0) as f64 / 1e9;
            record.detail = Some(detail);
            self.send_events();
            return true;
        }
        self.transition(tick);
        self.send_events();
        true
    }

    /// Reads the sensors into the engine and the failsafes; processes a camera exposure.
    fn sense(&mut self) -> Option<FrameResult> {
        let s = self.plant.sense();
        let dt = self.period.as_secs_f64();
        if let Some(fix) = &s.pose_fix {
            self.failsafes.heard(Stream::PoseFix, fix.time);
        }
        let pose = self.engine.fuse_pose_fix(s.pose_fix.as_ref(), s.time, dt);
        if let Some(j) = s.joints {
            self.failsafes.heard(Stream::Joints, j.time);
            self.engine.encoders = j.value;
        }
        if let Some(p) = s.payload_held {
            self.failsafes.heard(Stream::Payload, p.time);
            self.engine.payload_held = p.value;
        }
        self.bumps = s.bumps.iter().map(|b| b.value).collect();
        let camera = s.camera?;
        self.failsafes.heard(Stream::Camera, camera.time());
        let pose = if self.spec.perception.place_at_exposure {
            self.engine.pose_history.at(camera.time()).unwrap_or(pose)
        } else {
            pose
        };
        let (_, pipeline) = self.engine.vision.as_mut()?;
        Some(pipeline.observe(camera, &pose))
    }

    /// The failsafes' verdict and the step's tick; true in the second place when the vehicle
    /// must be in its safe state.
    fn tick_step(&mut self) -> (Tick, bool) {
        let now = self.now;
        let Some(current) = self.current.as_mut() else {
            return (Tick::Running, false);
        };
        let name = &self.spec.steps[self.step_index].name;
        // Every step relies on the pose fix and the encoders; some on the camera or the switch.
        let mut needed = [
            Stream::PoseFix,
            Stream::Joints,
            Stream::Camera,
            Stream::Payload,
        ];
        let mut count = 2;
        for (stream, used) in [
            (Stream::Camera, current.step.uses_camera() && self.streaming),
            (Stream::Payload, current.step.uses_payload()),
        ] {
            if used {
                needed[count] = stream;
                count += 1;
            }
        }
        match self.failsafes.check(now, &needed[..count]) {
            Verdict::Clear => {}
            Verdict::Cleared { after_s } => self.engine.event(
                now,
                EventKind::FailsafeCleared,
                Some(name),
                format!("streams back after {after_s:.2} s"),
            ),
            Verdict::Entered { stream, age_s } => {
                self.engine.event(
                    now,
                    EventKind::FailsafeEntered,
                    Some(name),
                    format!("{stream} stale: latest message {age_s:.2} s old"),
                );
                current.step.hold(now);
                return (Tick::Running, true);
            }
            Verdict::Holding => {
                current.step.hold(now);
                return (Tick::Running, true);
            }
            Verdict::Failed(f) => return (Tick::Failed(StepError::Failsafe(f)), true),
        }
        let tick = current
            .step
            .tick(&mut self.engine, name, current.started, now);
        (tick, false)
    }

    /// The reference pose now, when the motion tracks one.
    fn reference_now(&self) -> Option<Pose2> {
        if matches!(self.engine.motion, Motion::Velocity(_)) {
            return None;
        }
        let ts = self.control.mpc().settings().ts_s;
        let pose = self.engine.pose();
        Some(self.engine.motion.horizon(self.now, ts, 1, &pose)[0].pose)
    }

    /// The control stack's tick; MPC notes become events.
    fn control_tick(&mut self) -> Commands {
        let e = &self.engine;
        let pose = e.pose();
        let demand = match e.motion {
            Motion::Velocity(v) => VelocityDemand::Direct(v),
            _ => VelocityDemand::Reference,
        };
        let ts = self.control.mpc().settings().ts_s;
        let motion = &e.motion;
        let now = self.now;
        let twist = e.filter.twist();
        let input = ControlInput {
            demand: &demand,
            pose: &pose,
            twist: &twist,
            encoders: &e.encoders,
            joint_target: &e.joint_target,
            vehicle: e.vehicle,
        };
        let (commands, note) = self
            .control
            .tick(now, &input, |n| motion.horizon(now, ts, n, &pose));
        let name = self.spec.steps[self.step_index].name.as_str();
        match note {
            Some(MpcNote::Fallback(status)) => {
                self.engine
                    .event(now, EventKind::MpcFallback, Some(name), status)
            }
            Some(MpcNote::Error(e)) => self.engine.event(now, EventKind::MpcError, Some(name), e),
            None => {}
        }
        commands
    }

    /// The telemetry row of this tick (truth where the plant offers it, else the engine's
    /// estimates), progress, and the truth's contacts as events.
    fn record_tick(
        &mut self,
        frame: Option<FrameResult>,
        reference: Option<Pose2>,
        progress: &mut impl FnMut(&Progress),
    ) {
        let now = self.now;
        let leg_end = self.engine.leg_end.take();
        let e = &self.engine;
        let pose = e.pose();
        let step = &self.spec.steps[self.step_index];
        let label = match self.current.as_ref().and_then(|c| c.step.phase_label()) {
            Some(phase) => format!("{}:{phase}", step.name),
            None => step.name.clone(),
        };
        let truth = self.plant.truth();
        let true_pose = truth.as_ref().map_or(pose, |t| t.pose);
        let tracked = e.tracked(now);
        let row = TelemetryRow {
            time_s: now.as_secs_f64(),
            step: label,
            pose: true_pose.as_vector().into(),
            pose_estimate: pose.as_vector().into(),
            reference: reference.map(|r| r.as_vector().into()),
            error_body: reference.map(|r| true_pose.error_to(&r).into()),
            velocity: truth
                .as_ref()
                .map_or(e.filter.twist(), |t| t.twist)
                .as_vector()
                .into(),
            velocity_command: self.control.velocity_command().as_vector().into(),
            thrust_n: truth
                .as_ref()
                .map_or_else(|| self.control.thrust_n(), |t| t.thrust_n),
            duty_pct: self.control.duty_pct(),
            joints_rad: truth
                .as_ref()
                .map_or(e.encoders, |t| t.posture)
                .legs
                .map(|q| [q.hee_rad, q.hfe_rad, q.kfe_rad, q.aee_rad]),
            tag_detected: frame.is_some_and(|f| f.detected),
            target_tracked: tracked.is_some(),
            target_error_body: tracked.map(|t| body_error(&t.error, &pose).into()),
            leg_end_m: leg_end.map(|l| l.measured_m),
            leg_end_reference_m: leg_end.map(|l| l.reference_m),
        };
        if now >= self.next_progress {
            self.next_progress = self.next_progress.after(Period(1_000_000_000));
            progress(&Progress {
                time_s: row.time_s,
                step: step.name.clone(),
                error_m: row
                    .error_body
                    .map_or(0.0, |e| Vector2::new(e[0], e[1]).norm()),
            });
        }
        if let Some(t) = &truth {
            let poses: Vec<[f64; 3]> = t
                .targets
                .iter()
                .map(|t| t.pose.as_vector().into())
                .collect();
            self.sink.targets(now.0, &poses);
        }
        if let Some((f, (id, corners_px))) = frame.and_then(|f| Some((f, f.corners_px?))) {
            self.sink.sighting(&TagSighting {
                time_ns: now.0,
                frame_time_ns: f.time.0,
                id,
                corners_px,
            });
        }
        self.metrics.observe(self.step_index, &row);
        self.sink.row(row);
        self.truth_events();
    }

    /// Hands the events not yet sent to the sink.
    fn send_events(&mut self) {
        for event in &self.engine.events[self.events_sent..] {
            self.sink.event(event);
            self.plant.note_event(event);
        }
        self.events_sent = self.engine.events.len();
    }

    /// The truth channel's new events (contacts, captures judged), as events for the report.
    fn truth_events(&mut self) {
        let events = self.plant.truth_events_since(self.truth_events_seen);
        self.truth_events_seen += events.len();
        let step = self.spec.steps[self.step_index].name.clone();
        for event in events {
            let (kind, detail) = match event {
                TruthEvent::Contact(c) => contact_event(&c),
                TruthEvent::Capture(c) => capture_event(&c),
            };
            self.engine.event(self.now, kind, Some(&step), detail);
        }
    }

    /// The mission-wide limits: bump sensors, the geofence (on the estimated position) and
    /// the time limit.
    fn check_limits(&mut self) {
        if self.failure.is_some() {
            return;
        }
        let limits = &self.spec.limits;
        if let Some(part) = self.bumps.first().filter(|_| limits.abort_on_collision) {
            self.failure = Some((
                FailureReason::Collision,
                format!("the bump sensor of {part} closed"),
            ));
            return;
        }
        let pose = self.engine.pose();
        if let Some(fence) = &limits.geofence {
            if !fence.contains(&pose.position()) {
                self.failure = Some((
                    FailureReason::GeofenceBreach,
                    format!("left the geofence at ({:.2}, {:.2})", pose.x_m, pose.y_m),
                ));
                return;
            }
        }
        if self.now >= SimTime::from_secs_f64(limits.max_duration_s) {
            self.failure = Some((
                FailureReason::MissionTimeLimit,
                format!("{} s limit reached", limits.max_duration_s),
            ));
        }
    }

    /// Applies the step's tick (and its timeout): the next step, a retry, or the end.
    fn transition(&mut self, tick: Tick) {
        let Some(current) = self.current.as_ref() else {
            return;
        };
        let (now, started) = (self.now, current.started);
        let step = &self.spec.steps[self.step_index];
        let timed_out = step
            .timeout_s
            .is_some_and(|t| now.0 - started.0 >= SimTime::from_secs_f64(t).0);
        match tick {
            Tick::Running if timed_out => {
                let reason = StepError::Timeout {
                    after_s: step.timeout_s.unwrap_or(0.0),
                };
                self.current = None;
                self.fail_step(started, reason, true);
            }
            Tick::Running => {}
            Tick::Done => {
                if let Some(targets) = current.step.settle_targets() {
                    let m = self.metrics.settle(self.step_index, started, &targets);
                    self.settle.push((step.name.clone(), m));
                }
                let record = &mut self.records[self.step_index];
                record.outcome = Outcome::Success;
                record.detail = None;
                record.duration_s += (now.0 - started.0) as f64 / 1e9;
                self.engine
                    .event(now, EventKind::StepDone, Some(&step.name), String::new());
                self.current = None;
                self.step_index += 1;
            }
            Tick::Failed(reason) => {
                self.current = None;
                self.fail_step(started, reason, false);
            }
        }
    }

    /// Applies a failed step's `on_failure` (the step started at `started`).
    fn fail_step(&mut self, started: SimTime, reason: StepError, timeout: bool) {
        match self.next_after_failure(started, reason, timeout) {
            Next::Goto(i) => self.step_index = i,
            Next::Abort(r, d) => self.failure = Some((r, d)),
        }
    }

    fn next_after_failure(&mut self, started: SimTime, reason: StepError, timeout: bool) -> Next {
        let reason = reason.to_string();
        let index = self.step_index;
        let now = self.now;
        let step = &self.spec.steps[index];
        let record = &mut self.records[index];
        record.outcome = Outcome::Failure;
        record.duration_s += (now.0 - started.0) as f64 / 1e9;
        record.detail = Some(reason.clone());
        self.engine
            .event(now, EventKind::StepFailed, Some(&step.name), reason.clone());
        let kind = if timeout {
            FailureReason::StepTimeout
        } else {
            FailureReason::StepFailed
        };
        let position = |name: &String| self.spec.steps.iter().position(|s| &s.name == name);
        match &step.on_failure {
            OnFailure::Abort => Next::Abort(kind, format!("step {}: {reason}", step.name)),
            OnFailure::Retry { times, from } if record.retries < *times => {
                record.retries += 1;
                let detail = format!("retry {} of {}", record.retries, times);
                let target = from.as_ref().and_then(position).unwrap_or(index);
                self.engine
                    .event(now, EventKind::Retry, Some(&step.name), detail);
                Next::Goto(target)
            }
            OnFailure::Retry { times, .. } => Next::Abort(
                kind,
                format!("step {}: {reason} (after {times} retries)", step.name),
            ),
            OnFailure::Goto(name) => Next::Goto(position(name).unwrap_or(index + 1)),
        }
    }

    /// Step `index`'s metrics: its tracking errors, its leg-end errors and the settle
    /// metrics of its last finished run.
    fn step_metrics(&self, index: usize) -> StepMetrics {
        let name = &self.records[index].name;
        let since_s = self.metrics.last_start(index).as_secs_f64();
        let leg: Vec<f64> = self
            .engine
            .leg_errors
            .iter()
            .filter(|(t, s, _)| s == name && *t >= since_s)
            .map(|(_, _, e)| *e)
            .collect();
        StepMetrics {
            tracking: self.metrics.tracking(index),
            leg_tracking_error_m: ErrorStats::from_samples("leg error", &leg).ok(),
            settle: self
                .settle
                .iter()
                .rev()
                .find(|(s, _)| s == name)
                .map(|(_, m)| *m),
        }
    }

    /// The run's output.
    fn finish(mut self, seed: u64, scene: Scene) -> RunOutput {
        let stats = *self.control.mpc().stats();
        let end = self
            .failure
            .as_ref()
            .map_or("success".to_string(), |f| f.1.clone());
        self.engine
            .event(self.now, EventKind::MissionEnd, None, end);
        self.send_events();
        let vision = self.engine.vision_stats();
        let metrics: Vec<StepMetrics> = (0..self.records.len())
            .map(|i| self.step_metrics(i))
            .collect();
        for (record, m) in self.records.iter_mut().zip(metrics) {
            record.metrics = m;
        }
        RunOutput {
            mission: self.spec.name.clone(),
            seed,
            outcome: if self.failure.is_none() {
                Outcome::Success
            } else {
                Outcome::Failure
            },
            failure_reason: self.failure.as_ref().map(|f| f.0),
            failure_detail: self.failure.map(|f| f.1),
            duration_s: self.now.as_secs_f64(),
            steps: self.records,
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
            control_faults: self.control.faults(),
            events: self.engine.events,
            leg_errors: self.engine.leg_errors,
            settle: self.settle,
            scene,
            vision,
        }
    }
}

/// A contact of the truth channel as an event.
fn contact_event(c: &ContactTruth) -> (EventKind, String) {
    let what = match c.with {
        ContactWith::Wall => "the pool wall".to_string(),
        ContactWith::Obstacle(i) => format!("obstacle {i}"),
        ContactWith::Target(i) => format!("target {i}"),
    };
    // Bumping a floating target is recorded, not fatal (the simulated target keeps its drift:
    // the hull does not push it).
    let kind = if matches!(c.with, ContactWith::Target(_)) {
        EventKind::TargetBumped
    } else {
        EventKind::Collision
    };
    (kind, format!("{:?} hit {what}", c.part))
}

/// A capture judged by the simulator as an event.
fn capture_event(c: &CaptureTruth) -> (EventKind, String) {
    let detail = match c.target {
        Some(i) => format!(
            "target {i} {} at {:.3} m from the body centre (capture radius {} m)",
            if c.held { "held" } else { "missed" },
            c.miss_m,
            c.radius_m
        ),
        None => "no free target to take hold of".to_string(),
    };
    (EventKind::CaptureJudged, detail)
}
