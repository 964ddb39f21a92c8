//! Sensor faults injected between a plant and the engine, for testing the failsafes and for
//! campaigns that sweep them: [`FaultyPlant`] wraps any [`Plant`] and, during each fault's
//! window, drops a stream's messages, freezes it (repeats the last message from before the
//! window, stamp and all, as a hung driver does), delays it (holds each message back by a
//! fixed time, stamps unchanged) or adds a burst of Gaussian noise.
//!
//! Streams: the pose fix, the joint encoders, the camera (tag corners, or the pixels of a
//! frame) and the payload switch. Faults are given in a mission's `faults:` list; their noise
//! is seeded from the run seed.

use crate::config::{check_range, RangeError, Validate};
use crate::model::{LegJoints, Pose2, Posture, SimTime};
use crate::plant::{
    CameraFrame, CameraObservation, Commands, Plant, PlantError, Sensors, Stamped, StoredFrame,
    Truth, TruthEvent,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// A sensor stream of a plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stream {
    /// The pose fix.
    PoseFix,
    /// The joint encoders.
    Joints,
    /// The camera.
    Camera,
    /// The payload switch.
    Payload,
}

impl Stream {
    /// Every stream.
    pub const ALL: [Self; 4] = [Self::PoseFix, Self::Joints, Self::Camera, Self::Payload];

    /// The stream's name, as in YAML.
    pub fn name(self) -> &'static str {
        match self {
            Self::PoseFix => "pose_fix",
            Self::Joints => "joints",
            Self::Camera => "camera",
            Self::Payload => "payload",
        }
    }

    /// Index into per-stream arrays.
    pub fn index(self) -> usize {
        self as usize
    }
}

impl std::fmt::Display for Stream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a fault does to its stream.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum FaultKind {
    /// No messages.
    Drop,
    /// The last message from before the window, repeated.
    Freeze,
    /// Each message held back this long, s.
    Delay(f64),
    /// Gaussian noise of this standard deviation, in the stream's unit: m on the pose fix's
    /// position (and the same number in radians on its heading), radians on each joint,
    /// pixels on each tag corner, grey levels on each pixel of a frame.
    Noise(f64),
}

/// One fault: a stream, a window and what happens in it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// The stream.
    pub stream: Stream,
    /// Start of the window, s of mission time.
    pub start_s: f64,
    /// Length of the window, s.
    pub duration_s: f64,
    /// What happens (`drop`, `freeze`, `{delay: s}` or `{noise: sigma}`).
    #[serde(with = "serde_yaml::with::singleton_map")]
    pub fault: FaultKind,
}

impl FaultSpec {
    /// Whether `t` lies in the window.
    pub fn active(&self, t: SimTime) -> bool {
        let s = t.as_secs_f64();
        s >= self.start_s && s < self.start_s + self.duration_s
    }
}

impl Validate for FaultSpec {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("start_s", self.start_s, 0.0, 86_400.0)?;
        check_range("duration_s", self.duration_s, 0.0, 86_400.0)?;
        match self.fault {
            FaultKind::Delay(d) => check_range("fault.delay", d, 0.0, 60.0),
            FaultKind::Noise(s) => {
                if self.stream == Stream::Payload {
                    return Err(RangeError::new(
                        "fault",
                        "noise on payload",
                        "drop, freeze or delay (the payload switch is a single bit)",
                    ));
                }
                check_range("fault.noise", s, 0.0, 1000.0)
            }
            FaultKind::Drop | FaultKind::Freeze => Ok(()),
        }
    }
}

/// A message of one stream held by the wrapper.
enum Held {
    Pose(Stamped<Pose2>),
    Joints(Stamped<Posture>),
    Camera(CameraObservation),
    Payload(Stamped<bool>),
}

/// Per-stream state of the wrapper.
#[derive(Default)]
struct StreamState {
    /// The last message delivered (what a freeze repeats); camera frames in `last_frame`.
    last: Option<Held>,
    /// The last camera frame delivered, its pixels read (kept only for a camera freeze).
    last_frame: Option<StoredFrame>,
    /// Messages held back by a delay, with their release times, oldest first.
    queue: VecDeque<(SimTime, Held)>,
}

