//! The mission file: what a user writes, checked at load time.
//!
//! A mission names the vehicle, what it knows of its world (the shore zone and the targets by
//! their tags: [`ArenaSpec`]), the pose fix rate, the controller settings, where it starts and
//! the steps it sequences. The same file may describe a simulated world (boundary,
//! environment, obstacles, the targets' bodies, the fix's noise); those keys are the plant's
//! to read (the simulator's scenario), and this module skips them.
//!
//! Every step has a `name`, an optional `timeout_s`, what to do `on_failure` (`abort`,
//! `{retry: {times, from}}` or `{goto: step}`) and exactly one action key (one of
//! [`ACTION_KEYS`]).
//! Unknown fields are errors (in `world` and `localization`, the simulator's reader is the one
//! that rejects them), and so are out-of-range numbers and dangling step or target
//! names, each reported with the file, line and column.

use crate::arena::{TagParams, Zone};
use crate::config::{check_positive, check_range, name_list, ConfigError, RangeError, Validate};
use crate::control::mpc::MpcSettings;
use crate::control::reference::{Circle, FigureEight, HeadingMode, Polyline, Trajectory};
use crate::mission::failsafe::FailsafeSpec;
use crate::model::{Posture, VehicleParams};
use crate::perception::pipeline::{CameraSpec, PerceptionSpec};
use crate::plant::faults::FaultSpec;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// How far from the inertial origin a mission's positions may lie, m: a planar frame for one
/// rescue area, not a map projection.
pub const ARENA_LIMIT_M: f64 = 100_000.0;

/// Checks that a position `[x, y]` lies within [`ARENA_LIMIT_M`] of the origin on each axis.
fn check_position(field: &str, p: &[f64; 2]) -> Result<(), RangeError> {
    for (i, x) in p.iter().enumerate() {
        check_range(&format!("{field}[{i}]"), *x, -ARENA_LIMIT_M, ARENA_LIMIT_M)?;
    }
    Ok(())
}

/// A whole mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionSpec {
    /// Name, used for the output directory and reports.
    pub name: String,
    /// Seed of every random source of the run.
    #[serde(default)]
    pub seed: u64,
    /// A vehicle file, relative to the mission file (the paper's vehicle when absent).
    #[serde(default)]
    pub vehicle_file: Option<PathBuf>,
    /// An inline vehicle (instead of `vehicle_file`).
    #[serde(default)]
    pub vehicle: Option<VehicleParams>,
    /// What the mission knows of its world: the shore zone and the targets by their tags
    /// (the section's other keys describe a simulated world: the plant's to read).
    #[serde(default)]
    pub world: ArenaSpec,
    /// The pose fix the engine expects (its other keys are the simulator's).
    #[serde(default)]
    pub localization: LocalizationSpec,
    /// Controller rates and settings.
    #[serde(default)]
    pub control: ControlSpec,
    /// The camera.
    #[serde(default)]
    pub camera: CameraSpec,
    /// How camera frames are made and filtered.
    #[serde(default)]
    pub perception: PerceptionSpec,
    /// The start pose and posture.
    #[serde(default)]
    pub start: StartSpec,
    /// The steps, run in order.
    pub steps: Vec<StepSpec>,
    /// Abort conditions.
    #[serde(default)]
    pub limits: LimitsSpec,
    /// Timeouts of the sensor streams and how long to wait for them in the safe state.
    #[serde(default)]
    pub failsafe: FailsafeSpec,
    /// Sensor faults to inject (for testing the failsafes and sweeping them).
    #[serde(default)]
    pub faults: Vec<FaultSpec>,
    /// The steps' tuning numbers.
    #[serde(default)]
    pub tuning: TuningSpec,
    /// How the engine reaches a vehicle other than the built-in simulator (`plant.ros2`:
    /// [`crate::ros::spec`]); absent, the defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant: Option<crate::ros::spec::PlantSection>,
    /// The simulator's `sim:` section (how far the simulated boat departs from the ideal
    /// one), kept as written: the simulator reads it ([`crate::sim::realism`]); the engine
    /// ignores it.
    #[serde(default, rename = "sim", skip_serializing_if = "Option::is_none")]
    pub sim_section: Option<serde_yaml::Value>,
}

/// The numbers that tune how steps move and decide, with the values they were tuned to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TuningSpec {
    /// Speed of a track step's lead-in to the path's start, m/s.
    pub lead_in_speed_mps: f64,
    /// Turn rate of straight moves (approach, lead-in, transport), rad/s.
    pub turn_rate_radps: f64,
    /// Time allowed for a lead-in beyond its planned duration before tracking starts anyway,
    /// s.
    pub lead_in_margin_s: f64,
    /// Tracking starts once the lead-in is this close to the path's start, m.
    pub lead_in_tolerance_m: f64,
    /// ... and this close in heading, radians (YAML: `lead_in_tolerance_deg`).
    #[serde(rename = "lead_in_tolerance_deg", with = "crate::config::deg")]
    pub lead_in_tolerance_rad: f64,
    /// A leg circle starts once every joint of the leg is this close to its start, radians
    /// (YAML: `leg_start_tolerance_deg`).
    #[serde(rename = "leg_start_tolerance_deg", with = "crate::config::deg")]
    pub leg_start_tolerance_rad: f64,
    /// Turn rate of a pickup's final advance, rad/s.
    pub pickup_turn_rate_radps: f64,
    /// The body lowers once it is this close to the (drifting) target, m.
    pub pickup_advance_tolerance_m: f64,
    /// Lowering and lifting end when every joint is this close to its target, radians
    /// (YAML: `pickup_joint_tolerance_deg`).
    #[serde(rename = "pickup_joint_tolerance_deg", with = "crate::config::deg")]
    pub pickup_joint_tolerance_rad: f64,
    /// After the lowering, how long the payload switch has to close before the capture counts
    /// as missed, s.
    pub capture_confirm_s: f64,
    /// The target is released once the vehicle is this close to the shore zone's centre, m.
    pub transport_tolerance_m: f64,
}

