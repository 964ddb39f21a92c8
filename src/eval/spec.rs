//! The campaign file: a base mission, the parameters drawn for each trial, the sweep grid,
//! the trial count, the seed and the perception mode, checked at load time.
//!
//! A parameter is addressed by a dotted path into the base mission's YAML
//! (`world.environment.wind.mean_speed_mps`, `start.position_m[0]`,
//! `world.targets[0].tags[0].size_m`) or by one of the friendly names in [`ALIASES`]. A value
//! is written into the mission's YAML tree and the result is read and validated as a
//! [`SimMission`] (the engine's mission and the simulator's scenario), so any mission field can
//! be varied, and a path the mission rejects is an
//! error at the campaign line that names it. Degrees appear only in `_deg` fields, exactly as
//! in missions.

use crate::config::{check_range, locate_field, ConfigError, RangeError, Validate};
use crate::eval::sample::Distribution;
use crate::mission::spec::MissionSpec;
use crate::sim::scenario::SimMission;
use serde::{Deserialize, Serialize};
use serde_yaml::Value;
use std::fmt;
use std::path::{Path, PathBuf};

/// Friendly parameter names: `(name, mission path, what it varies)`.
pub const ALIASES: &[(&str, &str, &str)] = &[
    ("start_x_m", "start.position_m[0]", "start position x, m"),
    ("start_y_m", "start.position_m[1]", "start position y, m"),
    ("start_yaw_deg", "start.yaw_deg", "start heading, degrees"),
    (
        "target_x_m",
        "world.targets[0].position_m[0]",
        "first target's position x, m",
    ),
    (
        "target_y_m",
        "world.targets[0].position_m[1]",
        "first target's position y, m",
    ),
    (
        "target_drift",
        "world.targets[0].leeway_fraction",
        "first target's wind drift (leeway, fraction of the wind speed)",
    ),
    (
        "wind_speed_mps",
        "world.environment.wind.mean_speed_mps",
        "mean wind speed, m/s",
    ),
    (
        "wind_direction_deg",
        "world.environment.wind.direction_deg",
        "direction the wind blows towards, degrees",
    ),
    (
        "wind_gust_mps",
        "world.environment.wind.gust_sigma_mps",
        "gust standard deviation, m/s",
    ),
    (
        "current_speed_mps",
        "world.environment.current.speed_mps",
        "mean current speed, m/s",
    ),
    (
        "current_direction_deg",
        "world.environment.current.direction_deg",
        "direction the current flows towards, degrees",
    ),
    (
        "wave_height_m",
        "world.environment.waves.significant_height_m",
        "significant wave height, m",
    ),
    (
        "wave_period_s",
        "world.environment.waves.peak_period_s",
        "wave peak period, s",
    ),
    (
        "glare_peak_grey",
        "camera.glare.peak_grey",
        "sun glare brightness, grey levels (rendered mode; the mission must have a glare)",
    ),
    (
        "camera_noise",
        "camera.noise_sigma",
        "image sensor noise, grey levels (rendered mode)",
    ),
    (
        "corner_noise_px",
        "perception.model_corner_noise_px",
        "tag corner noise, px (model mode)",
    ),
    (
        "tag_size_m",
        "world.targets[0].tags[0].size_m",
        "first target's tag side, m",
    ),
];

/// The mission path a parameter name stands for: an alias's path, or the name itself.
pub fn resolve_alias(name: &str) -> &str {
    ALIASES
        .iter()
        .find(|(alias, _, _)| *alias == name)
        .map_or(name, |(_, path, _)| path)
}

/// How camera frames are made in every trial (overrides the mission's `perception.mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PerceptionOverride {
    /// Projected tag corners with noise: fast, for large campaigns.
    Model,
    /// Rendered images through the real detector.
    Rendered,
}

impl PerceptionOverride {
    /// The name as written in YAML.
    pub fn name(self) -> &'static str {
        match self {
            Self::Model => "model",
            Self::Rendered => "rendered",
        }
    }
}

/// One randomised parameter: a path (or alias) and exactly one distribution key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// A dotted path into the mission, or an alias from [`ALIASES`].
    pub path: String,
    /// The same value in every trial (any YAML value, for example a list).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fixed: Option<Value>,
    /// Uniform on `[low, high]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uniform: Option<UniformSpec>,
    /// Normal, optionally truncated to `[min, max]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<NormalSpec>,
    /// One of a list of values, optionally weighted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub choice: Option<ChoiceSpec>,
}