impl StreamState {
    /// Keeps a copy of `message` as the stream's last one (for a later freeze); a camera
    /// frame is read whole for that only when `keep_frames`.
    fn remember(&mut self, message: Option<Held>, keep_frames: bool) -> Option<Held> {
        match message? {
            Held::Camera(CameraObservation::Frame(mut f)) => {
                if !keep_frames {
                    return Some(Held::Camera(CameraObservation::Frame(f)));
                }
                let Some(frame) = stored(f.as_mut()) else {
                    return Some(Held::Camera(CameraObservation::Frame(f)));
                };
                self.last = None;
                self.last_frame = Some(frame.clone());
                Some(Held::Camera(CameraObservation::Frame(Box::new(frame))))
            }
            other => {
                self.last = self.repeat_of(&other);
                self.last_frame = None;
                Some(other)
            }
        }
    }

    /// The last message again, unchanged (a frozen driver).
    fn repeat(&self) -> Option<Held> {
        match (&self.last, &self.last_frame) {
            (Some(m), _) => self.repeat_of(m),
            (None, Some(f)) => Some(Held::Camera(CameraObservation::Frame(Box::new(f.clone())))),
            (None, None) => None,
        }
    }

    fn repeat_of(&self, m: &Held) -> Option<Held> {
        Some(match m {
            Held::Pose(p) => Held::Pose(*p),
            Held::Joints(j) => Held::Joints(*j),
            Held::Payload(b) => Held::Payload(*b),
            Held::Camera(CameraObservation::Tags(t)) => {
                Held::Camera(CameraObservation::Tags(t.clone()))
            }
            Held::Camera(CameraObservation::Frame(_)) => return None,
        })
    }
}

/// A plant whose sensor streams suffer the given faults (module docs).
pub struct FaultyPlant<P> {
    inner: P,
    faults: Vec<FaultSpec>,
    /// Each stream's standing latency, ns: its messages are always held back this long (a
    /// sensor's own delay; a `delay` fault adds to it in its window).
    latency_ns: [u64; 4],
    streams: [StreamState; 4],
    rng: ChaCha8Rng,
}