impl Default for TuningSpec {
    fn default() -> Self {
        Self {
            lead_in_speed_mps: 0.15,
            turn_rate_radps: 0.3,
            lead_in_margin_s: 3.0,
            lead_in_tolerance_m: 0.03,
            lead_in_tolerance_rad: 0.05,
            leg_start_tolerance_rad: 0.2f64.to_radians(),
            pickup_turn_rate_radps: 0.2,
            pickup_advance_tolerance_m: 0.02,
            pickup_joint_tolerance_rad: 1f64.to_radians(),
            capture_confirm_s: 0.5,
            transport_tolerance_m: 0.1,
        }
    }
}

impl Validate for TuningSpec {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("lead_in_speed_mps", self.lead_in_speed_mps, 0.001, 2.0)?;
        check_range("turn_rate_radps", self.turn_rate_radps, 0.001, 5.0)?;
        check_range("lead_in_margin_s", self.lead_in_margin_s, 0.0, 3600.0)?;
        check_range("lead_in_tolerance_m", self.lead_in_tolerance_m, 0.001, 10.0)?;
        check_range(
            "lead_in_tolerance_deg",
            self.lead_in_tolerance_rad.to_degrees(),
            0.01,
            180.0,
        )?;
        check_range(
            "leg_start_tolerance_deg",
            self.leg_start_tolerance_rad.to_degrees(),
            0.001,
            30.0,
        )?;
        check_range(
            "pickup_turn_rate_radps",
            self.pickup_turn_rate_radps,
            0.001,
            5.0,
        )?;
        check_range(
            "pickup_advance_tolerance_m",
            self.pickup_advance_tolerance_m,
            0.001,
            1.0,
        )?;
        check_range(
            "pickup_joint_tolerance_deg",
            self.pickup_joint_tolerance_rad.to_degrees(),
            0.01,
            30.0,
        )?;
        check_range("capture_confirm_s", self.capture_confirm_s, 0.02, 60.0)?;
        check_range(
            "transport_tolerance_m",
            self.transport_tolerance_m,
            0.001,
            10.0,
        )
    }
}

/// The mission's view of the `world` section: where to bring a rescued target and what the
/// targets look like to the camera. Keys it does not know (the boundary, the environment,
/// obstacles, a target's mass) belong to the plant that simulates the world, which reads the
/// same section and rejects what it does not know either.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct ArenaSpec {
    /// The shore zone.
    pub shore: Option<Zone>,
    /// The targets to rescue.
    pub targets: Vec<TargetRef>,
}

/// A target as the mission knows it: by name, its tags and where it was last reported.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TargetRef {
    /// Name, used by steps and in reports.
    pub name: String,
    /// Last known position `[x, y]` (inertial), m: where an approach heads.
    pub position_m: [f64; 2],
    /// The tags the camera knows it by.
    #[serde(default)]
    pub tags: Vec<TagParams>,
}

/// The mission's view of the `localization` section: how often the pose fix arrives (the
/// engine's pose filter is tuned to it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LocalizationSpec {
    /// Fix rate, Hz.
    pub rate_hz: f64,
}

impl Default for LocalizationSpec {
    fn default() -> Self {
        Self { rate_hz: 100.0 }
    }
}

/// Rates and controller settings.
///
/// The MPC's default here differs from the paper's in one number: `Qv`. With the paper's
/// `Q = diag(4000, 4000, 1000)` and `Qv = diag(0.01, 0.01, 0.01)` the MPC is dead-beat: it
/// plans to remove the whole error within one 0.1 s step. The simulated thrusters (10 N,
/// 0.15 s lag) under velocity loops of 0.3 s cannot follow that, and the cascade oscillates
/// (pool circle: 0.19 m mean distance error, saturated thrusters). `Qv = Q / 4` makes the
/// MPC remove about 18 % of the error per step (a 0.55 s time constant) and tracks the pool
/// circle to a few millimetres; `Qv = Q` is stable too but lags (16 mm), since the paper's
/// cost penalises the whole velocity, feed-forward included; `Qv = Q / 40` oscillates again.
/// Set `control.mpc.qv` to the paper's values to reproduce that behaviour.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlSpec {
    /// Physics rate, Hz.
    pub physics_rate_hz: f64,
    /// Rate of the velocity and joint loops, Hz.
    pub control_rate_hz: f64,
    /// The MPC (its `ts_s` sets its rate).
    pub mpc: MpcSettings,
    /// Closed-loop time constant of the velocity loops, s.
    pub velocity_time_constant_s: f64,
    /// Proportional gain of the joint position loops, 1/s.
    pub joint_kp_per_s: f64,
    /// Integral gain of the joint position loops, 1/s^2.
    pub joint_ki_per_s2: f64,
}

impl Default for ControlSpec {
    fn default() -> Self {
        Self {
            physics_rate_hz: 200.0,
            control_rate_hz: 50.0,
            mpc: MpcSettings {
                qv: [1000.0, 1000.0, 250.0],
                ..MpcSettings::default()
            },
            velocity_time_constant_s: 0.3,
            joint_kp_per_s: 5.0,
            joint_ki_per_s2: 0.5,
        }
    }
}

/// A posture by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PostureMode {
    /// Every joint at zero: the X layout.
    #[default]
    FullyActuated,
    /// Hulls turned fore-aft.
    Underactuated,
}

impl PostureMode {
    /// The joint angles of the mode.
    pub fn posture(self, vehicle: &VehicleParams) -> Posture {
        match self {
            Self::FullyActuated => Posture::fully_actuated(),
            Self::Underactuated => Posture::underactuated(&vehicle.propulsion.zeta_rad),
        }
    }
}

/// Where the vehicle starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StartSpec {
    /// Position `[x, y]`, m.
    pub position_m: [f64; 2],
    /// Heading, radians (YAML: `yaw_deg`).
    #[serde(rename = "yaw_deg", with = "crate::config::deg")]
    pub yaw_rad: f64,
    /// Starting posture.
    pub posture: PostureMode,
}

impl Default for StartSpec {
    fn default() -> Self {
        Self {
            position_m: [3.0, 3.0],
            yaw_rad: 0.0,
            posture: PostureMode::FullyActuated,
        }
    }
}

/// Abort conditions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimitsSpec {
    /// Longest mission, s.
    pub max_duration_s: f64,
    /// The vehicle's centre must stay inside this zone.
    pub geofence: Option<Zone>,
    /// Abort on the first collision.
    pub abort_on_collision: bool,
}

