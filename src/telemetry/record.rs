//! What a run records: one [`TelemetryRow`] per control tick, [`Event`]s at step transitions
//! and notable moments, and the [`Scene`] a top-view plot draws.

use serde::Serialize;

/// One control tick's values. Units in the names; frames: pose and reference in the
/// inertial frame, errors and velocities in the body frame.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct TelemetryRow {
    /// Simulated time, s.
    pub time_s: f64,
    /// Name of the running step.
    pub step: String,
    /// True pose `[x, y, psi]` (m, m, rad).
    pub pose: [f64; 3],
    /// Estimated pose used by the controller (the pose fix or its filter).
    pub pose_estimate: [f64; 3],
    /// Reference pose `[x, y, psi]`, when the step tracks one.
    pub reference: Option<[f64; 3]>,
    /// Body-frame pose error `[x_e, y_e, psi_e]` to the reference, when there is one.
    pub error_body: Option<[f64; 3]>,
    /// Body velocity `[u, v, r]` (m/s, m/s, rad/s).
    pub velocity: [f64; 3],
    /// Commanded body velocity from the MPC `[u, v, r]`.
    pub velocity_command: [f64; 3],
    /// Thruster forces produced, N.
    pub thrust_n: [f64; 4],
    /// Thruster PWM duty cycles commanded, %.
    pub duty_pct: [f64; 4],
    /// Joint angles per leg `[HEE, HFE, KFE, AEE]`, rad.
    pub joints_rad: [[f64; 4]; 4],
    /// A tag was detected in this tick's camera frame (false when no frame arrived).
    pub tag_detected: bool,
    /// The target estimate is valid (not lost).
    pub target_tracked: bool,
    /// Camera-derived body-frame error to the target `[x_e, y_e, psi_e]`, when tracked.
    pub target_error_body: Option<[f64; 3]>,
    /// The tracked leg end `[x, y, z]` in its leg's base frame, m, while a `leg_track` step
    /// runs its circle.
    pub leg_end_m: Option<[f64; 3]>,
    /// Where that leg end should be, same frame, m.
    pub leg_end_reference_m: Option<[f64; 3]>,
}

/// What happened at an [`Event`]; written in snake case (`step_started`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// A step started (detail: its kind).
    StepStarted,
    /// A step finished as asked.
    StepDone,
    /// A step failed (detail: why).
    StepFailed,
    /// A failed step is run again.
    Retry,
    /// The mission ended (detail: `success` or why not).
    MissionEnd,
    /// A track step's lead-in reached the path: scored tracking starts.
    TrackingStarted,
    /// A leg circle started.
    LegCircleStarted,
    /// The tag was lost while servoing; a search starts.
    TagLost,
    /// The lost tag was found again.
    TagReacquired,
    /// The payload switch closed: a target is held.
    Captured,
    /// An MPC solve ended without a solution; the fallback was used.
    MpcFallback,
    /// An MPC step failed; the velocity command went to zero.
    MpcError,
    /// The vehicle touched a wall or an obstacle (the simulator's truth).
    Collision,
    /// The vehicle touched a floating target (the simulator's truth).
    TargetBumped,
    /// The simulator judged a capture: the nearest target's distance and whether it was
    /// taken (the simulator's truth).
    CaptureJudged,
    /// A sensor stream went stale: the vehicle holds in its safe state.
    FailsafeEntered,
    /// The stale streams are back.
    FailsafeCleared,
}

impl EventKind {
    /// The kind as written in `events.jsonl`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::StepStarted => "step_started",
            Self::StepDone => "step_done",
            Self::StepFailed => "step_failed",
            Self::Retry => "retry",
            Self::MissionEnd => "mission_end",
            Self::TrackingStarted => "tracking_started",
            Self::LegCircleStarted => "leg_circle_started",
            Self::TagLost => "tag_lost",
            Self::TagReacquired => "tag_reacquired",
            Self::Captured => "captured",
            Self::MpcFallback => "mpc_fallback",
            Self::MpcError => "mpc_error",
            Self::Collision => "collision",
            Self::TargetBumped => "target_bumped",
            Self::CaptureJudged => "capture_judged",
            Self::FailsafeEntered => "failsafe_entered",
            Self::FailsafeCleared => "failsafe_cleared",
        }
    }
}

impl std::fmt::Display for EventKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl PartialEq<&str> for EventKind {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

/// A notable moment of a run, written as one JSON line.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    /// Simulated time, s.
    pub time_s: f64,
    /// What happened.
    pub kind: EventKind,
    /// The step it belongs to, if any.
    pub step: Option<String>,
    /// Human-readable detail.
    pub detail: String,
}

/// The static scene of a run in the inertial frame, for the top-view plot.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Scene {
    /// Pool walls as `[x_min, y_min, x_max, y_max]`, when the world is a pool.
    pub pool: Option<[f64; 4]>,
    /// Closed polygons (obstacles, the shore zone), each with a label.
    pub polygons: Vec<(String, Vec<[f64; 2]>)>,
    /// Discs (targets) as `(label, [x, y], radius)`.
    pub discs: Vec<(String, [f64; 2], f64)>,
    /// The vehicle's outline in plan view at its start posture: closed polygons (the body
    /// and each hull) in the body frame, m; drawn along the path at intervals.
    pub footprint: Vec<Vec<[f64; 2]>>,
}
