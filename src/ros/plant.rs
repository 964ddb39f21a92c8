//! [`RosPlant`]: a vehicle reached over ROS 2 (a real boat's drivers, a Gazebo or VRX model,
//! or `quadboat sim serve`), implementing [`Plant`].
//!
//! It subscribes the camera (`Image` or `CompressedImage`, with `CameraInfo`), the pose fix
//! (`PoseStamped` or `Odometry`), the joint encoders (`JointState` positions) and the payload
//! switch (`Bool`), and publishes the thruster command (`Float64MultiArray`, duty cycles or
//! newtons), the joint rate command (`JointState` velocities, published last of a tick's
//! commands), the release (`Bool`) and the mission's events (`String`, JSON). Names come from
//! the mission's `plant.ros2` section ([`RosSpec`]).
//!
//! Time: every measurement is placed at its message's stamp, counted from the plant's origin
//! (the clock when the plant connected); a payload switch message, which has no stamp, at its
//! arrival. With `clock: wall` the plant is live: [`Plant::advance_to`] waits for the wall
//! clock. With `clock: ros` it follows the clock topic (`use_sim_time`): it waits until the
//! simulator's clock reaches the tick, and gives up after `clock_timeout_s` of silence.
//! A message older than the last of its stream (a repeat) is dropped, so the engine's
//! failsafes see every stream's true age and trip on a silent one as in simulation.
//!
//! The plant measures its own link: for every camera frame it takes in, the wall-clock time
//! from the frame's publication (its attachment's source time) to the publication of the next
//! thruster command, the command computed with that frame ([`LinkStats`]).

use crate::model::{LegJoints, Pose2, Posture, SimTime, ThrusterParams};
use crate::perception::camera::CameraModel;
use crate::plant::{
    CameraObservation, Commands, Plant, PlantError, Sensors, Stamped, StoredFrame, ThrusterCommand,
};
use crate::ros::msgs::{self, JointState, MsgType};
use crate::ros::node::{wall_ns, LinkError, Received, RosNode, RosPublisher, RosSubscriber};
use crate::ros::spec::{ClockSource, RosSpec, ThrustUnits};
use crate::ros::wire::Qos;
use crate::telemetry::Event;
use image::GrayImage;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// An error connecting the plant.
#[derive(Debug, thiserror::Error)]
pub enum ConnectError {
    /// The Zenoh link failed.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// A live plant's stamps are not wall-clock times.
    #[error(
        "the pose fix on {topic} is stamped {stamp_s:.3} s, {off_s:.0} s away from the wall \
         clock: the plant keeps a clock of its own (a simulator's); follow it with \
         `--use-sim-time` (`plant.ros2.clock: ros`)"
    )]
    NotWallClock {
        /// The topic.
        topic: String,
        /// The stamp, s since the epoch.
        stamp_s: f64,
        /// How far it is from now, s.
        off_s: f64,
    },
    /// A stream the engine needs stayed silent.
    #[error(
        "no message on {topic} ({ty}) within {timeout_s} s: is the vehicle (or `quadboat sim \
         serve`) publishing it, and is the Zenoh router at {router} reachable?"
    )]
    Silent {
        /// The topic.
        topic: String,
        /// Its type.
        ty: &'static str,
        /// How long it waited, s.
        timeout_s: f64,
        /// Where the session connects.
        router: String,
    },
}

/// How long the engine waits for the clock to move before it sends its last commands again.
pub const RESEND_AFTER: Duration = Duration::from_millis(250);

/// How far ahead of the plant's clock a message may be stamped, s (clocks of two hosts
/// differ a little).
pub const FUTURE_SLACK_S: f64 = 0.5;

/// How far a live plant's stamps may be from the wall clock, s.
pub const WALL_CLOCK_SLACK_S: f64 = 600.0;

/// The link's latency from a camera frame's publication to the thruster command computed
/// with it, wall clock.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LinkStats {
    /// One latency per frame taken in, s.
    pub frame_to_command_s: Vec<f64>,
    /// Messages dropped, by topic, with why (undecodable, older than the last, from the
    /// future, not finite, a frame of another size); the first 100. A repeat of the last
    /// message (the same stamp) is dropped without a count.
    pub dropped: Vec<(String, String)>,
}