impl Default for LimitsSpec {
    fn default() -> Self {
        Self {
            max_duration_s: 900.0,
            geofence: None,
            abort_on_collision: true,
        }
    }
}

/// What a failed step leads to.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum OnFailure {
    /// End the mission as failed.
    #[default]
    Abort,
    /// Run again, up to `times` more times, starting from step `from` (this step when
    /// absent); then abort.
    Retry {
        /// How many more tries.
        times: u32,
        /// The step to restart from.
        #[serde(default)]
        from: Option<String>,
    },
    /// Go on with the named step.
    Goto(String),
}

/// One step: its name, timeout and failure handling, and exactly one action.
///
/// In YAML the action is a key of the step's mapping named after its kind
/// (`approach: {...}`); a step with none, two, or an unknown key is an error at its line.
#[derive(Debug, Clone, PartialEq)]
pub struct StepSpec {
    /// Unique name.
    pub name: String,
    /// Longest the step may run, s (none: until done).
    pub timeout_s: Option<f64>,
    /// What failure leads to.
    pub on_failure: OnFailure,
    /// What the step does.
    pub action: StepAction,
}

/// What a step does.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StepAction {
    /// Drive to a standoff from a target or to a point.
    Approach(ApproachSpec),
    /// Follow a trajectory.
    Track(TrackSpec),
    /// Change posture.
    Posture(PostureSpec),
    /// Move one leg end point along a circle.
    LegTrack(LegTrackSpec),
    /// Timed velocity commands.
    Teleop(TeleopSpec),
    /// Hold position.
    Wait(WaitSpec),
    /// Visual servoing until the camera errors stay within tolerance.
    Settle(SettleSpec),
    /// A search pattern until the tag is in view.
    Search(SearchSpec),
    /// Lower the body over the target, capture it and lift it.
    Pickup(PickupSpec),
    /// Carry the target to the shore zone and release it.
    Transport(TransportSpec),
}

/// The action keys a step may hold, one per [`StepAction`] variant.
pub const ACTION_KEYS: [&str; 10] = [
    "approach",
    "track",
    "posture",
    "leg_track",
    "teleop",
    "wait",
    "settle",
    "search",
    "pickup",
    "transport",
];

/// Every key a step's mapping may hold: its own three, then the action keys.
const STEP_KEYS: [&str; 13] = {
    let mut keys = [
        "name",
        "timeout_s",
        "on_failure",
        "",
        "",
        "",
        "",
        "",
        "",
        "",
        "",
        "",
        "",
    ];
    let mut i = 0;
    while i < ACTION_KEYS.len() {
        keys[3 + i] = ACTION_KEYS[i];
        i += 1;
    }
    keys
};

impl StepAction {
    /// The action's YAML key (its kind).
    pub fn key(&self) -> &'static str {
        ACTION_KEYS[self.index()]
    }

    /// The position of the action's key in [`ACTION_KEYS`].
    fn index(&self) -> usize {
        match self {
            Self::Approach(_) => 0,
            Self::Track(_) => 1,
            Self::Posture(_) => 2,
            Self::LegTrack(_) => 3,
            Self::Teleop(_) => 4,
            Self::Wait(_) => 5,
            Self::Settle(_) => 6,
            Self::Search(_) => 7,
            Self::Pickup(_) => 8,
            Self::Transport(_) => 9,
        }
    }

    /// Reads the action of key `index` from the value of a step's mapping.
    fn read<'de, A: serde::de::MapAccess<'de>>(
        index: usize,
        map: &mut A,
    ) -> Result<Self, A::Error> {
        Ok(match index {
            0 => Self::Approach(map.next_value()?),
            1 => Self::Track(map.next_value()?),
            2 => Self::Posture(map.next_value()?),
            3 => Self::LegTrack(map.next_value()?),
            4 => Self::Teleop(map.next_value()?),
            5 => Self::Wait(map.next_value()?),
            6 => Self::Settle(map.next_value()?),
            7 => Self::Search(map.next_value()?),
            8 => Self::Pickup(map.next_value()?),
            _ => Self::Transport(map.next_value()?),
        })
    }
}

impl StepSpec {
    /// The kind name of the step's action.
    pub fn kind(&self) -> &'static str {
        self.action.key()
    }
}

/// A key of a step's mapping.
enum StepKey {
    Name,
    TimeoutS,
    OnFailure,
    /// The action key at this index of [`ACTION_KEYS`].
    Action(usize),
}

impl<'de> Deserialize<'de> for StepKey {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct KeyVisitor;
        impl serde::de::Visitor<'_> for KeyVisitor {
            type Value = StepKey;

            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a step key")
            }

            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<StepKey, E> {
                Ok(match v {
                    "name" => StepKey::Name,
                    "timeout_s" => StepKey::TimeoutS,
                    "on_failure" => StepKey::OnFailure,
                    other => match ACTION_KEYS.iter().position(|k| *k == other) {
                        Some(i) => StepKey::Action(i),
                        None => return Err(E::unknown_field(other, &STEP_KEYS)),
                    },
                })
            }
        }
        d.deserialize_identifier(KeyVisitor)
    }
}

/// `on_failure` as YAML writes it (`abort`, `{retry: {...}}`, `{goto: step}`).
#[derive(Deserialize, Serialize)]
struct OnFailureYaml(#[serde(with = "serde_yaml::with::singleton_map")] OnFailure);

impl<'de> Deserialize<'de> for StepSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct StepVisitor;
        impl<'de> serde::de::Visitor<'de> for StepVisitor {
            type Value = StepSpec;

            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a step: `name`, an action key and optional `timeout_s`, `on_failure`")
            }

            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<StepSpec, A::Error> {
                use serde::de::Error;
                let mut name: Option<String> = None;
                let mut timeout_s: Option<Option<f64>> = None;
                let mut on_failure: Option<OnFailure> = None;
                let mut action: Option<StepAction> = None;
                while let Some(key) = map.next_key::<StepKey>()? {
                    match key {
                        StepKey::Name if name.is_some() => {
                            return Err(A::Error::duplicate_field("name"))
                        }
                        StepKey::Name => name = Some(map.next_value()?),
                        StepKey::TimeoutS if timeout_s.is_some() => {
                            return Err(A::Error::duplicate_field("timeout_s"))
                        }
                        StepKey::TimeoutS => timeout_s = Some(map.next_value()?),
                        StepKey::OnFailure if on_failure.is_some() => {
                            return Err(A::Error::duplicate_field("on_failure"))
                        }
                        StepKey::OnFailure => {
                            on_failure = Some(map.next_value::<OnFailureYaml>()?.0)
                        }
                        StepKey::Action(i) => {
                            if let Some(first) = &action {
                                let (a, b) = (first.index().min(i), first.index().max(i));
                                return Err(A::Error::custom(format!(
                                    "found {} and {}, expected exactly one action key among \
                                     {ACTION_KEYS:?}",
                                    ACTION_KEYS[a], ACTION_KEYS[b]
                                )));
                            }
                            action = Some(StepAction::read(i, &mut map)?);
                        }
                    }
                }
                let name = name.ok_or_else(|| A::Error::missing_field("name"))?;
                let action = action.ok_or_else(|| {
                    A::Error::custom(format!(
                        "step `{name}` has no action key, expected exactly one among \
                         {ACTION_KEYS:?}"
                    ))
                })?;
                Ok(StepSpec {
                    name,
                    timeout_s: timeout_s.flatten(),
                    on_failure: on_failure.unwrap_or_default(),
                    action,
                })
            }
        }
        d.deserialize_map(StepVisitor)
    }
}

