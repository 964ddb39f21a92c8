//! What a run records: one [`TelemetryRow`] per control tick, [`Event`]s at step transitions
//! and notable moments, and the [`Scene`] a top-view plot draws.

use serde::Serialize;

/// One control tick's values. Units in the names; frames: pose and reference in the
/// inertial frame, errors and velocities in the body frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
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
}

/// A notable moment of a run, written as one JSON line.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    /// Simulated time, s.
    pub time_s: f64,
    /// Short machine-readable kind, e.g. `step_started`, `collision`, `tag_lost`.
    pub kind: String,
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
}