impl LinkStats {
    /// The `q`-quantile (0..1, nearest rank) of the frame-to-command latencies, s.
    pub fn latency_quantile_s(&self, q: f64) -> Option<f64> {
        let mut v = self.frame_to_command_s.clone();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
        Some(v[rank - 1])
    }
}

/// The subscriptions.
struct Inputs {
    image: RosSubscriber,
    camera_info: RosSubscriber,
    pose: RosSubscriber,
    joints: RosSubscriber,
    payload: RosSubscriber,
    clock: Option<RosSubscriber>,
}

/// The publishers.
struct Outputs {
    thrusters: RosPublisher,
    joint_rates: RosPublisher,
    release: RosPublisher,
    state: RosPublisher,
}

/// The newest message of each stream not yet handed to the engine.
#[derive(Default)]
struct Pending {
    pose: Option<Stamped<Pose2>>,
    joints: Option<Stamped<Posture>>,
    payload: Option<Stamped<bool>>,
    /// The frame and its publication time (ns since the epoch), if it had an attachment.
    frame: Option<(StoredFrame, Option<i64>)>,
    /// The stamps already taken, per [`Timed`] stream: repeats are dropped.
    last_ns: [Option<u64>; 3],
}

/// The streams whose messages carry a stamp.
#[derive(Debug, Clone, Copy)]
enum Timed {
    Pose,
    Joints,
    Camera,
}

impl Timed {
    /// The stream's topic.
    fn topic(self, inputs: &Inputs) -> &str {
        match self {
            Self::Pose => inputs.pose.topic(),
            Self::Joints => inputs.joints.topic(),
            Self::Camera => inputs.image.topic(),
        }
    }
}

/// Where the plant's time comes from.
enum Clock {
    Wall { origin_ns: i64 },
    Ros { origin_ns: u64, latest_ns: u64 },
}

/// A vehicle over ROS 2 (module docs).
pub struct RosPlant {
    spec: RosSpec,
    /// The session and the node's token, open as long as the plant is.
    _node: RosNode,
    inputs: Inputs,
    outputs: Outputs,
    thruster: ThrusterParams,
    camera: CameraModel,
    clock: Clock,
    now: SimTime,
    streaming: bool,
    pending: Pending,
    frame_published_ns: Option<i64>,
    /// The last tick's thruster and joint rate payloads, sent again while the clock waits.
    last_commands: Option<(Vec<u8>, Vec<u8>)>,
    stats: Arc<Mutex<LinkStats>>,
}

/// The ROS 2 quaternion (x, y, z, w) of a heading about z.
pub fn yaw_quaternion(yaw_rad: f64) -> [f64; 4] {
    [0.0, 0.0, (yaw_rad / 2.0).sin(), (yaw_rad / 2.0).cos()]
}

