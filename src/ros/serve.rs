//! `quadboat sim serve`: the built-in simulator as a process of its own behind the topics a
//! real boat's drivers offer ([`crate::ros::plant`] lists them), so that the engine and the
//! simulator run as two processes, as with Gazebo.
//!
//! The server builds the mission's simulated plant (with its faults and imperfections, as
//! `quadboat run` does), renders every camera frame and publishes, each step: the sensors the
//! plant delivered (image and camera info, pose fix, joint encoders, payload switch), then the
//! clock. It steps at the mission's control rate, one of two ways:
//! - lockstep (the default): a step is taken once the engine's commands for the current time
//!   have arrived (its joint rate command, the last of a tick's, stamped with that time), so a
//!   run is as fast as both processes allow and no tick is ever missed; while it waits it
//!   repeats its latest messages every [`HEARTBEAT`], for an engine that is still joining;
//! - free running: steps are paced by the wall clock (times a real-time factor) and the latest
//!   commands are held, as a live vehicle would.
//!
//! It ends when the engine publishes the mission's end, when no command has come for
//! `idle_timeout_s`, or when the simulation fails, and reports what the simulator's truth
//! knows ([`ServeSummary`]).

use crate::mission::runner::RunError;
use crate::model::{Period, Pose2, SimTime};
use crate::perception::pipeline::PerceptionMode;
use crate::plant::{
    CameraObservation, Commands, Plant, Sensors, Stamped, ThrusterCommand, TruthEvent,
};
use crate::ros::msgs::{self, JointState, Pose3};
use crate::ros::node::{LinkError, Received, RosNode, RosPublisher, RosSubscriber};
use crate::ros::plant::{joint_values, legs_from, yaw_quaternion};
use crate::ros::spec::{RosSpec, ThrustUnits};
use crate::ros::wire::Qos;
use crate::sim::scenario::{build, SimMission};
use serde::Serialize;
use std::path::Path;
use std::time::{Duration, Instant};
use zenoh::bytes::ZBytes;

/// How often a waiting lockstep server repeats its latest messages.
pub const HEARTBEAT: Duration = Duration::from_millis(200);

/// How the server steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServeOptions {
    /// Step when the engine's commands arrive (else by the wall clock).
    pub lockstep: bool,
    /// Simulated seconds per wall-clock second when free running.
    pub real_time_factor: f64,
    /// End after this long without a command, s.
    pub idle_timeout_s: f64,
}

impl Default for ServeOptions {
    fn default() -> Self {
        Self {
            lockstep: true,
            real_time_factor: 1.0,
            idle_timeout_s: 10.0,
        }
    }
}

/// An error that stops the server.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The simulated plant could not be built.
    #[error(transparent)]
    Build(#[from] RunError),
    /// The link failed.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// The mission's camera makes no pixels.
    #[error(
        "the mission's perception mode is `corners`: `sim serve` publishes camera images; set \
         `perception: {{mode: rendered}}`"
    )]
    NoPixels,
}

/// A target at the end, from the simulator's truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetEnd {
    /// Its name.
    pub name: String,
    /// Held by the vehicle.
    pub carried: bool,
    /// Released inside the shore zone.
    pub delivered: bool,
}

/// What a served run did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ServeSummary {
    /// Why it ended: `mission_end` (with the engine's detail), `idle` or the plant's error.
    pub ended: String,
    /// Simulated time at the end, s.
    pub sim_time_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Camera frames published.
    pub frames: u64,
    /// Captures the simulator judged (taken or missed).
    pub captures: usize,
    /// Contacts that began.
    pub contacts: usize,
    /// The targets at the end.
    pub targets: Vec<TargetEnd>,
}

/// What the server publishes, in the order a step publishes it (the clock last).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Out {
    Image,
    CameraInfo,
    Pose,
    Joints,
    Payload,
    Clock,
}

impl Out {
    const ALL: [Out; 6] = [
        Self::Image,
        Self::CameraInfo,
        Self::Pose,
        Self::Joints,
        Self::Payload,
        Self::Clock,
    ];
}

/// The publishers, by [`Out`], with the latest payload of each for the heartbeat (a shared
/// buffer: keeping it copies nothing).
struct Sensorium {
    publishers: Vec<RosPublisher>,
    latest: [Option<ZBytes>; 6],
}