impl Serialize for StepSpec {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("name", &self.name)?;
        if let Some(t) = self.timeout_s {
            m.serialize_entry("timeout_s", &t)?;
        }
        m.serialize_entry("on_failure", &OnFailureYaml(self.on_failure.clone()))?;
        match &self.action {
            StepAction::Approach(a) => m.serialize_entry("approach", a)?,
            StepAction::Track(a) => m.serialize_entry("track", a)?,
            StepAction::Posture(a) => m.serialize_entry("posture", a)?,
            StepAction::LegTrack(a) => m.serialize_entry("leg_track", a)?,
            StepAction::Teleop(a) => m.serialize_entry("teleop", a)?,
            StepAction::Wait(a) => m.serialize_entry("wait", a)?,
            StepAction::Settle(a) => m.serialize_entry("settle", a)?,
            StepAction::Search(a) => m.serialize_entry("search", a)?,
            StepAction::Pickup(a) => m.serialize_entry("pickup", a)?,
            StepAction::Transport(a) => m.serialize_entry("transport", a)?,
        }
        m.end()
    }
}

/// Drive to a point, or to a standoff from a target, with pose feedback.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ApproachSpec {
    /// A target's name (its initial position is used).
    #[serde(default)]
    pub target: Option<String>,
    /// A point `[x, y]`, m (instead of a target).
    #[serde(default)]
    pub point_m: Option<[f64; 2]>,
    /// Stop this far short of the target or point, m.
    #[serde(default)]
    pub standoff_m: f64,
    /// Final heading, radians (YAML: `yaw_deg`); default: facing the goal from the start.
    #[serde(default, rename = "yaw_deg", with = "crate::config::opt_deg")]
    pub yaw_rad: Option<f64>,
    /// Cruise speed, m/s.
    #[serde(default = "default_approach_speed")]
    pub speed_mps: f64,
    /// Position tolerance to finish, m.
    #[serde(default = "default_tolerance_m")]
    pub tolerance_m: f64,
    /// Heading tolerance to finish, radians (YAML: `tolerance_deg`).
    #[serde(
        default = "default_tolerance_rad",
        rename = "tolerance_deg",
        with = "crate::config::deg"
    )]
    pub tolerance_rad: f64,
}

fn default_approach_speed() -> f64 {
    0.2
}
fn default_tolerance_m() -> f64 {
    0.05
}
fn default_tolerance_rad() -> f64 {
    3f64.to_radians()
}

/// A path shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum PathSpec {
    /// A circle.
    Circle {
        /// Centre, m.
        centre_m: [f64; 2],
        /// Diameter, m.
        diameter_m: f64,
        /// Where on the circle to start, radians from +x (YAML: `start_angle_deg`).
        #[serde(default, rename = "start_angle_deg", with = "crate::config::deg")]
        start_angle_rad: f64,
    },
    /// A figure-eight (Gerono lemniscate) of the given extents.
    FigureEight {
        /// Centre, m.
        centre_m: [f64; 2],
        /// Extent along x, m.
        extent_x_m: f64,
        /// Extent along y, m.
        extent_y_m: f64,
    },
    /// A waypoint polyline.
    Waypoints {
        /// The points, m.
        points_m: Vec<[f64; 2]>,
    },
}

/// How a path sets the heading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum HeadingSpec {
    /// Hold a heading, degrees.
    FixedDeg(f64),
    /// Face along the path.
    Tangent,
}

impl Default for HeadingSpec {
    fn default() -> Self {
        Self::FixedDeg(0.0)
    }
}

/// Follow a trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackSpec {
    /// The path.
    #[serde(with = "serde_yaml::with::singleton_map")]
    pub path: PathSpec,
    /// Speed along the path, m/s.
    pub speed_mps: f64,
    /// Heading mode (default: hold 0 deg).
    #[serde(default, with = "serde_yaml::with::singleton_map")]
    pub heading: HeadingSpec,
    /// Laps of a closed path (ignored for waypoints).
    #[serde(default = "default_laps")]
    pub laps: f64,
    /// First move to the path's start (not scored).
    #[serde(default = "default_true")]
    pub approach_start: bool,
}

fn default_laps() -> f64 {
    1.0
}
fn default_true() -> bool {
    true
}

impl TrackSpec {
    /// The trajectory.
    ///
    /// # Errors
    /// The reference error for a degenerate path (already caught by validation).
    pub fn trajectory(
        &self,
    ) -> Result<Box<dyn Trajectory + Send + Sync>, crate::control::reference::ReferenceError> {
        let heading = match self.heading {
            HeadingSpec::FixedDeg(d) => HeadingMode::Fixed(d.to_radians()),
            HeadingSpec::Tangent => HeadingMode::Tangent,
        };
        Ok(match &self.path {
            PathSpec::Circle {
                centre_m,
                diameter_m,
                start_angle_rad,
            } => Box::new(Circle::new(
                Vector2::from(*centre_m),
                *diameter_m,
                self.speed_mps,
                *start_angle_rad,
                heading,
            )?),
            PathSpec::FigureEight {
                centre_m,
                extent_x_m,
                extent_y_m,
            } => Box::new(FigureEight::new(
                Vector2::from(*centre_m),
                *extent_x_m,
                *extent_y_m,
                self.speed_mps,
                heading,
            )?),
            PathSpec::Waypoints { points_m } => {
                let pts: Vec<Vector2<f64>> = points_m.iter().map(|p| Vector2::from(*p)).collect();
                Box::new(Polyline::new(&pts, self.speed_mps, heading)?)
            }
        })
    }