/// The heading about z of a quaternion (x, y, z, w).
pub fn quaternion_yaw(q: [f64; 4]) -> f64 {
    let [x, y, z, w] = q;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// The 16 joint values of `posture`, leg 1 to 4, each HEE, HFE, KFE, AEE.
pub fn joint_values(legs: &[LegJoints; 4]) -> Vec<f64> {
    legs.iter()
        .flat_map(|l| [l.hee_rad, l.hfe_rad, l.kfe_rad, l.aee_rad])
        .collect()
}

/// The legs' joints from a `JointState`'s `values` under `names`, by the configured joint
/// names; `None` when one is missing or the lists differ in length.
pub fn legs_from(
    names: &[String],
    values: &[f64],
    joint_names: &[String],
) -> Option<[LegJoints; 4]> {
    if names.len() != values.len() {
        return None;
    }
    let value = |j: usize| {
        names
            .iter()
            .position(|n| *n == joint_names[j])
            .map(|i| values[i])
    };
    let mut legs = [LegJoints::default(); 4];
    for (leg, l) in legs.iter_mut().enumerate() {
        let b = leg * 4;
        *l = LegJoints {
            hee_rad: value(b)?,
            hfe_rad: value(b + 1)?,
            kfe_rad: value(b + 2)?,
            aee_rad: value(b + 3)?,
        };
    }
    Some(legs)
}

/// The four numbers of a thruster command in `units`.
pub fn thruster_values(
    command: &ThrusterCommand,
    units: ThrustUnits,
    t: &ThrusterParams,
) -> [f64; 4] {
    use crate::control::allocation::pwm::{duty_from_thrust, thrust_from_duty};
    match (command, units) {
        (ThrusterCommand::DutyPct(d), ThrustUnits::DutyPct) => *d,
        (ThrusterCommand::ThrustN(f), ThrustUnits::Newtons) => *f,
        (ThrusterCommand::DutyPct(d), ThrustUnits::Newtons) => d.map(|d| thrust_from_duty(t, d)),
        (ThrusterCommand::ThrustN(f), ThrustUnits::DutyPct) => f.map(|f| duty_from_thrust(t, f)),
    }
}

impl RosPlant {
    /// Joins the ROS system of `spec` as the engine's node, waits for the clock (with
    /// `clock: ros`) and for a first pose fix and joint reading, and commands the safe state.
    /// `camera` is the mission's camera, used until a `CameraInfo` arrives; `thruster` converts
    /// thruster commands between duty cycles and newtons.
    ///
    /// # Errors
    /// [`ConnectError`] when the link cannot be opened or a stream stays silent.
    pub fn connect(
        spec: &RosSpec,
        camera: CameraModel,
        thruster: ThrusterParams,
    ) -> Result<Self, ConnectError> {
        let node = RosNode::open(
            &spec.zenoh,
            spec.domain_id,
            &spec.namespace,
            &spec.engine_node,
        )?;
        let topic = |name: &str| spec.topic(&spec.engine_node, name);
        let t = &spec.topics;
        let sub = |name: &str, ty: MsgType, qos: Qos| node.subscriber(&topic(name), ty, qos);
        let images = Qos {
            depth: 2,
            ..Qos::SENSOR_DATA
        };
        let inputs = Inputs {
            image: sub(&t.image, spec.image_type(), images)?,
            camera_info: sub(&t.camera_info, msgs::CAMERA_INFO, Qos::SENSOR_DATA)?,
            pose: sub(&t.pose, spec.pose_type(), Qos::SENSOR_DATA)?,
            joints: sub(&t.joint_states, msgs::JOINT_STATE, Qos::SENSOR_DATA)?,
            payload: sub(&t.payload_held, msgs::BOOL, Qos::TOPIC)?,
            clock: match spec.clock {
                ClockSource::Ros => Some(sub(
                    &t.clock,
                    msgs::CLOCK,
                    Qos {
                        depth: 1,
                        ..Qos::SENSOR_DATA
                    },
                )?),
                ClockSource::Wall => None,
            },
        };
        let publ = |name: &str, ty: MsgType| node.publisher(&topic(name), ty, Qos::TOPIC);
        let outputs = Outputs {
            thrusters: publ(&t.thrusters, msgs::FLOAT64_MULTI_ARRAY)?,
            joint_rates: publ(&t.joint_rates, msgs::JOINT_STATE)?,
            release: publ(&t.release, msgs::BOOL)?,
            state: publ(&t.mission_state, msgs::STRING)?,
        };
        let mut plant = Self {
            spec: spec.clone(),
            _node: node,
            inputs,
            outputs,
            thruster,
            camera,
            clock: Clock::Wall {
                origin_ns: wall_ns(),
            },
            now: SimTime::ZERO,
            streaming: false,
            pending: Pending::default(),
            frame_published_ns: None,
            last_commands: None,
            stats: Arc::new(Mutex::new(LinkStats::default())),
        };
        plant.wait_for_startup()?;
        plant.actuate(&Commands::stop());
        Ok(plant)
    }

    /// A handle on the link's statistics, for after the run.
    pub fn stats(&self) -> Arc<Mutex<LinkStats>> {
        Arc::clone(&self.stats)
    }

    fn silent(&self, topic: &str, ty: &'static str) -> ConnectError {
        ConnectError::Silent {
            topic: self.spec.topic(&self.spec.engine_node, topic),
            ty,
            timeout_s: self.spec.startup_timeout_s,
            router: self.spec.zenoh.connect.join(", "),
        }
    }

    /// Waits for the clock's first reading (its origin) and a first pose fix and joint
    /// reading, which stay pending for the first [`Plant::sense`].
    fn wait_for_startup(&mut self) -> Result<(), ConnectError> {
        let deadline = Instant::now() + Duration::from_secs_f64(self.spec.startup_timeout_s);
        if let Some(clock) = &self.inputs.clock {
            let first = loop {
                let left = deadline.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    return Err(self.silent(&self.spec.topics.clock, msgs::CLOCK.name));
                }
                if let Some(r) = clock.recv_timeout(left.min(Duration::from_millis(100))) {
                    if let Ok(ns) = msgs::decode_clock(&r.payload) {
                        break ns;
                    }
                }
            };
            self.clock = Clock::Ros {
                origin_ns: first,
                latest_ns: first,
            };
        } else {
            self.clock = Clock::Wall {
                origin_ns: wall_ns(),
            };
        }
        loop {
            self.take_inputs();
            if self.pending.pose.is_some() && self.pending.joints.is_some() {
                return self.check_stamps_are_wall_clock();
            }
            if Instant::now() >= deadline {
                let (topic, ty) = if self.pending.pose.is_none() {
                    (self.spec.topics.pose.clone(), self.spec.pose_type().name)
                } else {
                    (
                        self.spec.topics.joint_states.clone(),
                        msgs::JOINT_STATE.name,
                    )
                };
                return Err(self.silent(&topic, ty));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// With the wall clock, refuses a pose fix stamped more than [`WALL_CLOCK_SLACK_S`] away
    /// from now: the plant keeps another clock (a simulator's), and every stamp would be
    /// misplaced.
    fn check_stamps_are_wall_clock(&self) -> Result<(), ConnectError> {
        let (Clock::Wall { origin_ns }, Some(stamp)) =
            (&self.clock, self.pending.last_ns[Timed::Pose as usize])
        else {
            return Ok(());
        };
        let off_s = (stamp as f64 - *origin_ns as f64) * 1e-9;
        if off_s.abs() > WALL_CLOCK_SLACK_S {
            return Err(ConnectError::NotWallClock {
                topic: self
                    .spec
                    .topic(&self.spec.engine_node, &self.spec.topics.pose),
                stamp_s: stamp as f64 * 1e-9,
                off_s,
            });
        }
        Ok(())
    }

    /// The clock's origin, ns (the stamp of plant time zero).
    fn origin_ns(&self) -> u64 {
        match self.clock {
            Clock::Wall { origin_ns } => u64::try_from(origin_ns).unwrap_or(0),
            Clock::Ros { origin_ns, .. } => origin_ns,
        }
    }

    /// Plant time of a stamp (zero for stamps before the origin).
    fn at(&self, stamp_ns: u64) -> SimTime {
        SimTime(stamp_ns.saturating_sub(self.origin_ns()))
    }

    /// The stamp of plant time `t`.
    fn stamp(&self, t: SimTime) -> u64 {
        self.origin_ns() + t.0
    }

    /// Counts a message of `topic` dropped for `why`.
    fn dropped(&self, topic: &str, why: impl std::fmt::Display) {
        if let Ok(mut s) = self.stats.lock() {
            if s.dropped.len() < 100 {
                s.dropped.push((topic.to_string(), why.to_string()));
            }
        }
    }

    /// Whether a stamp is newer than the last taken of `stream` and not ahead of the
    /// plant's clock by more than [`FUTURE_SLACK_S`]; records it when it is. A stamp from the
    /// future is counted and dropped: taken, it would hide every later message as a repeat
    /// and keep the stream's failsafe from ever tripping.
    fn fresh(&mut self, stream: Timed, stamp_ns: u64) -> bool {
        let ahead_s = (stamp_ns as f64 - self.stamp(self.now) as f64) * 1e-9;
        if ahead_s > FUTURE_SLACK_S {
            let why = format!("stamped {ahead_s:.3} s ahead of the clock");
            self.dropped(stream.topic(&self.inputs), why);
            return false;
        }
        let last = self.pending.last_ns[stream as usize];
        let fresh = last.is_none_or(|last| stamp_ns > last);
        if fresh {
            self.pending.last_ns[stream as usize] = Some(stamp_ns);
        } else if last != Some(stamp_ns) {
            self.dropped(
                stream.topic(&self.inputs),
                "older than the last message taken",
            );
        }
        fresh
    }

    /// Reads every waiting message into the pending state.
    fn take_inputs(&mut self) {
        for r in self.inputs.pose.drain() {
            self.take_pose(&r);
        }
        for r in self.inputs.joints.drain() {
            match msgs::decode_joint_state(&r.payload) {
                Ok(js) if js.position.iter().any(|v| !v.is_finite()) => {
                    self.dropped(self.inputs.joints.topic(), "a joint position is not finite");
                }
                Ok(js) => match legs_from(&js.name, &js.position, &self.spec.joint_names) {
                    Some(legs) if self.fresh(Timed::Joints, js.stamp_ns) => {
                        let t = self.at(js.stamp_ns);
                        self.pending.joints = Some(Stamped::new(t, Posture { legs }));
                    }
                    Some(_) => {}
                    None => self.dropped(
                        self.inputs.joints.topic(),
                        "a joint of joint_names is missing",
                    ),
                },
                Err(e) => self.dropped(self.inputs.joints.topic(), e),
            }
        }
        for r in self.inputs.payload.drain() {
            match msgs::decode_bool(&r.payload) {
                Ok(held) => self.pending.payload = Some(Stamped::new(self.now, held)),
                Err(e) => self.dropped(self.inputs.payload.topic(), e),
            }
        }
        if let Some(r) = self.inputs.camera_info.drain().pop() {
            match msgs::decode_camera_info(&r.payload)
                .map_err(|e| e.to_string())
                .and_then(|i| crate::dataset::mcap::camera_of_info(&i))
            {
                Ok(camera) => self.camera = camera,
                Err(e) => self.dropped(self.inputs.camera_info.topic(), e),
            }
        }
        // Only the newest frame is decoded: older ones would be stale by the time they count.
        if let Some(r) = self.inputs.image.drain().pop() {
            self.take_image(&r);
        }
    }

    fn take_pose(&mut self, r: &Received) {
        let decoded = if self.spec.pose_type() == msgs::ODOMETRY {
            msgs::decode_odometry(&r.payload).map(|(h, o)| (h, o.pose))
        } else {
            msgs::decode_pose_stamped(&r.payload)
        };
        match decoded {
            Ok((header, pose)) => {
                let Some(stamp) = header.stamp_ns else {
                    return self.dropped(self.inputs.pose.topic(), "negative stamp");
                };
                let q = pose.orientation_xyzw;
                let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
                if !pose.position.iter().chain(&q).all(|v| v.is_finite()) || norm < 0.5 {
                    return self.dropped(
                        self.inputs.pose.topic(),
                        "a position or orientation that is not finite, or not a rotation",
                    );
                }
                if self.fresh(Timed::Pose, stamp) {
                    let [x, y, _] = pose.position;
                    let p = Pose2::new(x, y, quaternion_yaw(pose.orientation_xyzw));
                    self.pending.pose = Some(Stamped::new(self.at(stamp), p));
                }
            }
            Err(e) => self.dropped(self.inputs.pose.topic(), e),
        }
    }

    fn take_image(&mut self, r: &Received) {
        let decoded: Result<(Option<u64>, GrayImage), String> =
            if self.spec.image_type() == msgs::COMPRESSED_IMAGE {
                msgs::decode_compressed(&r.payload)
                    .map_err(|e| e.to_string())
                    .and_then(|(h, _format, data)| {
                        image::load_from_memory(&data)
                            .map(|i| (h.stamp_ns, i.into_luma8()))
                            .map_err(|e| e.to_string())
                    })
            } else {
                msgs::decode_image(&r.payload)
                    .map_err(|e| e.to_string())
                    .and_then(|(h, raw)| {
                        raw.to_gray()
                            .map(|g| (h.stamp_ns, g))
                            .map_err(|(_, why)| why)
                    })
            };
        match decoded {
            Ok((Some(_), image))
                if (image.width(), image.height()) != (self.camera.width, self.camera.height) =>
            {
                self.dropped(
                    self.inputs.image.topic(),
                    format!(
                        "a {}x{} frame for a {}x{} camera (send its CameraInfo, or set the \
                         mission's camera)",
                        image.width(),
                        image.height(),
                        self.camera.width,
                        self.camera.height
                    ),
                );
            }
            Ok((Some(stamp), image)) => {
                if self.fresh(Timed::Camera, stamp) {
                    let frame = StoredFrame {
                        time: self.at(stamp),
                        camera: self.camera.clone(),
                        image,
                    };
                    let published = r.attachment.map(|a| a.source_timestamp_ns);
                    self.pending.frame = Some((frame, published));
                }
            }
            Ok((None, _)) => self.dropped(self.inputs.image.topic(), "negative stamp"),
            Err(e) => self.dropped(self.inputs.image.topic(), e),
        }
    }

    fn publish(&self, what: &str, result: Result<crate::ros::wire::Attachment, LinkError>) {
        if let Err(e) = result {
            self.dropped(what, e);
        }
    }
}

impl Plant for RosPlant {
    fn time(&self) -> SimTime {
        self.now
    }

    fn sense(&mut self) -> Sensors {
        self.take_inputs();
        let frame = self.pending.frame.take();
        let camera = match frame {
            Some((frame, published)) if self.streaming => {
                self.frame_published_ns = published.or(self.frame_published_ns);
                Some(CameraObservation::Frame(Box::new(frame)))
            }
            _ => None,
        };
        Sensors {
            time: self.now,
            pose_fix: self.pending.pose.take(),
            joints: self.pending.joints.take(),
            camera,
            payload_held: self.pending.payload.take(),
            bumps: Vec::new(),
        }
    }

    fn actuate(&mut self, commands: &Commands) {
        let stamp_ns = self.stamp(self.now);
        let thrust = thruster_values(&commands.thrusters, self.spec.thrust_units, &self.thruster);
        let thrust_payload = msgs::encode_f64_multi_array("thrusters", &thrust);
        let r = self.outputs.thrusters.put(thrust_payload.clone());
        if let (Ok(_), Some(published)) = (&r, self.frame_published_ns.take()) {
            if let Ok(mut s) = self.stats.lock() {
                let latency_s = wall_ns().saturating_sub(published) as f64 * 1e-9;
                // A sender's clock far off gives no latency worth keeping.
                if (0.0..=60.0).contains(&latency_s) {
                    s.frame_to_command_s.push(latency_s);
                }
            }
        }
        self.publish("thrusters", r);
        if commands.release_payload {
            let r = self.outputs.release.put(msgs::encode_bool(true));
            self.publish("release", r);
        }
        let rates = JointState {
            stamp_ns,
            frame_id: self.spec.frames.body.clone(),
            name: self.spec.joint_names.clone(),
            position: Vec::new(),
            velocity: joint_values(&commands.joint_rates),
            effort: Vec::new(),
        };
        let rates_payload = msgs::encode_joint_state(&rates);
        let r = self.outputs.joint_rates.put(rates_payload.clone());
        self.publish("joint rates", r);
        self.last_commands = Some((thrust_payload, rates_payload));
    }

    fn advance_to(&mut self, t: SimTime) -> Result<(), PlantError> {
        if t < self.now {
            return Err(PlantError::TimeBackwards {
                now: self.now,
                requested: t,
            });
        }
        let target_ns = self.stamp(t);
        match &mut self.clock {
            Clock::Wall { .. } => {
                let wait_ns = i64::try_from(target_ns).unwrap_or(i64::MAX) - wall_ns();
                if wait_ns > 0 {
                    std::thread::sleep(Duration::from_nanos(wait_ns.unsigned_abs()));
                }
            }
            Clock::Ros { latest_ns, .. } => {
                let clock = self
                    .inputs
                    .clock
                    .as_ref()
                    .expect("a ROS clock has its subscriber");
                let timeout = Duration::from_secs_f64(self.spec.clock_timeout_s);
                let mut heard = Instant::now();
                let mut resent = Instant::now();
                while *latest_ns < target_ns {
                    // A command lost on the way would hold a lockstep simulator for good.
                    if resent.elapsed() >= RESEND_AFTER {
                        if let Some((thrust, rates)) = &self.last_commands {
                            let _ = self.outputs.thrusters.put(thrust.clone());
                            let _ = self.outputs.joint_rates.put(rates.clone());
                        }
                        resent = Instant::now();
                    }
                    let got = clock.recv_timeout(Duration::from_millis(50));
                    let ns = got.and_then(|r| msgs::decode_clock(&r.payload).ok());
                    // Only a clock that moves on counts: a repeated reading is no progress.
                    if let Some(ns) = ns.filter(|ns| *ns > *latest_ns) {
                        *latest_ns = ns;
                        heard = Instant::now();
                    } else if heard.elapsed() > timeout {
                        return Err(PlantError::Stalled {
                            time: self.now,
                            what: format!(
                                "the clock ({}) stayed at {:.3} s for {} s",
                                self.spec
                                    .topic(&self.spec.engine_node, &self.spec.topics.clock),
                                (*latest_ns).saturating_sub(target_ns - t.0) as f64 * 1e-9,
                                self.spec.clock_timeout_s
                            ),
                        });
                    }
                }
            }
        }
        self.now = t;
        Ok(())
    }

    fn stream_camera(&mut self, on: bool) {
        self.streaming = on;
    }

    fn note_event(&mut self, event: &Event) {
        if let Ok(json) = serde_json::to_string(event) {
            let r = self.outputs.state.put(msgs::encode_string(&json));
            self.publish("mission state", r);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headings_survive_the_quaternion() {
        for yaw in [-3.0, -1.0, 0.0, 0.5, 3.1] {
            assert!(
                (quaternion_yaw(yaw_quaternion(yaw)) - yaw).abs() < 1e-12,
                "{yaw}"
            );
        }
        // A quarter turn about z by hand.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((quaternion_yaw([0.0, 0.0, h, h]) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn joints_are_found_by_name_in_any_order() {
        let names = crate::ros::spec::default_joint_names();
        let mut shuffled: Vec<String> = names.iter().rev().cloned().collect();
        let values: Vec<f64> = (0..16).rev().map(f64::from).collect();
        let legs = legs_from(&shuffled, &values, &names).unwrap();
        assert_eq!(
            joint_values(&legs),
            (0..16).map(f64::from).collect::<Vec<_>>()
        );
        shuffled.pop();
        assert!(legs_from(&shuffled, &values[..15], &names).is_none());
        assert!(legs_from(&names, &values[..15], &names).is_none());
    }

    #[test]
    fn thruster_units_convert_both_ways() {
        let t = ThrusterParams::default();
        // Outside the regulators' dead band a duty cycle and its thrust map to each other.
        let duties = [8.5, 8.0, 7.0, 6.5];
        let duty = ThrusterCommand::DutyPct(duties);
        let n = thruster_values(&duty, ThrustUnits::Newtons, &t);
        assert!(
            n[0] > n[1] && n[1] > 0.0 && 0.0 > n[2] && n[2] > n[3],
            "{n:?}"
        );
        let back = thruster_values(&ThrusterCommand::ThrustN(n), ThrustUnits::DutyPct, &t);
        for (a, b) in back.iter().zip(duties) {
            assert!((a - b).abs() < 1e-9, "{a} {b}");
        }
        assert_eq!(thruster_values(&duty, ThrustUnits::DutyPct, &t), duties);
        // Zero thrust is the neutral duty cycle.
        let stop = thruster_values(
            &ThrusterCommand::ThrustN([0.0; 4]),
            ThrustUnits::DutyPct,
            &t,
        );
        assert_eq!(stop, [t.pwm.duty_neutral_pct; 4]);
    }

    #[test]
    fn latency_quantiles_are_nearest_rank() {
        let s = LinkStats {
            frame_to_command_s: (1..=100).map(|i| f64::from(i) * 0.001).rev().collect(),
            dropped: Vec::new(),
        };
        assert_eq!(s.latency_quantile_s(0.5), Some(0.05));
        assert_eq!(s.latency_quantile_s(0.99), Some(0.099));
        assert_eq!(LinkStats::default().latency_quantile_s(0.5), None);
    }
}
