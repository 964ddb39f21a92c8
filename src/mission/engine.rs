//! The engine's state that the steps read and act on: the estimates (pose filter, joint
//! encoders, payload switch, the camera pipeline), what the movement and joint controllers
//! are asked to do, the requests to the plant, and the run's event log.
//!
//! Everything here comes from the plant's sensors or from the mission; nothing from a
//! simulator's truth.

use crate::control::pose_history::PoseHistory;
use crate::control::velocity::PoseFilter;
use crate::mission::motion::Motion;
use crate::mission::spec::MissionSpec;
use crate::model::{Pose2, Posture, SimTime, VehicleParams};
use crate::perception::estimator::TargetEstimate;
use crate::perception::pipeline::{FilterFrame, Pipeline, TrackedTag, VisionStats};
use crate::plant::Stamped;
use crate::telemetry::{Event, EventKind};
use std::str::FromStr;

/// How far back the engine keeps its pose estimates, s: past any camera latency the
/// simulator models (0.5 s at most) with room for a delay fault; an older frame is placed with
/// the oldest estimate kept.
pub const POSE_HISTORY_S: f64 = 2.0;

/// The engine's state (module docs).
pub struct Engine<'a> {
    /// The mission.
    pub spec: &'a MissionSpec,
    /// The vehicle.
    pub vehicle: &'a VehicleParams,
    /// The pose filter over the pose fixes.
    pub filter: PoseFilter,
    /// The filter's estimates of the last [`POSE_HISTORY_S`], one per tick.
    pub pose_history: PoseHistory,
    /// The stamp of the latest pose fix the filter took.
    pub last_fix_time: Option<SimTime>,
    /// The mission's start pose: the estimate until the first fix arrives.
    pub start_pose: Pose2,
    /// The mission's start posture.
    pub start_posture: Posture,
    /// The latest joint encoder reading.
    pub encoders: Posture,
    /// The latest payload switch reading (closed: a target is held).
    pub payload_held: bool,
    /// The camera pipeline and the index of the target it tracks.
    pub vision: Option<(usize, Pipeline)>,
    /// What the movement controller is asked to do.
    pub motion: Motion,
    /// Where the joints should go.
    pub joint_target: Posture,
    /// The camera should stream.
    pub stream_camera: bool,
    /// Let go of the payload with this tick's commands.
    pub release_payload: bool,
    /// Step transitions and notable events.
    pub events: Vec<Event>,
    /// Leg-end tracking errors `(time_s, step, error_m)` of `leg_track` steps.
    pub leg_errors: Vec<(f64, String, f64)>,
    /// This tick's leg end and its reference, while a `leg_track` step tracks one (taken
    /// into the tick's telemetry row).
    pub leg_end: Option<LegEndSample>,
}

/// A tracked leg end and where it should be, in that leg's base frame (`{B_i}` of the leg
/// kinematics), m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegEndSample {
    /// Where the leg end is, from the joint encoders.
    pub measured_m: [f64; 3],
    /// Where the step wants it.
    pub reference_m: [f64; 3],
}

impl<'a> Engine<'a> {
    /// The engine at the start of `spec`.
    pub fn new(
        spec: &'a MissionSpec,
        vehicle: &'a VehicleParams,
        start_pose: Pose2,
        start_posture: Posture,
    ) -> Self {
        Self {
            spec,
            vehicle,
            filter: PoseFilter::for_fix_rate(spec.localization.rate_hz),
            pose_history: PoseHistory::new(POSE_HISTORY_S),
            last_fix_time: None,
            start_pose,
            start_posture,
            encoders: start_posture,
            payload_held: false,
            vision: None,
            motion: Motion::Hold(start_pose),
            joint_target: start_posture,
            stream_camera: false,
            release_payload: false,
            events: Vec::new(),
            leg_errors: Vec::new(),
            leg_end: None,
        }
    }

    /// The estimated pose: the filter's, or the start pose before the first fix.
    pub fn pose(&self) -> Pose2 {
        self.filter.pose().unwrap_or(self.start_pose)
    }

    /// Advances the pose filter by one tick of `dt_s` at `now`, correcting it with `fix` if
    /// that is newer than every fix taken before (a repeated message, as from a frozen link,
    /// carries nothing new), through the fix's age; records the estimate in the pose history
    /// and returns it.
    pub fn fuse_pose_fix(
        &mut self,
        fix: Option<&Stamped<Pose2>>,
        now: SimTime,
        dt_s: f64,
    ) -> Pose2 {
        let fresh = fix.filter(|f| self.last_fix_time.is_none_or(|t| f.time > t));
        if let Some(f) = fresh {
            self.last_fix_time = Some(f.time);
        }
        let age_s = fresh.map_or(0.0, |f| now.0.saturating_sub(f.time.0) as f64 / 1e9);
        self.filter
            .update_aged(fresh.map(|f| &f.value), age_s, dt_s);
        let pose = self.pose();
        self.pose_history.push(now, pose);
        pose
    }

    /// Records an event.
    pub fn event(&mut self, t: SimTime, kind: EventKind, step: Option<&str>, detail: String) {
        self.events.push(Event {
            time_s: t.as_secs_f64(),
            kind,
            step: step.map(str::to_string),
            detail,
        });
    }

    /// Makes sure the camera pipeline tracks target `index` (its first tag) and the camera
    /// streams.
    ///
    /// # Errors
    /// A message when the target has no usable tag or the pipeline cannot be built.
    pub fn ensure_vision(&mut self, index: usize) -> Result<(), String> {
        if self.vision.as_ref().is_some_and(|(i, _)| *i == index) {
            return Ok(());
        }
        let target = self
            .spec
            .world
            .targets
            .get(index)
            .ok_or_else(|| format!("no target {index}"))?;
        let tag = target
            .tags
            .first()
            .ok_or_else(|| format!("target `{}` has no tag to track", target.name))?;
        let family = crate::perception::apriltag::TagFamily::from_str(&tag.family)
            .map_err(|e| e.to_string())?;
        let pipeline = Pipeline::new(
            &self.spec.perception,
            self.spec.camera.mount(),
            TrackedTag {
                family,
                id: tag.id,
                size_m: tag.size_m,
            },
            FilterFrame::Inertial,
        )
        .map_err(|e| e.to_string())?;
        self.vision = Some((index, pipeline));
        self.stream_camera = true;
        Ok(())
    }

    /// The camera estimate of the tracked target (its inertial pose), when it is tracked.
    pub fn tracked(&self, now: SimTime) -> Option<TargetEstimate> {
        self.vision.as_ref().and_then(|(_, v)| v.tracked(now))
    }

    /// The camera pipeline's counts (zero without one).
    pub fn vision_stats(&self) -> VisionStats {
        self.vision
            .as_ref()
            .map(|(_, v)| v.stats())
            .unwrap_or_default()
    }

    /// Every joint's encoder within `tolerance_rad` of `target`.
    pub fn joints_reached(&self, target: &Posture, tolerance_rad: f64) -> bool {
        self.encoders.legs.iter().zip(&target.legs).all(|(a, b)| {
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
}