    /// How long the scored tracking lasts, s.
    ///
    /// # Errors
    /// As [`TrackSpec::trajectory`].
    pub fn duration_s(&self) -> Result<f64, crate::control::reference::ReferenceError> {
        let t = self.trajectory()?.duration_s();
        Ok(match self.path {
            PathSpec::Waypoints { .. } => t,
            _ => t * self.laps,
        })
    }
}

/// A posture change.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PostureSpec {
    /// A named mode.
    #[serde(default)]
    pub mode: Option<PostureMode>,
    /// Or constraints for the posture solver.
    #[serde(default)]
    pub constraints: Option<PostureConstraints>,
    /// Done when every joint is this close to its target, radians (YAML: `tolerance_deg`).
    #[serde(
        default = "default_joint_tolerance",
        rename = "tolerance_deg",
        with = "crate::config::deg"
    )]
    pub tolerance_rad: f64,
}

fn default_joint_tolerance() -> f64 {
    1f64.to_radians()
}

/// Constraints on a posture (any subset).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PostureConstraints {
    /// Overall width at most, m.
    pub max_width_m: Option<f64>,
    /// Body top at most this high above the water, m.
    pub max_body_top_m: Option<f64>,
    /// Body underside at least this high above the water, m.
    pub min_underside_m: Option<f64>,
}

/// A leg-frame plane for a leg-end circle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LegPlane {
    /// The `x_0 z_0` plane.
    X0z0,
    /// The `x_0 y_0` plane.
    X0y0,
    /// The `y_0 z_0` plane.
    Y0z0,
}

/// Move one leg end point along a circle in a leg-frame plane, centred on where it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegTrackSpec {
    /// Leg 1..4.
    pub leg: usize,
    /// The plane.
    pub plane: LegPlane,
    /// Circle diameter, m.
    pub diameter_m: f64,
    /// Time per lap, s.
    pub period_s: f64,
    /// Laps.
    #[serde(default = "default_laps")]
    pub laps: f64,
    /// Joint angles `[HEE, HFE, KFE, AEE]` whose leg end point is the circle's centre
    /// (YAML: `start_joints_deg`). The default, `[0, 35, -30, 0]`, is where the D-H leg's
    /// workspace holds the paper's circles of 0.04 m (x0z0), 0.14 m (x0y0) and 0.14 m (y0z0)
    /// diameter with every joint at least 9 deg inside its limits.
    #[serde(
        default = "default_leg_start",
        rename = "start_joints_deg",
        with = "crate::config::deg4"
    )]
    pub start_joints_rad: [f64; 4],
}

fn default_leg_start() -> [f64; 4] {
    [0.0, 35f64.to_radians(), -30f64.to_radians(), 0.0]
}

/// One segment of a teleop script.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeleopSegment {
    /// How long, s.
    pub duration_s: f64,
    /// Surge, m/s.
    #[serde(default)]
    pub u_mps: f64,
    /// Sway, m/s.
    #[serde(default)]
    pub v_mps: f64,
    /// Yaw rate, rad/s.
    #[serde(default)]
    pub r_radps: f64,
}

/// Timed velocity commands, standing in for the paper's remote control.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeleopSpec {
    /// The segments, in order.
    pub script: Vec<TeleopSegment>,
}

/// Hold position.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaitSpec {
    /// How long, s.
    pub duration_s: f64,
}

/// Visual servoing on the camera errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettleSpec {
    /// The target whose tag to servo on.
    pub target: String,
    /// Where the tag should sit in the body frame `[x, y]`, m (default: under the camera,
    /// `[l_cb, 0]`, the paper's "overlap the target with the camera's origin").
    #[serde(default = "default_settle_offset")]
    pub offset_m: [f64; 2],
    /// Position tolerance on each axis, m.
    #[serde(default = "default_settle_tolerance")]
    pub tolerance_m: f64,
    /// Heading tolerance, radians (YAML: `tolerance_deg`).
    #[serde(
        default = "default_settle_tolerance_rad",
        rename = "tolerance_deg",
        with = "crate::config::deg"
    )]
    pub tolerance_rad: f64,
    /// How long the errors must stay within tolerance, s (the paper waits at least 16 s).
    #[serde(default = "default_dwell")]
    pub dwell_s: f64,
    /// Time constant of a first-order low-pass on the errors before the tolerance check, s
    /// (0: the errors as estimated). Waves rock the camera and the hull at their period; the
    /// pickup needs the body over the target on average, not at every instant.
    #[serde(default)]
    pub smoothing_s: f64,
    /// Hysteresis: once inside, the dwell goes on while the (smoothed) errors stay within
    /// `exit_ratio` times the tolerances (1: no hysteresis).
    #[serde(default = "default_exit_ratio")]
    pub exit_ratio: f64,
    /// Search (expanding square) when the tag is lost; fail with `tag_lost` when absent.
    #[serde(default)]
    pub search_when_lost: Option<SearchSpec>,
}

fn default_settle_offset() -> [f64; 2] {
    [crate::perception::error::L_CB_M, 0.0]
}
fn default_settle_tolerance() -> f64 {
    0.02
}
fn default_settle_tolerance_rad() -> f64 {
    3f64.to_radians()
}
fn default_dwell() -> f64 {
    16.0
}
fn default_exit_ratio() -> f64 {
    1.0
}

/// A search pattern around where the step starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchSpec {
    /// The target whose tag to look for.
    pub target: String,
    /// `expanding_square` or `lawnmower`.
    #[serde(default)]
    pub pattern: SearchPattern,
    /// Spacing of the pattern's legs, m (about the camera's footprint).
    #[serde(default = "default_search_spacing")]
    pub spacing_m: f64,
    /// Half-size of the area searched, m.
    #[serde(default = "default_search_extent")]
    pub extent_m: f64,
    /// Speed, m/s.
    #[serde(default = "default_search_speed")]
    pub speed_mps: f64,
    /// Expected drift of the target `[vx, vy]`, m/s (inertial): the pattern drifts with it,
    /// as a search around a drifting datum does.
    #[serde(default)]
    pub drift_mps: [f64; 2],
}