/// `uniform: {low, high}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UniformSpec {
    /// Lower bound.
    pub low: f64,
    /// Upper bound.
    pub high: f64,
}

/// `normal: {mean, sd, min?, max?}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalSpec {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub sd: f64,
    /// Lower truncation bound (draws below are redrawn).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Upper truncation bound (draws above are redrawn).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
}

/// `choice: {values, weights?}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChoiceSpec {
    /// The values (any YAML values).
    pub values: Vec<Value>,
    /// Relative weights, one per value (equal when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<Vec<f64>>,
}

/// One swept parameter: a path (or alias) and the values of the grid along it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// A dotted path into the mission, or an alias.
    pub path: String,
    /// The grid values.
    pub values: Vec<Value>,
}

/// A whole campaign file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignSpec {
    /// Name, used in reports.
    pub name: String,
    /// The base mission file, relative to the campaign file.
    pub mission: PathBuf,
    /// Trials per sweep point (or in all, without a sweep).
    pub trials: u64,
    /// The campaign seed: trial `i`'s seed and draws derive from it and `i` only.
    #[serde(default)]
    pub seed: u64,
    /// Perception mode of every trial (the mission's when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perception: Option<PerceptionOverride>,
    /// Parameters drawn anew for each trial.
    #[serde(default)]
    pub parameters: Vec<ParameterSpec>,
    /// A grid over one or two parameters; each point is a sub-campaign of `trials` trials.
    #[serde(default)]
    pub sweep: Vec<SweepSpec>,
}

/// Most trials per point a campaign may ask for, and most in all.
pub const MAX_TRIALS: u64 = 10_000_000;

/// Most sweep points a campaign may have.
pub const MAX_SWEEP_POINTS: u64 = 10_000;

impl Validate for CampaignSpec {
    fn validate(&self) -> Result<(), RangeError> {
        if self.name.trim().is_empty() {
            return Err(RangeError::new("name", "\"\"", "a non-empty name"));
        }
        crate::config::check_file_name("name", &self.name)?;
        check_range("trials", self.trials as f64, 1.0, MAX_TRIALS as f64)?;
        let mut seen: Vec<&str> = Vec::new();
        for (k, p) in self.parameters.iter().enumerate() {
            let field = format!("parameters[{k}]");
            p.distribution()
                .map_err(|e| e.within(&field))?
                .validate()
                .map_err(|e| e.within(&field))?;
            let path = resolve_alias(&p.path);
            if seen.contains(&path) {
                return Err(RangeError::new(
                    format!("{field}.path"),
                    &p.path,
                    "a path not already varied by another parameter",
                ));
            }
            seen.push(path);
        }
        if self.sweep.len() > 2 {
            return Err(RangeError::new(
                "sweep",
                format!("{} parameters", self.sweep.len()),
                "a grid over one or two parameters",
            ));
        }
        for (k, s) in self.sweep.iter().enumerate() {
            let field = format!("sweep[{k}]");
            if s.values.is_empty() {
                return Err(RangeError::new(
                    format!("{field}.values"),
                    "[]",
                    "at least one value",
                ));
            }
            let path = resolve_alias(&s.path);
            if seen.contains(&path) {
                return Err(RangeError::new(
                    format!("{field}.path"),
                    &s.path,
                    "a path not also drawn under `parameters` or swept twice",
                ));
            }
            seen.push(path);
        }
        check_total(self.sweep_point_count(), self.trials)
    }
}

impl CampaignSpec {
    /// The number of sweep points: the product of the sweeps' value counts (1 without a
    /// sweep), saturating.
    pub fn sweep_point_count(&self) -> u64 {
        self.sweep
            .iter()
            .fold(1u64, |n, s| n.saturating_mul(s.values.len() as u64))
    }
}

/// Checks a campaign's size: at most [`MAX_SWEEP_POINTS`] sweep points and
/// [`MAX_TRIALS`] trials in all (every trial is listed before any runs).
///
/// # Errors
/// A [`RangeError`] at `sweep` or `trials`.
pub fn check_total(points: u64, trials: u64) -> Result<(), RangeError> {
    if points > MAX_SWEEP_POINTS {
        return Err(RangeError::new(
            "sweep",
            format!("{points} points"),
            format!("at most {MAX_SWEEP_POINTS} sweep points (the product of the value counts)"),
        ));
    }
    if points.saturating_mul(trials) > MAX_TRIALS {
        return Err(RangeError::new(
            "trials",
            format!("{trials} per point at {points} points"),
            format!("at most {MAX_TRIALS} trials in all; run fewer per point or shard the sweep"),
        ));
    }
    Ok(())
}