impl<P: Plant> FaultyPlant<P> {
    /// `inner` with `faults`, the noise seeded by `seed`.
    pub fn new(inner: P, faults: Vec<FaultSpec>, seed: u64) -> Self {
        Self {
            inner,
            faults,
            latency_ns: [0; 4],
            streams: Default::default(),
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// This wrapper with `stream`'s messages always held back `latency_s` (stamps unchanged),
    /// as a sensor's pipeline delays them: a camera's readout and detection, a motion-capture
    /// system's processing. A `delay` fault adds its delay in its window; the other faults act
    /// on what arrives. Negative or non-finite values mean none.
    pub fn with_latency(mut self, stream: Stream, latency_s: f64) -> Self {
        let s = if latency_s.is_finite() {
            latency_s.max(0.0)
        } else {
            0.0
        };
        self.latency_ns[stream.index()] = SimTime::from_secs_f64(s).0;
        self
    }

    /// The wrapped plant.
    pub fn inner(&self) -> &P {
        &self.inner
    }

    /// The wrapped plant, mutably.
    pub fn inner_mut(&mut self) -> &mut P {
        &mut self.inner
    }

    /// The fault acting on `stream` at `t`, if any (the first listed wins).
    fn fault_on(&self, stream: Stream, t: SimTime) -> Option<FaultKind> {
        self.faults
            .iter()
            .find(|f| f.stream == stream && f.active(t))
            .map(|f| f.fault)
    }

    /// One stream's message (or none) after its faults at `now`. Delayed messages are
    /// released in order; of several due at once the newest is delivered.
    fn filter(&mut self, stream: Stream, message: Option<Held>, now: SimTime) -> Option<Held> {
        let fault = self.fault_on(stream, now);
        let keep_frames = stream == Stream::Camera
            && self
                .faults
                .iter()
                .any(|f| f.stream == stream && f.fault == FaultKind::Freeze);
        let latency_ns = self.latency_ns[stream.index()];
        let state = &mut self.streams[stream.index()];
        if let Some(m) = message {
            let delay_ns = match fault {
                Some(FaultKind::Delay(d)) => latency_ns + SimTime::from_secs_f64(d).0,
                _ => latency_ns,
            };
            state.queue.push_back((SimTime(now.0 + delay_ns), m));
        }
        let mut due = None;
        while state
            .queue
            .front()
            .is_some_and(|(release, _)| *release <= now)
        {
            due = state.queue.pop_front().map(|(_, m)| m);
        }
        match fault {
            Some(FaultKind::Drop) => None,
            Some(FaultKind::Freeze) => state.repeat(),
            Some(FaultKind::Noise(sigma)) => {
                let noisy = due.map(|m| add_noise(m, sigma, &mut self.rng));
                state.remember(noisy, keep_frames)
            }
            Some(FaultKind::Delay(_)) | None => state.remember(due, keep_frames),
        }
    }
}

/// The frame's pixels, read whole.
fn stored(frame: &mut dyn CameraFrame) -> Option<StoredFrame> {
    let time = frame.time();
    let camera = frame.camera().clone();
    let image = frame.whole().ok()?.clone();
    Some(StoredFrame {
        time,
        camera,
        image,
    })
}

fn add_noise(m: Held, sigma: f64, rng: &mut ChaCha8Rng) -> Held {
    let Ok(n) = Normal::new(0.0, sigma.max(1e-12)) else {
        return m;
    };
    let mut draw = || n.sample(rng);
    match m {
        Held::Pose(mut p) => {
            p.value.x_m += draw();
            p.value.y_m += draw();
            p.value.yaw_rad = crate::model::wrap_angle(p.value.yaw_rad + draw());
            Held::Pose(p)
        }
        Held::Joints(mut j) => {
            for leg in &mut j.value.legs {
                *leg = LegJoints::new(
                    leg.hee_rad + draw(),
                    leg.hfe_rad + draw(),
                    leg.kfe_rad + draw(),
                    leg.aee_rad + draw(),
                );
            }
            Held::Joints(j)
        }
        Held::Camera(CameraObservation::Tags(mut t)) => {
            for d in &mut t.detections {
                for c in &mut d.corners_px {
                    c.x += draw();
                    c.y += draw();
                }
                if let Some(h) = crate::perception::pose::homography_from_corners(&d.corners_px) {
                    d.homography = h;
                }
                d.center_px = nalgebra::Point2::from(
                    d.corners_px
                        .iter()
                        .fold(nalgebra::Vector2::zeros(), |s, p| s + p.coords)
                        / 4.0,
                );
            }
            Held::Camera(CameraObservation::Tags(t))
        }
        Held::Camera(CameraObservation::Frame(mut f)) => match stored(f.as_mut()) {
            Some(mut s) => {
                for p in s.image.pixels_mut() {
                    p.0[0] = (f64::from(p.0[0]) + draw()).round().clamp(0.0, 255.0) as u8;
                }
                Held::Camera(CameraObservation::Frame(Box::new(s)))
            }
            None => Held::Camera(CameraObservation::Frame(f)),
        },
        Held::Payload(b) => Held::Payload(b),
    }
}

impl<P: Plant> Plant for FaultyPlant<P> {
    fn time(&self) -> SimTime {
        self.inner.time()
    }

    fn sense(&mut self) -> Sensors {
        let s = self.inner.sense();
        let now = s.time;
        if self.faults.is_empty() && self.latency_ns.iter().all(|l| *l == 0) {
            return s;
        }
        let pose_fix = match self.filter(Stream::PoseFix, s.pose_fix.map(Held::Pose), now) {
            Some(Held::Pose(p)) => Some(p),
            _ => None,
        };
        let joints = match self.filter(Stream::Joints, s.joints.map(Held::Joints), now) {
            Some(Held::Joints(j)) => Some(j),
            _ => None,
        };
        let camera = match self.filter(Stream::Camera, s.camera.map(Held::Camera), now) {
            Some(Held::Camera(c)) => Some(c),
            _ => None,
        };
        let payload_held =
            match self.filter(Stream::Payload, s.payload_held.map(Held::Payload), now) {
                Some(Held::Payload(b)) => Some(b),
                _ => None,
            };
        Sensors {
            time: now,
            pose_fix,
            joints,
            camera,
            payload_held,
            bumps: s.bumps,
        }
    }

    fn actuate(&mut self, commands: &Commands) {
        self.inner.actuate(commands);
    }

    fn advance_to(&mut self, t: SimTime) -> Result<(), PlantError> {
        self.inner.advance_to(t)
    }

    fn stream_camera(&mut self, on: bool) {
        self.inner.stream_camera(on);
    }

    fn note_event(&mut self, event: &crate::telemetry::Event) {
        self.inner.note_event(event);
    }

    fn truth(&self) -> Option<Truth> {
        self.inner.truth()
    }

    fn truth_events_since(&self, seen: usize) -> Vec<TruthEvent> {
        self.inner.truth_events_since(seen)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plant that reports every stream at every reading, each message stamped now, the
    /// pose fix's x holding the time in seconds.
    struct Clockwork {
        time: SimTime,
    }

    impl Plant for Clockwork {
        fn time(&self) -> SimTime {
            self.time
        }

        fn sense(&mut self) -> Sensors {
            let t = self.time;
            Sensors {
                time: t,
                pose_fix: Some(Stamped::new(t, Pose2::new(t.as_secs_f64(), 0.0, 0.0))),
                joints: Some(Stamped::new(t, Posture::fully_actuated())),
                camera: None,
                payload_held: Some(Stamped::new(t, false)),
                bumps: Vec::new(),
            }
        }

        fn actuate(&mut self, _: &Commands) {}

        fn advance_to(&mut self, t: SimTime) -> Result<(), PlantError> {
            self.time = t;
            Ok(())
        }
    }

    fn fault(stream: Stream, fault: FaultKind) -> FaultSpec {
        FaultSpec {
            stream,
            start_s: 1.0,
            duration_s: 1.0,
            fault,
        }
    }

    /// The pose fixes read every 0.1 s for 3 s: `(reading time, fix stamp)` in seconds.
    fn pose_stream(faults: Vec<FaultSpec>) -> Vec<(f64, Option<f64>)> {
        let mut p = FaultyPlant::new(
            Clockwork {
                time: SimTime::ZERO,
            },
            faults,
            1,
        );
        (0..=30)
            .map(|k| {
                let t = SimTime::from_secs_f64(f64::from(k) * 0.1);
                p.advance_to(t).unwrap();
                let s = p.sense();
                (t.as_secs_f64(), s.pose_fix.map(|f| f.time.as_secs_f64()))
            })
            .collect()
    }

    fn in_window(t: f64) -> bool {
        (1.0..2.0).contains(&t) && (t - 2.0).abs() > 1e-9
    }

    #[test]
    fn without_faults_every_message_passes_unchanged() {
        for (t, stamp) in pose_stream(Vec::new()) {
            assert_eq!(stamp, Some(t));
        }
    }

    #[test]
    fn a_drop_removes_the_messages_of_its_window_only() {
        for (t, stamp) in pose_stream(vec![fault(Stream::PoseFix, FaultKind::Drop)]) {
            if in_window(t) {
                assert_eq!(stamp, None, "at {t}");
            } else {
                assert_eq!(stamp, Some(t), "at {t}");
            }
        }
    }

    #[test]
    fn a_freeze_repeats_the_last_message_from_before_its_window() {
        for (t, stamp) in pose_stream(vec![fault(Stream::PoseFix, FaultKind::Freeze)]) {
            if in_window(t) {
                let before = stamp.expect("a frozen stream still delivers");
                assert!((before - 0.9).abs() < 1e-9, "at {t}: {before}");
            } else {
                assert_eq!(stamp, Some(t), "at {t}");
            }
        }
    }

    #[test]
    fn a_delay_holds_messages_back_with_their_stamps_and_then_catches_up() {
        let stream = pose_stream(vec![fault(Stream::PoseFix, FaultKind::Delay(0.35))]);
        for (t, stamp) in stream {
            if !(1.0 - 1e-9..=2.0 + 0.35 + 1e-9).contains(&t) {
                assert_eq!(stamp, Some(t), "at {t}");
            } else {
                // Messages measured in the window arrive 0.35 s late, in order, on the next
                // reading after their release (so 0.4 s old), and fresh ones queue behind
                // them until the link has caught up.
                match stamp {
                    None => {}
                    Some(s) => assert!(
                        (t - s - 0.4).abs() < 1e-9 || (t >= 2.0 && s == t),
                        "at {t}: {s}"
                    ),
                }
            }
        }
    }

    /// A standing latency of 0.2 s delays every fix by it (read every 0.1 s: 0.2 s old); a
    /// 0.1 s delay fault adds to it in its window (0.3 s old).
    #[test]
    fn a_delay_fault_adds_to_a_standing_latency() {
        let mut p = FaultyPlant::new(
            Clockwork {
                time: SimTime::ZERO,
            },
            vec![fault(Stream::PoseFix, FaultKind::Delay(0.1))],
            1,
        )
        .with_latency(Stream::PoseFix, 0.2);
        let mut ages = Vec::new();
        for k in 0..=30 {
            let t = SimTime::from_secs_f64(f64::from(k) * 0.1);
            p.advance_to(t).unwrap();
            if let Some(f) = p.sense().pose_fix {
                ages.push((f.time.as_secs_f64(), t.as_secs_f64() - f.time.as_secs_f64()));
            }
        }
        for (stamp, age) in &ages {
            let expect = if in_window(*stamp) { 0.3 } else { 0.2 };
            // A fix measured outside the window right after it waits behind the window's.
            let queued = *stamp >= 2.0 - 1e-9 && *stamp < 2.2;
            assert!(
                (age - expect).abs() < 1e-9 || (queued && *age < 0.3 + 1e-9),
                "stamp {stamp}: age {age}"
            );
        }
        assert!(ages
            .iter()
            .any(|(s, a)| in_window(*s) && (a - 0.3).abs() < 1e-9));
    }

    #[test]
    fn a_noise_burst_has_the_given_standard_deviation() {
        let sigma = 0.05;
        let mut p = FaultyPlant::new(
            Clockwork {
                time: SimTime::ZERO,
            },
            vec![FaultSpec {
                stream: Stream::PoseFix,
                start_s: 0.0,
                duration_s: 1e4,
                fault: FaultKind::Noise(sigma),
            }],
            7,
        );
        let n = 4000;
        let errors: Vec<f64> = (1..=n)
            .map(|k| {
                let t = SimTime::from_secs_f64(f64::from(k) * 0.01);
                p.advance_to(t).unwrap();
                let fix = p.sense().pose_fix.unwrap();
                fix.value.y_m
            })
            .collect();
        let mean = errors.iter().sum::<f64>() / f64::from(n);
        let sd = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / f64::from(n - 1)).sqrt();
        // The sample standard deviation of 4000 normals is within 3 % of sigma at ~4 sigma.
        assert!((sd / sigma - 1.0).abs() < 0.045, "sd {sd}");
        assert!(
            mean.abs() < 4.0 * sigma / f64::from(n).sqrt(),
            "mean {mean}"
        );
    }

    #[test]
    fn faults_on_one_stream_leave_the_others_alone() {
        let mut p = FaultyPlant::new(
            Clockwork {
                time: SimTime::ZERO,
            },
            vec![fault(Stream::Joints, FaultKind::Drop)],
            1,
        );
        p.advance_to(SimTime::from_secs_f64(1.5)).unwrap();
        let s = p.sense();
        assert!(s.joints.is_none());
        assert!(s.pose_fix.is_some());
        assert!(s.payload_held.is_some());
    }

    #[test]
    fn noise_on_the_payload_switch_is_rejected() {
        let f = fault(Stream::Payload, FaultKind::Noise(0.1));
        assert!(f.validate().is_err());
        assert!(fault(Stream::Payload, FaultKind::Drop).validate().is_ok());
    }
}