fn default_search_spacing() -> f64 {
    0.3
}
fn default_search_extent() -> f64 {
    1.5
}
fn default_search_speed() -> f64 {
    0.1
}

/// A search pattern's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SearchPattern {
    /// Outward square spiral.
    #[default]
    ExpandingSquare,
    /// Parallel sweeps.
    Lawnmower,
}

/// Lower the body over the target, capture and lift.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PickupSpec {
    /// The target.
    pub target: String,
    /// The target is captured when its centre is this close to the body centre while the body
    /// is low, m.
    #[serde(default = "default_capture_radius")]
    pub capture_radius_m: f64,
    /// Body top height while capturing, m above the water.
    #[serde(default = "default_lowered_top")]
    pub lowered_body_top_m: f64,
    /// Speed of the final advance that brings the target under the body, m/s.
    #[serde(default = "default_advance_speed")]
    pub advance_speed_mps: f64,
}

fn default_capture_radius() -> f64 {
    0.10
}
fn default_lowered_top() -> f64 {
    0.30
}
fn default_advance_speed() -> f64 {
    0.05
}

/// Carry the target to the shore zone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransportSpec {
    /// Speed, m/s.
    #[serde(default = "default_approach_speed")]
    pub speed_mps: f64,
}

impl Validate for MissionSpec {
    fn validate(&self) -> Result<(), RangeError> {
        if self.name.trim().is_empty() {
            return Err(RangeError::new("name", "\"\"", "a non-empty name"));
        }
        crate::config::check_file_name("name", &self.name)?;
        if self.vehicle.is_some() && self.vehicle_file.is_some() {
            return Err(RangeError::new(
                "vehicle",
                "both vehicle and vehicle_file",
                "one of `vehicle` (inline) or `vehicle_file`",
            ));
        }
        if let Some(v) = &self.vehicle {
            v.validate().map_err(|e| e.within("vehicle"))?;
        }
        self.world_validate()?;
        if let Some(p) = &self.plant {
            p.ros2.validate().map_err(|e| e.within("plant.ros2"))?;
        }
        check_position("start.position_m", &self.start.position_m)?;
        check_range(
            "localization.rate_hz",
            self.localization.rate_hz,
            0.1,
            1000.0,
        )?;
        let c = &self.control;
        check_range("control.physics_rate_hz", c.physics_rate_hz, 10.0, 10_000.0)?;
        check_range(
            "control.control_rate_hz",
            c.control_rate_hz,
            1.0,
            c.physics_rate_hz,
        )?;
        c.mpc.validate().map_err(|e| e.within("control.mpc"))?;
        check_range(
            "control.velocity_time_constant_s",
            c.velocity_time_constant_s,
            0.02,
            10.0,
        )?;
        check_range("control.joint_kp_per_s", c.joint_kp_per_s, 0.0, 100.0)?;
        check_range("control.joint_ki_per_s2", c.joint_ki_per_s2, 0.0, 100.0)?;
        check_range(
            "limits.max_duration_s",
            self.limits.max_duration_s,
            1.0,
            86_400.0,
        )?;
        self.camera.validate().map_err(|e| e.within("camera"))?;
        self.perception
            .validate()
            .map_err(|e| e.within("perception"))?;
        self.failsafe.validate().map_err(|e| e.within("failsafe"))?;
        self.tuning.validate().map_err(|e| e.within("tuning"))?;
        for (i, f) in self.faults.iter().enumerate() {
            f.validate()
                .map_err(|e| e.within(&format!("faults[{i}]")))?;
        }
        self.validate_steps()
    }
}

impl MissionSpec {
    /// The steps: at least one, unique non-empty names, retry and goto targets that exist,
    /// each step's action.
    fn validate_steps(&self) -> Result<(), RangeError> {
        if self.steps.is_empty() {
            return Err(RangeError::new("steps", "[]", "at least one step"));
        }
        let names: Vec<&str> = self.steps.iter().map(|s| s.name.as_str()).collect();
        // Each name's first step: the checks below stay linear in the number of steps.
        let mut first: HashMap<&str, usize> = HashMap::with_capacity(names.len());
        for (i, name) in names.iter().enumerate() {
            first.entry(name).or_insert(i);
        }
        for (i, step) in self.steps.iter().enumerate() {
            let at = |e: RangeError| e.within(&format!("steps[{i}]"));
            if step.name.trim().is_empty() {
                return Err(at(RangeError::new("name", "\"\"", "a non-empty step name")));
            }
            if first[step.name.as_str()] < i {
                return Err(at(RangeError::new(
                    "name",
                    &step.name,
                    "a name no earlier step has",
                )));
            }
            if let Some(t) = step.timeout_s {
                check_positive("timeout_s", t).map_err(at)?;
            }
            match &step.on_failure {
                OnFailure::Abort => {}
                OnFailure::Retry { times, from } => {
                    if *times > 100 {
                        return Err(at(RangeError::new(
                            "on_failure.retry.times",
                            times,
                            "at most 100",
                        )));
                    }
                    if let Some(f) = from {
                        if first.get(f.as_str()).is_none_or(|&k| k > i) {
                            return Err(at(RangeError::new(
                                "on_failure.retry.from",
                                f,
                                format!("this or an earlier step: {}", name_list(&names[..=i])),
                            )));
                        }
                    }
                }
                OnFailure::Goto(g) => {
                    if !first.contains_key(g.as_str()) {
                        return Err(at(RangeError::new(
                            "on_failure.goto",
                            g,
                            format!("a step name: {}", name_list(&names)),
                        )));
                    }
                }
            }
            self.validate_action(&step.action).map_err(at)?;
        }
        Ok(())
    }
}

/// The most targets a world may have.
pub const MAX_TARGETS: usize = 64;

/// The most tags a target may carry.
pub const MAX_TAGS_PER_TARGET: usize = 16;