impl ParameterSpec {
    /// The parameter's distribution.
    ///
    /// # Errors
    /// A [`RangeError`] when none or more than one distribution key is given.
    pub fn distribution(&self) -> Result<Distribution, RangeError> {
        let mut found = Vec::new();
        if let Some(v) = &self.fixed {
            found.push(("fixed", Distribution::Fixed(v.clone())));
        }
        if let Some(u) = self.uniform {
            found.push((
                "uniform",
                Distribution::Uniform {
                    low: u.low,
                    high: u.high,
                },
            ));
        }
        if let Some(n) = self.normal {
            found.push((
                "normal",
                Distribution::Normal {
                    mean: n.mean,
                    sd: n.sd,
                    min: n.min,
                    max: n.max,
                },
            ));
        }
        if let Some(c) = &self.choice {
            found.push((
                "choice",
                Distribution::Choice {
                    values: c.values.clone(),
                    weights: c.weights.clone(),
                },
            ));
        }
        match found.len() {
            1 => Ok(found.remove(0).1),
            0 => Err(RangeError::new(
                "path",
                &self.path,
                "one distribution key beside `path`: `fixed`, `uniform: {low, high}`, \
                 `normal: {mean, sd}` or `choice: {values}`",
            )),
            _ => Err(RangeError::new(
                found[1].0,
                format!(
                    "both `{}` and `{}`",
                    found[0].0,
                    found
                        .iter()
                        .skip(1)
                        .map(|f| f.0)
                        .collect::<Vec<_>>()
                        .join("`, `")
                ),
                "exactly one distribution key per parameter",
            )),
        }
    }
}

/// A segment of a parameter path: a mapping key or a list index.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Segment {
    Key(String),
    Index(usize),
}

impl fmt::Display for Segment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Key(k) => write!(f, "{k}"),
            Self::Index(i) => write!(f, "[{i}]"),
        }
    }
}

/// Splits `a.b[2][0].c` into segments.
fn parse_path(path: &str) -> Result<Vec<Segment>, String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        let valid_key =
            !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !valid_key {
            return Err(format!(
                "`{part}` is not a field name: write a dotted path such as \
                 `world.environment.wind.mean_speed_mps` or `start.position_m[0]`"
            ));
        }
        out.push(Segment::Key(name.to_string()));
        while !rest.is_empty() {
            let index = rest
                .strip_prefix('[')
                .and_then(|r| r.split_once(']'))
                .and_then(|(n, tail)| n.parse::<usize>().ok().map(|n| (n, tail)));
            let Some((n, tail)) = index else {
                return Err(format!(
                    "`{part}`: an index is written `[n]` with n a whole number from 0"
                ));
            };
            out.push(Segment::Index(n));
            rest = tail;
        }
    }
    Ok(out)
}

/// Writes `value` at `path` in a mission's YAML tree. Missing mapping keys are created (the
/// mission then rejects a misspelt one as an unknown field); list indices must exist.
///
/// # Errors
/// A message saying which part of the path does not fit the mission.
pub fn set_path(root: &mut Value, path: &str, value: Value) -> Result<(), String> {
    let segments = parse_path(path)?;
    let mut node = root;
    let mut walked = String::new();
    for seg in &segments {
        node = match seg {
            Segment::Key(k) => {
                if node.is_null() {
                    *node = Value::Mapping(serde_yaml::Mapping::new());
                }
                let Value::Mapping(map) = node else {
                    return Err(format!(
                        "`{walked}` is not a mapping, so it has no field `{k}`"
                    ));
                };
                map.entry(Value::String(k.clone())).or_insert(Value::Null)
            }
            Segment::Index(i) => {
                let Value::Sequence(items) = node else {
                    return Err(format!("`{walked}` is not a list, so it has no item [{i}]"));
                };
                let len = items.len();
                items.get_mut(*i).ok_or_else(|| {
                    format!(
                        "`{walked}` has {len} items, so [{i}] is past its end (items count from 0)"
                    )
                })?
            }
        };
        if matches!(seg, Segment::Key(_)) && !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(&seg.to_string());
    }
    *node = value;
    Ok(())
}