/// The command subscriptions and the commands they hold.
struct Commander {
    thrusters: RosSubscriber,
    joint_rates: RosSubscriber,
    release: RosSubscriber,
    state: RosSubscriber,
    commands: Commands,
    /// The stamp of the latest joint rate command, ns.
    last_stamp_ns: Option<u64>,
    last_heard: Option<Instant>,
    ended: Option<String>,
}

impl Sensorium {
    fn open(node: &RosNode, spec: &RosSpec) -> Result<Self, LinkError> {
        let t = &spec.topics;
        let publishers = Out::ALL
            .iter()
            .map(|out| {
                let (name, ty, qos) = match out {
                    Out::Image => (&t.image, spec.image_type(), Qos::SENSOR_DATA),
                    Out::CameraInfo => (&t.camera_info, msgs::CAMERA_INFO, Qos::SENSOR_DATA),
                    Out::Pose => (&t.pose, spec.pose_type(), Qos::SENSOR_DATA),
                    Out::Joints => (&t.joint_states, msgs::JOINT_STATE, Qos::SENSOR_DATA),
                    Out::Payload => (&t.payload_held, msgs::BOOL, Qos::TOPIC),
                    Out::Clock => (&t.clock, msgs::CLOCK, Qos::TOPIC),
                };
                node.publisher(&spec.topic(&spec.sim_node, name), ty, qos)
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            publishers,
            latest: Default::default(),
        })
    }

    /// Publishes `payload` as `out` and keeps it for the heartbeat.
    fn put(&mut self, out: Out, payload: Vec<u8>) -> Result<(), LinkError> {
        let payload = ZBytes::from(payload);
        self.publishers[out as usize].put(payload.clone())?;
        self.latest[out as usize] = Some(payload);
        Ok(())
    }

    /// Publishes every kept payload again, the clock last.
    fn repeat(&mut self) -> Result<(), LinkError> {
        for (publisher, payload) in self.publishers.iter_mut().zip(&self.latest) {
            if let Some(p) = payload {
                publisher.put(p.clone())?;
            }
        }
        Ok(())
    }

    fn has_pose_and_joints(&self) -> bool {
        [Out::Pose, Out::Joints]
            .iter()
            .all(|out| self.latest[*out as usize].is_some())
    }
}

/// The payload of a camera frame as `spec`'s image type: raw `mono8`, or PNG in a
/// `CompressedImage` (lossless, so the engine detects on the same pixels).
fn image_payload(spec: &RosSpec, stamp_ns: u64, image: &image::GrayImage) -> Option<Vec<u8>> {
    let frame_id = &spec.frames.camera;
    if spec.image_type() != msgs::COMPRESSED_IMAGE {
        return Some(msgs::encode_mono8(stamp_ns, frame_id, image));
    }
    let mut png = Vec::new();
    image::DynamicImage::ImageLuma8(image.clone())
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .ok()?;
    Some(msgs::encode_compressed(stamp_ns, frame_id, "png", &png))
}

/// The payload of a pose fix as `spec`'s pose type.
fn pose_payload(spec: &RosSpec, fix: &Stamped<Pose2>) -> Vec<u8> {
    let f = &spec.frames;
    let pose = Pose3 {
        position: [fix.value.x_m, fix.value.y_m, 0.0],
        orientation_xyzw: yaw_quaternion(fix.value.yaw_rad),
    };
    if spec.pose_type() != msgs::ODOMETRY {
        return msgs::encode_pose_stamped(fix.time.0, &f.world, &pose);
    }
    msgs::encode_odometry(&msgs::Odometry {
        stamp_ns: fix.time.0,
        frame_id: f.world.clone(),
        child_frame_id: f.body.clone(),
        pose,
        ..msgs::Odometry::default()
    })
}

/// Publishes what `sensors` holds, then the clock at `now`; returns the frames published.
fn publish_sensors(
    out: &mut Sensorium,
    spec: &RosSpec,
    mut sensors: Sensors,
    now: SimTime,
) -> Result<u64, LinkError> {
    let f = &spec.frames;
    let mut frames = 0;
    if let Some(CameraObservation::Frame(mut frame)) = sensors.camera.take() {
        let stamp = frame.time().0;
        let camera = frame.camera().clone();
        if let Some(payload) = frame
            .whole()
            .ok()
            .and_then(|i| image_payload(spec, stamp, i))
        {
            out.put(
                Out::CameraInfo,
                msgs::encode_camera_info(stamp, &f.camera, &camera),
            )?;
            out.put(Out::Image, payload)?;
            frames += 1;
        }
    }
    if let Some(fix) = &sensors.pose_fix {
        out.put(Out::Pose, pose_payload(spec, fix))?;
    }
    if let Some(joints) = sensors.joints {
        let js = JointState {
            stamp_ns: joints.time.0,
            frame_id: f.body.clone(),
            name: spec.joint_names.clone(),
            position: joint_values(&joints.value.legs),
            velocity: Vec::new(),
            effort: Vec::new(),
        };
        out.put(Out::Joints, msgs::encode_joint_state(&js))?;
    }
    if let Some(held) = sensors.payload_held {
        out.put(Out::Payload, msgs::encode_bool(held.value))?;
    }
    out.put(Out::Clock, msgs::encode_clock(now.0))?;
    Ok(frames)
}

