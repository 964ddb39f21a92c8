//! Failsafes on the sensor streams, as an autopilot keeps them: every stream the running
//! step relies on has a timeout on the age of its latest message (its stamp, so a frozen
//! driver that repeats an old message counts as stale, and so does a delayed one). A stale
//! stream puts the vehicle in its safe state (thrusters at zero, joints held) and suspends the
//! step; if the stream is back within `recover_within_s` the step goes on, else the step fails
//! with a named `failsafe` failure and its `on_failure` decides (retry, goto or abort).
//!
//! The pose fix and the joint encoders are relied on by every step; the camera by the steps
//! that servo on it, once it streams; the payload switch by the steps that read it.

use crate::config::{check_range, RangeError, Validate};
use crate::model::SimTime;
use crate::plant::faults::Stream;
use serde::{Deserialize, Serialize};

/// The failsafe settings of a mission.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FailsafeSpec {
    /// Longest age of the latest pose fix, s.
    pub pose_fix_timeout_s: f64,
    /// Longest age of the latest joint encoder reading, s.
    pub joints_timeout_s: f64,
    /// Longest age of the latest camera exposure while the camera streams, s.
    pub camera_timeout_s: f64,
    /// Longest age of the latest payload switch reading, s.
    pub payload_timeout_s: f64,
    /// How long a step waits in the safe state for its streams to come back before it
    /// fails, s.
    pub recover_within_s: f64,
}

impl Default for FailsafeSpec {
    fn default() -> Self {
        Self {
            pose_fix_timeout_s: 1.0,
            joints_timeout_s: 0.5,
            camera_timeout_s: 1.0,
            payload_timeout_s: 0.5,
            recover_within_s: 5.0,
        }
    }
}

impl FailsafeSpec {
    /// The timeout of `stream`, s.
    pub fn timeout_s(&self, stream: Stream) -> f64 {
        match stream {
            Stream::PoseFix => self.pose_fix_timeout_s,
            Stream::Joints => self.joints_timeout_s,
            Stream::Camera => self.camera_timeout_s,
            Stream::Payload => self.payload_timeout_s,
        }
    }
}

impl Validate for FailsafeSpec {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("pose_fix_timeout_s", self.pose_fix_timeout_s, 0.01, 3600.0)?;
        check_range("joints_timeout_s", self.joints_timeout_s, 0.01, 3600.0)?;
        check_range("camera_timeout_s", self.camera_timeout_s, 0.01, 3600.0)?;
        check_range("payload_timeout_s", self.payload_timeout_s, 0.01, 3600.0)?;
        check_range("recover_within_s", self.recover_within_s, 0.0, 3600.0)
    }
}

/// What the failsafes say this tick.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Every needed stream is fresh.
    Clear,
    /// The failsafe just tripped on `stream` (its latest message `age_s` old).
    Entered {
        /// The stale stream.
        stream: Stream,
        /// Its age, s.
        age_s: f64,
    },
    /// In the safe state, waiting for the streams.
    Holding,
    /// The streams came back after `after_s` in the safe state.
    Cleared {
        /// Time in the safe state, s.
        after_s: f64,
    },
    /// The streams did not come back in time: the step fails.
    Failed(FailsafeFailure),
}

/// A stream that stayed stale past the recovery time.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "failsafe: the {stream} stream was stale ({age_s:.2} s old, timeout {timeout_s} s) and did \
     not recover within {recover_within_s} s"
)]
pub struct FailsafeFailure {
    /// The stale stream.
    pub stream: Stream,
    /// The age of its latest message, s.
    pub age_s: f64,
    /// Its timeout, s.
    pub timeout_s: f64,
    /// How long the step waited, s.
    pub recover_within_s: f64,
}

/// The stream monitors of a run (module docs).
#[derive(Debug, Clone)]
pub struct Failsafes {
    spec: FailsafeSpec,
    /// Stamp of each stream's latest message, or when watching it began.
    latest: [Option<SimTime>; 4],
    /// The safe state: since when, and on which stream it tripped.
    tripped: Option<(SimTime, Stream)>,
}

impl Failsafes {
    /// Monitors with `spec`; the pose fix and joints are watched from time zero.
    pub fn new(spec: FailsafeSpec) -> Self {
        Self {
            spec,
            latest: [
                Some(SimTime::ZERO),
                Some(SimTime::ZERO),
                None,
                Some(SimTime::ZERO),
            ],
            tripped: None,
        }
    }

    /// A message of `stream` measured at `stamp` arrived.
    pub fn heard(&mut self, stream: Stream, stamp: SimTime) {
        let slot = &mut self.latest[stream.index()];
        if slot.is_none_or(|t| stamp > t) {
            *slot = Some(stamp);
        }
    }

    /// Starts watching `stream` at `now` (the camera, when it starts streaming).
    pub fn watch_from(&mut self, stream: Stream, now: SimTime) {
        self.latest[stream.index()].get_or_insert(now);
    }