/// An error loading a campaign.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// The campaign file itself is unreadable, malformed or out of range.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The base mission file could not be loaded.
    #[error("{}:{}: `mission`: {error}", file.display(), loc(*line))]
    Mission {
        /// The campaign file.
        file: PathBuf,
        /// Line of the `mission` key.
        line: Option<usize>,
        /// The mission's own error (naming the mission file).
        error: Box<ConfigError>,
    },
    /// A parameter or sweep path does not fit the mission, or its value is rejected.
    #[error("{}:{}: `{field}` (`{path}`): {message}", file.display(), loc(*line))]
    Parameter {
        /// The campaign file.
        file: PathBuf,
        /// Line of the parameter's entry.
        line: Option<usize>,
        /// The campaign field, for example `parameters[2].path`.
        field: String,
        /// The parameter's path as written.
        path: String,
        /// What is wrong and how to fix it.
        message: String,
    },
}

fn loc(line: Option<usize>) -> String {
    line.map_or_else(|| "(whole file)".to_string(), |l| l.to_string())
}

/// A loaded campaign: the checked spec, the base mission's YAML tree and where things are.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The campaign as written.
    pub spec: CampaignSpec,
    /// The campaign file.
    pub file: PathBuf,
    /// The base mission's YAML tree, with the perception override applied.
    pub base: Value,
    /// The base mission file.
    pub mission_file: PathBuf,
    /// The directory relative paths in the mission resolve against.
    pub mission_dir: PathBuf,
    /// Each parameter's distribution, in campaign order.
    pub distributions: Vec<Distribution>,
}

/// Reads a mission document as a YAML tree, and checks it as a [`SimMission`].
fn load_mission(path: &Path) -> Result<Value, ConfigError> {
    SimMission::load(path)?;
    let text = crate::config::read_text(path)?;
    serde_yaml::from_str(&text).map_err(|e| ConfigError::Parse {
        file: path.to_path_buf(),
        line: e.location().map(|l| l.line()),
        column: e.location().map(|l| l.column()),
        message: e.to_string(),
    })
}

/// Reads a mutated mission tree as a checked mission and simulator scenario.
///
/// # Errors
/// serde's message (unknown field, wrong type) or the range error.
pub fn mission_from_value(value: &Value) -> Result<SimMission, String> {
    SimMission::from_value(value)
}

impl Campaign {
    /// Loads a campaign file and its base mission, and checks that every parameter and sweep
    /// value fits the mission: each representative value (bounds, mean, every choice and grid
    /// value) is written into the mission and the result validated.
    ///
    /// # Errors
    /// [`CampaignError`] naming the campaign file, the line and the field.
    pub fn load(file: &Path) -> Result<Self, CampaignError> {
        let text = crate::config::read_text(file)?;
        let spec: CampaignSpec = crate::config::parse_yaml(&text, file)?;
        let dir = file.parent().unwrap_or(Path::new(""));
        let mission_file = dir.join(&spec.mission);
        let mut base = load_mission(&mission_file).map_err(|error| CampaignError::Mission {
            file: file.to_path_buf(),
            line: locate_field(&text, "mission").map(|(l, _)| l),
            error: Box::new(error),
        })?;
        let mission_dir = mission_file
            .parent()
            .map(Path::to_path_buf)
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or_else(|| PathBuf::from("."));
        if let Some(mode) = spec.perception {
            set_path(
                &mut base,
                "perception.mode",
                Value::String(mode.name().into()),
            )
            .map_err(|message| CampaignError::Parameter {
                file: file.to_path_buf(),
                line: locate_field(&text, "perception").map(|(l, _)| l),
                field: "perception".into(),
                path: "perception.mode".into(),
                message,
            })?;
        }
        let distributions = spec
            .parameters
            .iter()
            .map(ParameterSpec::distribution)
            .collect::<Result<Vec<_>, _>>()
            .map_err(|error| ConfigError::Range {
                file: file.to_path_buf(),
                line: None,
                column: None,
                error: Box::new(error),
            })?;
        let campaign = Self {
            spec,
            file: file.to_path_buf(),
            base,
            mission_file,
            mission_dir,
            distributions,
        };
        campaign.check_paths(&text)?;
        Ok(campaign)
    }