impl Commander {
    fn open(node: &RosNode, spec: &RosSpec) -> Result<Self, LinkError> {
        let t = &spec.topics;
        let topic = |name: &str| spec.topic(&spec.sim_node, name);
        let deep = Qos {
            depth: 100,
            ..Qos::TOPIC
        };
        Ok(Self {
            thrusters: node.subscriber(&topic(&t.thrusters), msgs::FLOAT64_MULTI_ARRAY, deep)?,
            joint_rates: node.subscriber(&topic(&t.joint_rates), msgs::JOINT_STATE, deep)?,
            release: node.subscriber(&topic(&t.release), msgs::BOOL, deep)?,
            state: node.subscriber(&topic(&t.mission_state), msgs::STRING, deep)?,
            commands: Commands::stop(),
            last_stamp_ns: None,
            last_heard: None,
            ended: None,
        })
    }

    /// Takes every waiting command into the held commands.
    fn take(&mut self, spec: &RosSpec) {
        if let Some(values) = self
            .thrusters
            .drain()
            .iter()
            .rev()
            .find_map(|r| msgs::decode_f64_multi_array(&r.payload).ok())
        {
            let four = <[f64; 4]>::try_from(values.as_slice()).ok();
            if let Some(v) = four.filter(|v| v.iter().all(|x| x.is_finite())) {
                self.commands.thrusters = match spec.thrust_units {
                    ThrustUnits::DutyPct => ThrusterCommand::DutyPct(v),
                    ThrustUnits::Newtons => ThrusterCommand::ThrustN(v),
                };
            }
        }
        for r in self.release.drain() {
            if msgs::decode_bool(&r.payload) == Ok(true) {
                self.commands.release_payload = true;
            }
        }
        for r in self.joint_rates.drain() {
            self.take_joint_rates(&r, spec);
        }
        for r in self.state.drain() {
            let Ok(text) = msgs::decode_string(&r.payload) else {
                continue;
            };
            let Ok(event) = serde_json::from_str::<serde_json::Value>(&text) else {
                continue;
            };
            if event["kind"] == "mission_end" {
                self.ended = Some(format!(
                    "mission_end: {}",
                    event["detail"].as_str().unwrap_or("")
                ));
            }
        }
    }

    /// No command for `timeout_s` since the last one (a server nobody has joined yet waits).
    fn idle(&self, timeout_s: f64) -> bool {
        self.last_heard
            .is_some_and(|t| t.elapsed().as_secs_f64() > timeout_s)
    }

    /// Holds the joint rates of a received command and notes its stamp.
    fn take_joint_rates(&mut self, r: &Received, spec: &RosSpec) {
        if let Ok(js) = msgs::decode_joint_state(&r.payload) {
            let finite = js.velocity.iter().all(|v| v.is_finite());
            if let Some(legs) =
                legs_from(&js.name, &js.velocity, &spec.joint_names).filter(|_| finite)
            {
                self.commands.joint_rates = legs;
                self.last_stamp_ns = Some(js.stamp_ns);
                self.last_heard = Some(Instant::now());
            }
        }
    }
}

