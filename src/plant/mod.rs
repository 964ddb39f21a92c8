//! The boundary between the vehicle's software and its body.
//!
//! Mission, perception and control code talk to a [`Plant`]: they read [`Sensors`] and send
//! [`Commands`], and the plant moves on in time. What a plant reports is what a real boat can
//! measure, each message stamped with the time it was measured: the pose fix (motion capture
//! or GPS), the joint encoders, the camera (a frame of pixels, or the tag corners a smart
//! camera finds), the payload switch under the body and the bump sensors. The built-in
//! simulator ([`crate::sim::plant::SimPlant`]) is one implementation; a hardware backend or a
//! plant in another process is another, without touching mission or control.
//!
//! Ground truth (true poses, true targets, every contact) is a separate channel,
//! [`Plant::truth`], that only a simulator offers and that only scoring and reports read: the
//! decision path never sees it.

pub mod faults;

use crate::model::{LegJoints, Pose2, Posture, SimTime, Twist2};
use crate::perception::apriltag::{RegionOfInterest, TagDetection};
use crate::perception::camera::CameraModel;
use image::GrayImage;

/// A measurement and the time it was taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stamped<T> {
    /// When the quantity was measured (plant time).
    pub time: SimTime,
    /// The measurement.
    pub value: T,
}

impl<T> Stamped<T> {
    /// `value` measured at `time`.
    pub fn new(time: SimTime, value: T) -> Self {
        Self { time, value }
    }
}

/// A camera image that the consumer reads whole or in part.
///
/// A real camera's frame holds its pixels already ([`StoredFrame`]); a simulated one may
/// draw them only when asked, and only the window asked for, which is what makes a tracking
/// window cheap in simulation. Either way the pixels are those of one exposure: a window read
/// first and the whole frame read after it show the same pixels where they overlap.
pub trait CameraFrame {
    /// When the exposure was taken.
    fn time(&self) -> SimTime;

    /// The camera that took it.
    fn camera(&self) -> &CameraModel;

    /// The pixels inside `roi`, in an image of the full frame size (black outside it).
    ///
    /// # Errors
    /// [`FrameError`] when the pixels cannot be had.
    fn window(&mut self, roi: &RegionOfInterest) -> Result<&GrayImage, FrameError>;

    /// The whole image.
    ///
    /// # Errors
    /// [`FrameError`] when the pixels cannot be had.
    fn whole(&mut self) -> Result<&GrayImage, FrameError>;
}

/// A frame whose pixels cannot be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("camera frame: {0}")]
pub struct FrameError(pub String);

/// A frame that holds its pixels: what a real camera delivers.
#[derive(Debug, Clone)]
pub struct StoredFrame {
    /// Exposure time.
    pub time: SimTime,
    /// The camera.
    pub camera: CameraModel,
    /// The pixels.
    pub image: GrayImage,
}

impl CameraFrame for StoredFrame {
    fn time(&self) -> SimTime {
        self.time
    }

    fn camera(&self) -> &CameraModel {
        &self.camera
    }

    fn window(&mut self, _roi: &RegionOfInterest) -> Result<&GrayImage, FrameError> {
        Ok(&self.image)
    }

    fn whole(&mut self) -> Result<&GrayImage, FrameError> {
        Ok(&self.image)
    }
}

/// Tag corners found by a camera that detects tags itself (or by the simulator's fast
/// corner model), in AprilTag's pixel convention.
#[derive(Debug, Clone, PartialEq)]
pub struct TagObservation {
    /// Exposure time.
    pub time: SimTime,
    /// The camera.
    pub camera: CameraModel,
    /// The tags found in the exposure.
    pub detections: Vec<TagDetection>,
}

/// What the camera delivered: pixels, or the tags found in them. Both go through the same
/// perception code from the detections on.
pub enum CameraObservation {
    /// A frame of pixels to run the detector on.
    Frame(Box<dyn CameraFrame>),
    /// Detections made by the camera.
    Tags(TagObservation),
}

impl CameraObservation {
    /// When the exposure was taken.
    pub fn time(&self) -> SimTime {
        match self {
            Self::Frame(f) => f.time(),
            Self::Tags(t) => t.time,
        }
    }
}

impl std::fmt::Debug for CameraObservation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Frame(frame) => write!(f, "Frame(at {})", frame.time()),
            Self::Tags(t) => f.debug_tuple("Tags").field(t).finish(),
        }
    }
}

/// Which part of the vehicle a bump sensor is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BodyPart {
    /// The central body.
    Body,
    /// Hull `0..=3` (leg `j + 1`).
    Hull(usize),
}

impl std::fmt::Display for BodyPart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Body => f.write_str("the body"),
            Self::Hull(j) => write!(f, "hull {}", j + 1),
        }
    }
}

/// What the vehicle's sensors reported since the last reading. Each stream is `None` when
/// it delivered nothing new.
#[derive(Debug, Default)]
pub struct Sensors {
    /// When the readings were collected.
    pub time: SimTime,
    /// The pose fix (motion capture or GPS).
    pub pose_fix: Option<Stamped<Pose2>>,
    /// The joint encoders.
    pub joints: Option<Stamped<Posture>>,
    /// A camera exposure.
    pub camera: Option<CameraObservation>,
    /// The payload switch under the body: closed (`true`) while a target is held.
    pub payload_held: Option<Stamped<bool>>,
    /// Bump sensors that closed since the last reading (hard contacts: walls, obstacles).
    pub bumps: Vec<Stamped<BodyPart>>,
}