impl MissionSpec {
    fn world_validate(&self) -> Result<(), RangeError> {
        let w = &self.world;
        if let Some(z) = &w.shore {
            check_positive("world.shore.size_m[0]", z.size_m[0])?;
            check_positive("world.shore.size_m[1]", z.size_m[1])?;
        }
        if w.targets.len() > MAX_TARGETS {
            return Err(RangeError::new(
                "world.targets",
                format!("{} targets", w.targets.len()),
                format!("at most {MAX_TARGETS} targets"),
            ));
        }
        let mut seen: HashSet<&str> = HashSet::new();
        let mut tag_ids: HashMap<(&str, u32), usize> = HashMap::new();
        for (i, t) in w.targets.iter().enumerate() {
            if !seen.insert(&t.name) {
                return Err(RangeError::new(
                    format!("world.targets[{i}].name"),
                    &t.name,
                    "a name no other target has",
                ));
            }
            check_position(&format!("world.targets[{i}].position_m"), &t.position_m)?;
            if t.tags.len() > MAX_TAGS_PER_TARGET {
                return Err(RangeError::new(
                    format!("world.targets[{i}].tags"),
                    format!("{} tags", t.tags.len()),
                    format!("at most {MAX_TAGS_PER_TARGET} tags on a target"),
                ));
            }
            for (k, tag) in t.tags.iter().enumerate() {
                let field = format!("world.targets[{i}].tags[{k}]");
                check_range(&format!("{field}.size_m"), tag.size_m, 0.005, 5.0)?;
                if let Some(other) = tag_ids.insert((&tag.family, tag.id), i) {
                    return Err(RangeError::new(
                        format!("{field}.id"),
                        tag.id,
                        format!(
                            "an id no other {} tag has (target {other} has it): a tag the \
                             camera sees must say which one it is",
                            tag.family
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    fn validate_action(&self, action: &StepAction) -> Result<(), RangeError> {
        match action {
            StepAction::Approach(a) => self.validate_approach(a),
            StepAction::Track(t) => self.validate_track(t),
            StepAction::Posture(p) => self.validate_posture(p),
            StepAction::LegTrack(l) => self.validate_leg_track(l),
            StepAction::Teleop(t) => self.validate_teleop(t),
            StepAction::Wait(w) => self.validate_wait(w),
            StepAction::Settle(st) => self.validate_settle(st),
            StepAction::Search(search) => self.validate_search(search),
            StepAction::Pickup(p) => self.validate_pickup(p),
            StepAction::Transport(t) => self.validate_transport(t),
        }
    }

    fn validate_approach(&self, a: &ApproachSpec) -> Result<(), RangeError> {
        match (&a.target, &a.point_m) {
            (Some(t), None) => {
                if !self.world.targets.iter().any(|x| &x.name == t) {
                    let names: Vec<&str> =
                        self.world.targets.iter().map(|x| x.name.as_str()).collect();
                    return Err(RangeError::new(
                        "approach.target",
                        t,
                        format!("a target of world.targets: one of {names:?}"),
                    ));
                }
            }
            (None, Some(p)) => check_position("approach.point_m", p)?,
            (target, _) => {
                return Err(RangeError::new(
                    "approach",
                    if target.is_some() {
                        "both target and point_m"
                    } else {
                        "neither target nor point_m"
                    },
                    "exactly one of `target` or `point_m`",
                ))
            }
        }
        check_range("approach.standoff_m", a.standoff_m, 0.0, 100.0)?;
        check_range("approach.speed_mps", a.speed_mps, 0.001, 2.0)?;
        check_range("approach.tolerance_m", a.tolerance_m, 0.001, 10.0)?;
        check_range(
            "approach.tolerance_deg",
            a.tolerance_rad.to_degrees(),
            0.01,
            180.0,
        )
    }

    fn validate_track(&self, t: &TrackSpec) -> Result<(), RangeError> {
        check_range("track.speed_mps", t.speed_mps, 0.001, 2.0)?;
        check_range("track.laps", t.laps, 0.01, 1000.0)?;
        match &t.path {
            PathSpec::Circle { diameter_m, .. } => {
                check_range("track.path.circle.diameter_m", *diameter_m, 0.01, 1000.0)?
            }
            PathSpec::FigureEight {
                extent_x_m,
                extent_y_m,
                ..
            } => {
                check_range(
                    "track.path.figure_eight.extent_x_m",
                    *extent_x_m,
                    0.01,
                    1000.0,
                )?;
                check_range(
                    "track.path.figure_eight.extent_y_m",
                    *extent_y_m,
                    0.01,
                    1000.0,
                )?;
            }
            PathSpec::Waypoints { points_m } => {
                if points_m.len() < 2 {
                    return Err(RangeError::new(
                        "track.path.waypoints.points_m",
                        points_m.len(),
                        "at least two distinct points",
                    ));
                }
            }
        }
        t.trajectory()
            .map(|_| ())
            .map_err(|e| RangeError::new("track.path", e, "a valid path"))
    }

    fn validate_posture(&self, p: &PostureSpec) -> Result<(), RangeError> {
        if p.mode.is_some() == p.constraints.is_some() {
            return Err(RangeError::new(
                "posture",
                if p.mode.is_some() {
                    "both mode and constraints"
                } else {
                    "neither mode nor constraints"
                },
                "exactly one of `mode` or `constraints`",
            ));
        }
        if let Some(c) = p.constraints {
            if c.max_width_m.is_none() && c.max_body_top_m.is_none() && c.min_underside_m.is_none()
            {
                return Err(RangeError::new(
                    "posture.constraints",
                    "{}",
                    "at least one of max_width_m, max_body_top_m, min_underside_m",
                ));
            }
            for (n, v) in [
                ("posture.constraints.max_width_m", c.max_width_m),
                ("posture.constraints.max_body_top_m", c.max_body_top_m),
                ("posture.constraints.min_underside_m", c.min_underside_m),
            ] {
                if let Some(v) = v {
                    check_range(n, v, -1.0, 10.0)?;
                }
            }
        }
        check_range(
            "posture.tolerance_deg",
            p.tolerance_rad.to_degrees(),
            0.01,
            30.0,
        )
    }

    fn validate_leg_track(&self, l: &LegTrackSpec) -> Result<(), RangeError> {
        check_range("leg_track.leg", l.leg as f64, 1.0, 4.0)?;
        check_range("leg_track.diameter_m", l.diameter_m, 0.001, 0.3)?;
        check_range("leg_track.period_s", l.period_s, 1.0, 3600.0)?;
        check_range("leg_track.laps", l.laps, 0.01, 100.0)
    }

    fn validate_teleop(&self, t: &TeleopSpec) -> Result<(), RangeError> {
        if t.script.is_empty() {
            return Err(RangeError::new(
                "teleop.script",
                "[]",
                "at least one segment",
            ));
        }
        for (k, s) in t.script.iter().enumerate() {
            let f = |n: &str| format!("teleop.script[{k}].{n}");
            check_range(&f("duration_s"), s.duration_s, 0.001, 3600.0)?;
            check_range(&f("u_mps"), s.u_mps, -2.0, 2.0)?;
            check_range(&f("v_mps"), s.v_mps, -2.0, 2.0)?;
            check_range(&f("r_radps"), s.r_radps, -3.0, 3.0)?;
        }
        Ok(())
    }

    fn validate_wait(&self, w: &WaitSpec) -> Result<(), RangeError> {
        check_range("wait.duration_s", w.duration_s, 0.0, 86_400.0)
    }

    fn validate_settle(&self, st: &SettleSpec) -> Result<(), RangeError> {
        self.check_tagged_target("settle.target", &st.target)?;
        check_range("settle.tolerance_m", st.tolerance_m, 0.001, 1.0)?;
        check_range(
            "settle.tolerance_deg",
            st.tolerance_rad.to_degrees(),
            0.01,
            90.0,
        )?;
        check_range("settle.dwell_s", st.dwell_s, 0.0, 3600.0)?;
        check_range("settle.smoothing_s", st.smoothing_s, 0.0, 60.0)?;
        check_range("settle.exit_ratio", st.exit_ratio, 1.0, 10.0)?;
        if let Some(search) = &st.search_when_lost {
            self.check_search(search, "settle.search_when_lost")?;
        }
        Ok(())
    }

    fn validate_search(&self, search: &SearchSpec) -> Result<(), RangeError> {
        self.check_search(search, "search")
    }

    fn validate_pickup(&self, p: &PickupSpec) -> Result<(), RangeError> {
        self.check_tagged_target("pickup.target", &p.target)?;
        check_range("pickup.capture_radius_m", p.capture_radius_m, 0.01, 1.0)?;
        check_range("pickup.lowered_body_top_m", p.lowered_body_top_m, 0.0, 1.0)?;
        check_range("pickup.advance_speed_mps", p.advance_speed_mps, 0.001, 1.0)
    }

    fn validate_transport(&self, t: &TransportSpec) -> Result<(), RangeError> {
        if self.world.shore.is_none() {
            return Err(RangeError::new(
                "transport",
                "no shore",
                "a `world.shore` zone to carry the target to",
            ));
        }
        check_range("transport.speed_mps", t.speed_mps, 0.001, 2.0)
    }

    fn check_tagged_target(&self, field: &str, name: &str) -> Result<(), RangeError> {
        let names: Vec<&str> = self.world.targets.iter().map(|x| x.name.as_str()).collect();
        match self.world.targets.iter().find(|t| t.name == name) {
            None => Err(RangeError::new(
                field,
                name,
                format!("a target of world.targets: one of {names:?}"),
            )),
            Some(t) if t.tags.is_empty() => Err(RangeError::new(
                field,
                name,
                "a target with at least one tag in its `tags`",
            )),
            Some(t) => crate::perception::apriltag::TagFamily::from_str(&t.tags[0].family)
                .map(|_| ())
                .map_err(|e| RangeError::new(field, name, e.to_string())),
        }
    }

    fn check_search(&self, s: &SearchSpec, field: &str) -> Result<(), RangeError> {
        self.check_tagged_target(&format!("{field}.target"), &s.target)?;
        check_range(&format!("{field}.spacing_m"), s.spacing_m, 0.05, 10.0)?;
        check_range(&format!("{field}.extent_m"), s.extent_m, 0.1, 100.0)?;
        check_range(&format!("{field}.speed_mps"), s.speed_mps, 0.001, 2.0)?;
        check_range(&format!("{field}.drift_mps[0]"), s.drift_mps[0], -1.0, 1.0)?;
        check_range(&format!("{field}.drift_mps[1]"), s.drift_mps[1], -1.0, 1.0)
    }

    /// The index of the target named `name`.
    pub fn target_index(&self, name: &str) -> Option<usize> {
        self.world.targets.iter().position(|t| t.name == name)
    }

    /// Loads and validates a mission file, and the vehicle file it names (relative to the
    /// mission file).
    ///
    /// # Errors
    /// [`ConfigError`] with the file, line and column; for a bad vehicle file,
    /// [`ConfigError::Referenced`] at the `vehicle_file` line, holding the vehicle file's error.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = crate::config::read_text(path)?;
        Self::parse(&text, path)
    }

    /// [`MissionSpec::load`] of a file's `text` already read from `path` (which locates the
    /// vehicle file and names the file in errors).
    ///
    /// # Errors
    /// As [`MissionSpec::load`].
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let spec: Self = crate::config::parse_yaml(text, path)?;
        if let (None, Some(file)) = (&spec.vehicle, &spec.vehicle_file) {
            let dir = path.parent().unwrap_or(Path::new(""));
            VehicleParams::load(&dir.join(file)).map_err(|error| {
                let found = crate::config::locate_field(text, "vehicle_file");
                ConfigError::Referenced {
                    file: path.to_path_buf(),
                    line: found.map(|(l, _)| l),
                    column: found.map(|(_, c)| c),
                    field: "vehicle_file".to_string(),
                    error: Box::new(error),
                }
            })?;
        }
        Ok(spec)
    }

    /// The vehicle: inline, from `vehicle_file` (relative to `mission_dir`), or the paper's.
    ///
    /// # Errors
    /// [`ConfigError`] for an unreadable or invalid vehicle file.
    pub fn resolve_vehicle(&self, mission_dir: &Path) -> Result<VehicleParams, ConfigError> {
        match (&self.vehicle, &self.vehicle_file) {
            (Some(v), _) => Ok(v.clone()),
            (None, Some(f)) => VehicleParams::load(&mission_dir.join(f)),
            (None, None) => Ok(VehicleParams::default()),
        }
    }
}