/// Serves `file`'s simulated plant under `spec`'s names until the mission ends (module docs);
/// `log` hears what the server is doing.
///
/// # Errors
/// [`ServeError`] when the plant cannot be built or the link fails.
pub fn serve(
    file: &SimMission,
    mission_dir: &Path,
    seed: u64,
    spec: &RosSpec,
    options: &ServeOptions,
    mut log: impl FnMut(&str),
) -> Result<ServeSummary, ServeError> {
    let mission = &file.mission;
    if mission.perception.mode != PerceptionMode::Rendered {
        return Err(ServeError::NoPixels);
    }
    let (mut plant, _start) = build(file, mission_dir, seed)?;
    plant.stream_camera(true);
    let period = Period::from_hz(mission.control.control_rate_hz).unwrap_or(Period(20_000_000));
    let node = RosNode::open(&spec.zenoh, spec.domain_id, &spec.namespace, &spec.sim_node)?;
    let mut out = Sensorium::open(&node, spec)?;
    let mut cmd = Commander::open(&node, spec)?;
    log(&format!(
        "serving {} as {}/{} ({} listening on {}, connecting to {})",
        mission.name,
        spec.namespace,
        spec.sim_node,
        spec.zenoh.mode.as_str(),
        spec.zenoh.listen.join(", "),
        spec.zenoh.connect.join(", ")
    ));
    let started = Instant::now();
    let mut steps = 0;
    let mut frames = 0;
    let mut now = plant.time();
    frames += publish_sensors(&mut out, spec, plant.sense(), now)?;
    let ended = loop {
        let end = if options.lockstep {
            wait_for_commands(&mut out, &mut cmd, spec, options, now)?
        } else {
            wait_for_the_clock(&mut cmd, spec, options, started, now)
        };
        if let Some(end) = end {
            break end;
        }
        plant.actuate(&cmd.commands);
        cmd.commands.release_payload = false;
        now = now.after(period);
        if let Err(e) = plant.advance_to(now) {
            break e.to_string();
        }
        steps += 1;
        frames += publish_sensors(&mut out, spec, plant.sense(), now)?;
    };
    // The end's last commands (a release at the shore, say) take effect as they would in
    // one process, where actuating alone lets a payload go.
    cmd.take(spec);
    plant.actuate(&cmd.commands);
    Ok(ServeSummary {
        ended,
        sim_time_s: now.as_secs_f64(),
        steps,
        frames,
        ..truth_summary(&plant, file)
    })
}

/// The captures, contacts and targets' states the simulator's truth holds now.
fn truth_summary(plant: &impl Plant, file: &SimMission) -> ServeSummary {
    let events = plant.truth_events_since(0);
    let captures = events
        .iter()
        .filter(|e| matches!(e, TruthEvent::Capture(_)))
        .count();
    let targets = plant.truth().map_or_else(Vec::new, |truth| {
        file.scenario
            .world
            .targets
            .iter()
            .zip(&truth.targets)
            .map(|(t, s)| TargetEnd {
                name: t.name.clone(),
                carried: s.carried,
                delivered: s.delivered,
            })
            .collect()
    });
    ServeSummary {
        ended: String::new(),
        sim_time_s: 0.0,
        steps: 0,
        frames: 0,
        captures,
        contacts: events.len() - captures,
        targets,
    }
}

/// Waits, free running, until the wall clock (times the real-time factor) reaches `now`,
/// then takes the latest commands; why the run ended, if it did.
fn wait_for_the_clock(
    cmd: &mut Commander,
    spec: &RosSpec,
    options: &ServeOptions,
    started: Instant,
    now: SimTime,
) -> Option<String> {
    let due = started + Duration::from_secs_f64(now.as_secs_f64() / options.real_time_factor);
    std::thread::sleep(due.saturating_duration_since(Instant::now()));
    cmd.take(spec);
    if cmd.ended.is_some() {
        return cmd.ended.clone();
    }
    cmd.idle(options.idle_timeout_s).then(|| "idle".to_string())
}

/// Waits, in lockstep, until the engine's commands for `now` have arrived (`None`), or the
/// mission has ended or gone idle (why, as `Some`). Before the engine has sent anything, and
/// while no pose fix and joint reading have been published, it does not wait at all.
fn wait_for_commands(
    out: &mut Sensorium,
    cmd: &mut Commander,
    spec: &RosSpec,
    options: &ServeOptions,
    now: SimTime,
) -> Result<Option<String>, LinkError> {
    let mut last_repeat = Instant::now();
    loop {
        cmd.take(spec);
        if let Some(end) = cmd.ended.clone() {
            return Ok(Some(end));
        }
        if cmd.last_stamp_ns.is_some_and(|s| s >= now.0)
            || (cmd.last_stamp_ns.is_none() && !out.has_pose_and_joints())
        {
            return Ok(None);
        }
        if cmd.idle(options.idle_timeout_s) {
            return Ok(Some("idle".to_string()));
        }
        if let Some(r) = cmd.joint_rates.recv_timeout(Duration::from_millis(20)) {
            cmd.take_joint_rates(&r, spec);
        }
        if last_repeat.elapsed() >= HEARTBEAT {
            out.repeat()?;
            last_repeat = Instant::now();
        }
    }
}