    /// Whether the vehicle is in its safe state.
    pub fn holding(&self) -> bool {
        self.tripped.is_some()
    }

    /// A new step starts at `now`: it gets its own time to recover.
    pub fn step_started(&mut self, now: SimTime) {
        if let Some((since, _)) = &mut self.tripped {
            *since = now;
        }
    }

    /// The stalest needed stream past its timeout, with its age.
    fn stale(&self, now: SimTime, needed: &[Stream]) -> Option<(Stream, f64)> {
        needed
            .iter()
            .filter_map(|&s| {
                let latest = self.latest[s.index()]?;
                let age_s = now.0.saturating_sub(latest.0) as f64 / 1e9;
                (age_s > self.spec.timeout_s(s)).then_some((s, age_s))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The verdict at `now` for a step relying on `needed`.
    pub fn check(&mut self, now: SimTime, needed: &[Stream]) -> Verdict {
        let stale = self.stale(now, needed);
        match (self.tripped, stale) {
            (None, None) => Verdict::Clear,
            (None, Some((stream, age_s))) => {
                self.tripped = Some((now, stream));
                Verdict::Entered { stream, age_s }
            }
            (Some((since, _)), None) => {
                self.tripped = None;
                Verdict::Cleared {
                    after_s: (now.0 - since.0) as f64 / 1e9,
                }
            }
            (Some((since, _)), Some((stream, age_s))) => {
                let waited_s = (now.0 - since.0) as f64 / 1e9;
                if waited_s >= self.spec.recover_within_s {
                    Verdict::Failed(FailsafeFailure {
                        stream,
                        age_s,
                        timeout_s: self.spec.timeout_s(stream),
                        recover_within_s: self.spec.recover_within_s,
                    })
                } else {
                    Verdict::Holding
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(s: f64) -> SimTime {
        SimTime::from_secs_f64(s)
    }

    #[test]
    fn a_fresh_stream_is_clear_and_a_silent_one_trips_after_its_timeout() {
        let mut f = Failsafes::new(FailsafeSpec::default());
        let needed = [Stream::PoseFix];
        for k in 1..=50 {
            let t = at(0.02 * f64::from(k));
            f.heard(Stream::PoseFix, t);
            assert_eq!(f.check(t, &needed), Verdict::Clear);
        }
        // Silent from 1.0 s: still within the 1 s timeout at 2.0 s, past it at 2.02 s.
        assert_eq!(f.check(at(2.0), &needed), Verdict::Clear);
        match f.check(at(2.02), &needed) {
            Verdict::Entered { stream, age_s } => {
                assert_eq!(stream, Stream::PoseFix);
                assert!((age_s - 1.02).abs() < 1e-9, "{age_s}");
            }
            v => panic!("{v:?}"),
        }
        assert!(f.holding());
        assert_eq!(f.check(at(3.0), &needed), Verdict::Holding);
        f.heard(Stream::PoseFix, at(3.5));
        assert_eq!(
            f.check(at(3.5), &needed),
            Verdict::Cleared { after_s: 1.48 }
        );
    }

    #[test]
    fn an_old_stamp_repeated_is_stale_and_the_step_fails_after_the_recovery_time() {
        let mut f = Failsafes::new(FailsafeSpec {
            recover_within_s: 2.0,
            ..FailsafeSpec::default()
        });
        let needed = [Stream::Joints];
        f.heard(Stream::Joints, at(1.0));
        // A frozen driver repeats the 1.0 s message: the age keeps growing.
        for k in 0..5 {
            f.heard(Stream::Joints, at(1.0));
            assert_eq!(
                f.check(at(1.0 + 0.1 * f64::from(k)), &needed),
                Verdict::Clear
            );
        }
        assert!(matches!(f.check(at(1.6), &needed), Verdict::Entered { .. }));
        assert_eq!(f.check(at(3.5), &needed), Verdict::Holding);
        match f.check(at(3.6), &needed) {
            Verdict::Failed(f) => {
                assert_eq!(f.stream, Stream::Joints);
                assert!(f.to_string().contains("the joints stream"), "{f}");
            }
            v => panic!("{v:?}"),
        }
    }

    #[test]
    fn the_camera_is_watched_only_once_it_streams_and_only_when_needed() {
        let mut f = Failsafes::new(FailsafeSpec::default());
        assert_eq!(f.check(at(10.0), &[Stream::Camera]), Verdict::Clear);
        f.watch_from(Stream::Camera, at(10.0));
        assert_eq!(f.check(at(10.9), &[Stream::Camera]), Verdict::Clear);
        assert!(matches!(
            f.check(at(11.1), &[Stream::Camera]),
            Verdict::Entered { .. }
        ));
        // A step that does not need the camera is not held by it.
        let mut g = Failsafes::new(FailsafeSpec::default());
        g.watch_from(Stream::Camera, at(0.0));
        g.heard(Stream::PoseFix, at(5.0));
        assert_eq!(g.check(at(5.0), &[Stream::PoseFix]), Verdict::Clear);
    }
}