/// How the thrusters are commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ThrusterCommand {
    /// PWM duty cycles in percent, as the regulators take them (6.1 % .. 8.8 %).
    DutyPct([f64; 4]),
    /// Forces in newtons (positive forward), for plants that map them themselves.
    ThrustN([f64; 4]),
}

/// The commands held by the actuators until the next ones arrive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Commands {
    /// Thruster commands.
    pub thrusters: ThrusterCommand,
    /// Commanded joint rates, rad/s, per leg in HEE, HFE, KFE, AEE order.
    pub joint_rates: [LegJoints; 4],
    /// Open the payload hold: a held target is let go.
    pub release_payload: bool,
}

impl Commands {
    /// All thrusters at zero, all joints still: the safe command.
    pub fn stop() -> Self {
        Self {
            thrusters: ThrusterCommand::ThrustN([0.0; 4]),
            joint_rates: [LegJoints::default(); 4],
            release_payload: false,
        }
    }
}

/// An error from a plant.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// Time may only move forward.
    #[error("cannot advance from {now} back to {requested}")]
    TimeBackwards {
        /// The plant's time.
        now: SimTime,
        /// The requested time.
        requested: SimTime,
    },
    /// The plant stopped answering (a remote plant whose clock or link went silent).
    #[error("the plant stalled at {time}: {what}")]
    Stalled {
        /// The plant's time.
        time: SimTime,
        /// What went silent.
        what: String,
    },
    /// The vehicle's state became non-finite (a diverging simulation).
    #[error("the vehicle state became non-finite at {time}: {what}")]
    NonFinite {
        /// When.
        time: SimTime,
        /// Which quantity.
        what: String,
    },
}

/// What a simulator knows that no sensor reports: for scoring and reports only.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    /// The true planar pose of the body centre.
    pub pose: Pose2,
    /// The true body velocity.
    pub twist: Twist2,
    /// The true joint angles.
    pub posture: Posture,
    /// The forces the thrusters produce, N.
    pub thrust_n: [f64; 4],
    /// Every target, in the scenario's order.
    pub targets: Vec<TargetTruth>,
    /// How many truth events have happened so far (see [`Plant::truth_events_since`]).
    pub events: usize,
}

/// A target's true state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetTruth {
    /// Its pose in the inertial frame.
    pub pose: Pose2,
    /// It is held by the vehicle.
    pub carried: bool,
    /// It was released inside the shore zone.
    pub delivered: bool,
}

/// What a contact was with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactWith {
    /// A pool wall.
    Wall,
    /// Obstacle `i`.
    Obstacle(usize),
    /// Floating target `i`.
    Target(usize),
}

/// A contact that began, from the simulator's truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactTruth {
    /// When it began.
    pub time: SimTime,
    /// The vehicle's part.
    pub part: BodyPart,
    /// What it touched.
    pub with: ContactWith,
}

/// A capture judged by the simulator: where the nearest free target was when the lowered
/// body started lifting, and whether it was taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaptureTruth {
    /// When it was judged.
    pub time: SimTime,
    /// The nearest free target, if there was one.
    pub target: Option<usize>,
    /// Its distance from the body centre, m (infinite without a target).
    pub miss_m: f64,
    /// The capture radius it was judged against, m.
    pub radius_m: f64,
    /// It was taken.
    pub held: bool,
}

/// Something the simulator's truth records, in order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TruthEvent {
    /// A contact began.
    Contact(ContactTruth),
    /// A capture was judged.
    Capture(CaptureTruth),
}

/// A vehicle body: simulated or real.
pub trait Plant {
    /// The plant's current time.
    fn time(&self) -> SimTime;

    /// Collects what the sensors reported since the last call.
    fn sense(&mut self) -> Sensors;

    /// Sets the commands; they are held until the next call.
    fn actuate(&mut self, commands: &Commands);

    /// Moves on to time `t` (a simulator integrates; hardware waits).
    ///
    /// # Errors
    /// [`PlantError`] when `t` is in the past or the plant fails.
    fn advance_to(&mut self, t: SimTime) -> Result<(), PlantError>;

    /// Starts or stops the camera stream (a plant whose camera always streams ignores it).
    fn stream_camera(&mut self, _on: bool) {}

    /// Hears an event of the mission (a step started or ended, a failsafe, the end): a remote
    /// plant publishes them as the mission's state; a simulator ignores them.
    fn note_event(&mut self, _event: &crate::telemetry::Event) {}

    /// The simulator's ground truth now; `None` for a real vehicle. For scoring and reports
    /// only.
    fn truth(&self) -> Option<Truth> {
        None
    }

    /// The truth events after the first `seen` (contacts begun, captures judged; empty for a
    /// real vehicle).
    fn truth_events_since(&self, _seen: usize) -> Vec<TruthEvent> {
        Vec::new()
    }
}