    fn check_paths(&self, text: &str) -> Result<(), CampaignError> {
        let err = |field: String, path: &str, message: String| {
            let line = locate_field(text, &field).map(|(l, _)| l);
            CampaignError::Parameter {
                file: self.file.clone(),
                line,
                field,
                path: path.to_string(),
                message,
            }
        };
        let check = |path: &str, value: Value| -> Result<(), String> {
            let mut tree = self.base.clone();
            set_path(&mut tree, resolve_alias(path), value.clone())?;
            mission_from_value(&tree).map(|_| ()).map_err(|e| {
                format!(
                    "the mission rejects {}: {e}",
                    serde_json::to_string(&value).unwrap_or_default()
                )
            })
        };
        for (k, (p, d)) in self
            .spec
            .parameters
            .iter()
            .zip(&self.distributions)
            .enumerate()
        {
            for v in d.representatives() {
                check(&p.path, v).map_err(|m| err(format!("parameters[{k}].path"), &p.path, m))?;
            }
        }
        for (k, s) in self.spec.sweep.iter().enumerate() {
            for (j, v) in s.values.iter().enumerate() {
                check(&s.path, v.clone())
                    .map_err(|m| err(format!("sweep[{k}].values[{j}]"), &s.path, m))?;
            }
        }
        Ok(())
    }

    /// The sweep grid: each point's values, one per swept parameter, row-major (the last
    /// swept parameter varies fastest). One empty point without a sweep.
    pub fn sweep_points(&self) -> Vec<Vec<Value>> {
        let mut points: Vec<Vec<Value>> = vec![Vec::new()];
        for s in &self.spec.sweep {
            points = points
                .into_iter()
                .flat_map(|p| {
                    s.values.iter().map(move |v| {
                        let mut q = p.clone();
                        q.push(v.clone());
                        q
                    })
                })
                .collect();
        }
        points
    }

    /// A fingerprint of everything that decides the trials' results (campaign minus its
    /// trial count, the base mission, and the vehicle it resolves to, so that an edited
    /// `vehicle_file` counts as a change): FNV-1a 64 of their canonical JSON, in hex.
    pub fn hash(&self) -> String {
        let mut spec = self.spec.clone();
        spec.trials = 0;
        // The base mission was checked when the campaign loaded; a vehicle file that has
        // become unreadable since then hashes as absent, and the trials report it.
        let vehicle = serde_yaml::from_value::<MissionSpec>(self.base.clone())
            .ok()
            .and_then(|m| m.resolve_vehicle(&self.mission_dir).ok());
        let text = serde_json::to_string(&(&spec, &self.base, &vehicle)).unwrap_or_default();
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        format!("{h:016x}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree(text: &str) -> Value {
        serde_yaml::from_str(text).unwrap()
    }

    #[test]
    fn set_path_writes_nested_keys_and_indices() {
        let mut t = tree("a:\n  b: [1, 2]\n  c: {d: 3}\n");
        set_path(&mut t, "a.b[1]", Value::from(5)).unwrap();
        set_path(&mut t, "a.c.d", Value::from(4)).unwrap();
        set_path(&mut t, "a.new.x", Value::from(6)).unwrap();
        assert_eq!(t, tree("a:\n  b: [1, 5]\n  c: {d: 4}\n  new: {x: 6}\n"));
    }

    #[test]
    fn set_path_explains_what_does_not_fit() {
        let mut t = tree("a:\n  b: [1, 2]\n  c: 3\n");
        let e = set_path(&mut t, "a.b[2]", Value::from(0)).unwrap_err();
        assert!(e.contains("`a.b` has 2 items"), "{e}");
        let e = set_path(&mut t, "a.c.d", Value::from(0)).unwrap_err();
        assert!(e.contains("`a.c` is not a mapping"), "{e}");
        let e = set_path(&mut t, "a.c[0]", Value::from(0)).unwrap_err();
        assert!(e.contains("`a.c` is not a list"), "{e}");
        let e = set_path(&mut t, "a..c", Value::from(0)).unwrap_err();
        assert!(e.contains("not a field name"), "{e}");
        let e = set_path(&mut t, "a.b[x]", Value::from(0)).unwrap_err();
        assert!(e.contains("index"), "{e}");
    }

    #[test]
    fn every_alias_names_a_mission_path_that_parses() {
        for (name, path, _) in ALIASES {
            assert_eq!(resolve_alias(name), *path);
            assert!(parse_path(path).is_ok(), "{name}: {path}");
        }
        assert_eq!(resolve_alias("start.yaw_deg"), "start.yaw_deg");
    }
}
