//! Loading YAML configuration files with errors that point at the file, line and column.
//!
//! Every YAML input of the engine (vehicles, and later missions and campaigns) goes through
//! [`load_yaml`]: serde's own errors keep their line and column, and range checks
//! ([`Validate`]) name a dotted field path that [`locate_field`] maps back to the line where
//! the field stands. Unknown fields are rejected by `#[serde(deny_unknown_fields)]` on every
//! configuration type.

use serde::de::DeserializeOwned;
use std::fmt;
use std::path::{Path, PathBuf};

/// A value outside its allowed range, found after parsing.
#[derive(Debug, Clone, PartialEq)]
pub struct RangeError {
    /// Dotted path of the field, for example `thruster.max_forward_n`.
    pub field: String,
    /// The offending value, as written.
    pub value: String,
    /// What would be accepted, for example `a number in (0, 100]`.
    pub expected: String,
}

impl RangeError {
    /// Builds a range error.
    pub fn new(
        field: impl Into<String>,
        value: impl fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        Self {
            field: field.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }

    /// Prefixes the field path with `parent.`, for nested structs.
    pub fn within(mut self, parent: &str) -> Self {
        if !parent.is_empty() {
            self.field = format!("{parent}.{}", self.field);
        }
        self
    }
}

impl fmt::Display for RangeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "`{}` = {}: expected {}",
            self.field, self.value, self.expected
        )
    }
}

impl std::error::Error for RangeError {}

/// Range checks run after a configuration has been parsed.
pub trait Validate {
    /// Checks every field; the first violation is returned with its dotted field path.
    ///
    /// # Errors
    /// A [`RangeError`] naming the field, the value and what is expected.
    fn validate(&self) -> Result<(), RangeError>;
}

/// Checks that `name` can be one component of an output folder's name: not empty, no path
/// separator, no `..`, no leading `.`, no control character (a mission or campaign named
/// `../x` or `/tmp/x` would write its report outside `runs/`).
///
/// # Errors
/// A [`RangeError`] for `field` naming the fix.
pub fn check_file_name(field: &str, name: &str) -> Result<(), RangeError> {
    let bad = name.trim().is_empty()
        || name.starts_with('.')
        || name.contains(['/', '\\', ':'])
        || name.contains("..")
        || name.chars().any(char::is_control);
    if bad {
        Err(RangeError::new(
            field,
            format!("{name:?}"),
            "a plain name for the output folder: no `/`, `\\`, `:` or `..`, not starting \
             with `.`, no control characters",
        ))
    } else {
        Ok(())
    }
}

/// Most worker threads per core that a campaign (`--jobs`) or a replay (`--threads`) may
/// start: beyond that a thread only adds contention and memory.
pub const MAX_WORKERS_PER_CORE: usize = 8;

/// The worker threads to start when `requested` (0: one per core) were asked for by `option`
/// and there are `items` pieces of work: never more than the items (and at least one).
///
/// # Errors
/// A [`RangeError`] for `option` when `requested` is above [`MAX_WORKERS_PER_CORE`] per core.
pub fn worker_count(option: &str, requested: usize, items: usize) -> Result<usize, RangeError> {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    let cap = MAX_WORKERS_PER_CORE * cores;
    if requested > cap {
        return Err(RangeError::new(
            option,
            requested,
            format!(
                "at most {cap} worker threads ({MAX_WORKERS_PER_CORE} per core on these \
                 {cores}), or 0 for one per core"
            ),
        ));
    }
    // 0: rayon's own default (`RAYON_NUM_THREADS`, else one per core).
    let wanted = if requested == 0 {
        rayon::current_num_threads()
    } else {
        requested
    };
    Ok(wanted.min(items).max(1))
}

/// The most names [`name_list`] writes out.
pub const LISTED_NAMES: usize = 12;

/// `one of ["a", "b"]` for a message, with at most [`LISTED_NAMES`] names written out and the
/// count of the rest, so a file of 100,000 steps gives a short message.
pub fn name_list(names: &[&str]) -> String {
    if names.len() <= LISTED_NAMES {
        return format!("one of {names:?}");
    }
    let shown = format!("{:?}", &names[..LISTED_NAMES]);
    format!(
        "one of {} ... and {} more]",
        shown.trim_end_matches(']'),
        names.len() - LISTED_NAMES
    )
}

/// A number as messages show it: as written for everyday magnitudes, in exponent form beyond
/// them (`-1e300`, not three hundred digits).
pub fn number(x: f64) -> String {
    if x.is_finite() && x != 0.0 && !(1e-6..1e15).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Checks that `value` lies in the closed interval `[lo, hi]` and is finite.
///
/// # Errors
/// A [`RangeError`] for `field` otherwise.
pub fn check_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), RangeError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(RangeError::new(
            field,
            number(value),
            format!("a number in [{}, {}]", number(lo), number(hi)),
        ))
    }
}

/// Checks that `value` is finite and strictly positive.
///
/// # Errors
/// A [`RangeError`] for `field` otherwise.
pub fn check_positive(field: &str, value: f64) -> Result<(), RangeError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(RangeError::new(field, number(value), "a finite number > 0"))
    }
}

/// Checks that `value` is finite and not negative.
///
/// # Errors
/// A [`RangeError`] for `field` otherwise.
pub fn check_non_negative(field: &str, value: f64) -> Result<(), RangeError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(RangeError::new(
            field,
            number(value),
            "a finite number >= 0",
        ))
    }
}

/// An error loading a configuration file.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{}: cannot read the file: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The YAML is malformed, has an unknown field or a value of the wrong type.
    #[error("{}:{}: {message}", file.display(), location(*line, *column))]
    Parse {
        /// The file.
        file: PathBuf,
        /// 1-based line, when known.
        line: Option<usize>,
        /// 1-based column, when known.
        column: Option<usize>,
        /// serde's message: what was found and what was expected.
        message: String,
    },
    /// A value is out of its range.
    #[error("{}:{}: {error}", file.display(), location(*line, *column))]
    Range {
        /// The file.
        file: PathBuf,
        /// 1-based line of the field, when it could be found.
        line: Option<usize>,
        /// 1-based column of the field, when it could be found.
        column: Option<usize>,
        /// The field, value and expected range.
        error: Box<RangeError>,
    },
    /// A file named by a field of this one (for example a mission's `vehicle_file`) could
    /// not be loaded; the location is that of the field.
    #[error("{}:{}: `{field}`: {error}", file.display(), location(*line, *column))]
    Referenced {
        /// The file holding the field.
        file: PathBuf,
        /// 1-based line of the field, when it could be found.
        line: Option<usize>,
        /// 1-based column of the field, when it could be found.
        column: Option<usize>,
        /// The field naming the other file.
        field: String,
        /// The error loading the other file (which names that file).
        error: Box<ConfigError>,
    },
}

fn location(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!("{l}:{c}"),
        (Some(l), None) => format!("{l}"),
        _ => "(whole file)".to_string(),
    }
}

/// Reads and validates a YAML configuration file.
///
/// # Errors
/// [`ConfigError`] naming the file, and the line and column where known.
pub fn load_yaml<T: DeserializeOwned + Validate>(path: &Path) -> Result<T, ConfigError> {
    parse_yaml(&read_text(path)?, path)
}

/// Reads a configuration file as UTF-8 text.
///
/// # Errors
/// [`ConfigError::Io`] when it cannot be read; [`ConfigError::Parse`] with the line and
/// column of the first byte that is not UTF-8.
pub fn read_text(path: &Path) -> Result<String, ConfigError> {
    let bytes = read_capped(path, MAX_CONFIG_FILE_BYTES).map_err(|e| match e {
        CappedReadError::Io(source) => ConfigError::Io {
            file: path.to_path_buf(),
            source,
        },
        CappedReadError::TooLarge { limit } => ConfigError::Parse {
            file: path.to_path_buf(),
            line: None,
            column: None,
            message: format!(
                "the file is larger than the {} a configuration file may be (a mission of \
                 100,000 steps is 11 MB); split the work into several files",
                byte_size(limit)
            ),
        },
    })?;
    // A byte-order mark (some Windows editors write one) is not part of the YAML.
    let bytes = match bytes.strip_prefix(b"\xEF\xBB\xBF") {
        Some(rest) => rest.to_vec(),
        None => bytes,
    };
    String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let at = e.utf8_error().valid_up_to();
        let before = &bytes[..at];
        let line = before.iter().filter(|b| **b == b'\n').count() + 1;
        let line_start = before
            .iter()
            .rposition(|b| *b == b'\n')
            .map_or(0, |i| i + 1);
        // The column in characters, as YAML errors count them.
        let column = String::from_utf8_lossy(&before[line_start..])
            .chars()
            .count()
            + 1;
        ConfigError::Parse {
            file: path.to_path_buf(),
            line: Some(line),
            column: Some(column),
            message: format!(
                "byte 0x{:02X} is not UTF-8 text: save the file as UTF-8",
                bytes[at]
            ),
        }
    })
}

/// The longest parser message passed on, in characters: serde quotes the value it found,
/// which may be a 10 MB literal.
pub const MAX_MESSAGE_CHARS: usize = 400;

/// `message` cut to [`MAX_MESSAGE_CHARS`], saying how much was left out.
pub fn shortened(message: &str) -> String {
    match message.char_indices().nth(MAX_MESSAGE_CHARS) {
        None => message.to_string(),
        Some((cut, _)) => format!(
            "{} ... ({} more characters)",
            &message[..cut],
            message[cut..].chars().count()
        ),
    }
}

/// The largest configuration file (mission, campaign, vehicle, camera, sidecar) read: 16 MiB.
pub const MAX_CONFIG_FILE_BYTES: u64 = 16 << 20;

/// The deepest nesting of flow collections (`[..]`, `{..}`) a YAML input may have. QuadBoat's
/// inputs nest two or three deep; the YAML parser's time grows with the square of the depth.
pub const MAX_FLOW_NESTING: usize = 64;

/// Why [`read_capped`] read nothing.
#[derive(Debug)]
pub enum CappedReadError {
    /// The file could not be opened or read.
    Io(std::io::Error),
    /// The file is longer than the limit, in bytes.
    TooLarge {
        /// The limit that was passed.
        limit: u64,
    },
}

/// Reads a whole file of at most `limit` bytes, refusing a longer one before reading it (and
/// a file that grows past the limit while read).
///
/// # Errors
/// [`CappedReadError`].
pub fn read_capped(path: &Path, limit: u64) -> Result<Vec<u8>, CappedReadError> {
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(CappedReadError::Io)?;
    let len = file.metadata().map_err(CappedReadError::Io)?.len();
    if len > limit {
        return Err(CappedReadError::TooLarge { limit });
    }
    let mut bytes = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(CappedReadError::Io)?;
    if bytes.len() as u64 > limit {
        return Err(CappedReadError::TooLarge { limit });
    }
    Ok(bytes)
}

/// A byte count as messages show it: `16 MiB`, `4 GiB`, `512 bytes`.
pub fn byte_size(bytes: u64) -> String {
    const UNITS: [(u64, &str); 3] = [(1 << 30, "GiB"), (1 << 20, "MiB"), (1 << 10, "KiB")];
    UNITS
        .iter()
        .find(|(unit, _)| bytes >= *unit && bytes.is_multiple_of(*unit))
        .map_or_else(
            || format!("{bytes} bytes"),
            |(unit, name)| format!("{} {name}", bytes / unit),
        )
}

/// The 1-based line and column where flow collections first nest deeper than
/// [`MAX_FLOW_NESTING`], with the message; `None` for text within the bound. The scan is
/// linear and skips comments and quoted scalars; brackets in block scalars count, which can
/// only refuse a file that has 64 of them open at once.
pub fn flow_nesting_error(text: &str) -> Option<(usize, usize, String)> {
    #[derive(PartialEq)]
    enum Quote {
        None,
        Single,
        Double,
    }
    let mut quote = Quote::None;
    let mut depth = 0usize;
    for (index, line) in text.lines().enumerate() {
        let mut previous: Option<char> = None;
        let mut escaped = false;
        for (column, c) in line.chars().enumerate() {
            let at_scalar_start =
                previous.is_none_or(|p| p.is_whitespace() || "[{,:-?".contains(p));
            match quote {
                Quote::Double if escaped => escaped = false,
                Quote::Double if c == '\\' => escaped = true,
                Quote::Double if c == '"' => quote = Quote::None,
                Quote::Single if c == '\'' => quote = Quote::None,
                Quote::Double | Quote::Single => {}
                Quote::None => match c {
                    '#' if previous.is_none_or(char::is_whitespace) => break,
                    '"' if at_scalar_start => quote = Quote::Double,
                    '\'' if at_scalar_start => quote = Quote::Single,
                    '[' | '{' => {
                        depth += 1;
                        if depth > MAX_FLOW_NESTING {
                            return Some((
                                index + 1,
                                column + 1,
                                format!(
                                    "flow collections (`[..]`, `{{..}}`) nest more than \
                                     {MAX_FLOW_NESTING} deep here; no QuadBoat input nests more \
                                     than a few levels: flatten it"
                                ),
                            ));
                        }
                    }
                    ']' | '}' => depth = depth.saturating_sub(1),
                    _ => {}
                },
            }
            previous = Some(c);
        }
    }
    None
}

/// Parses and validates YAML text; `origin` names the source in errors.
///
/// # Errors
/// [`ConfigError::Parse`] or [`ConfigError::Range`].
pub fn parse_yaml<T: DeserializeOwned + Validate>(
    text: &str,
    origin: &Path,
) -> Result<T, ConfigError> {
    if let Some((line, column, message)) = flow_nesting_error(text) {
        return Err(ConfigError::Parse {
            file: origin.to_path_buf(),
            line: Some(line),
            column: Some(column),
            message,
        });
    }
    let value: T = serde_yaml::from_str(text).map_err(|e| {
        let loc = e.location();
        ConfigError::Parse {
            file: origin.to_path_buf(),
            line: loc.as_ref().map(|l| l.line()),
            column: loc.as_ref().map(|l| l.column()),
            message: shortened(&e.to_string()),
        }
    })?;
    let checked = non_finite_error(text).map_or_else(|| value.validate(), Err);
    checked.map_err(|error| ConfigError::range_in(text, origin, error))?;
    Ok(value)
}

impl ConfigError {
    /// A [`ConfigError::Range`] of `error`, at its field's line and column in `text` (read
    /// from `origin`).
    pub fn range_in(text: &str, origin: &Path, error: RangeError) -> Self {
        let found = locate_field(text, &error.field);
        Self::Range {
            file: origin.to_path_buf(),
            line: found.map(|(l, _)| l),
            column: found.map(|(_, c)| c),
            error: Box::new(error),
        }
    }
}

/// The first number of a YAML tree that is not finite (`.nan`, `.inf`; a literal too large
/// for a double, such as `1e999`, is a string to YAML and a type error to the field), as its
/// field path in the form [`locate_field`] takes
/// (`steps[0].approach.point_m[1]`) and its value. Every number of every input goes through
/// this before it is used: no range check has to remember that NaN fails every comparison.
pub fn first_non_finite(value: &serde_yaml::Value) -> Option<(String, f64)> {
    use serde_yaml::Value;
    match value {
        Value::Number(n) => n
            .as_f64()
            .filter(|x| !x.is_finite())
            .map(|x| (String::new(), x)),
        Value::Sequence(items) => items.iter().enumerate().find_map(|(i, v)| {
            first_non_finite(v).map(|(path, x)| (format!("[{i}]{}", dotted(&path)), x))
        }),
        Value::Mapping(map) => map.iter().find_map(|(k, v)| {
            let key = key_text(k);
            first_non_finite(v).map(|(path, x)| (format!("{key}{}", dotted(&path)), x))
        }),
        Value::Tagged(t) => first_non_finite(&t.value),
        _ => None,
    }
}

/// A mapping key as a field path names it.
fn key_text(key: &serde_yaml::Value) -> String {
    match key {
        serde_yaml::Value::String(s) => s.clone(),
        other => serde_yaml::to_string(other)
            .unwrap_or_default()
            .trim()
            .to_string(),
    }
}

/// A sub-path as it follows a key: `.b`, `[0]`, or nothing.
fn dotted(path: &str) -> String {
    if path.is_empty() || path.starts_with('[') {
        path.to_string()
    } else {
        format!(".{path}")
    }
}

/// The largest length any field may hold, m: 100 km. Every number under a key ending in
/// `_m` (positions, sizes, offsets, waypoints) is checked against it.
pub const MAX_LENGTH_M: f64 = 1e5;

/// The largest angle any field may hold, degrees: 100 turns. Every number under a key ending
/// in `_deg` is checked against it.
pub const MAX_ANGLE_DEG: f64 = 36_000.0;

/// The bound a key's unit suffix puts on the numbers under it.
fn unit_bound(key: &str) -> Option<(f64, &'static str)> {
    if key.ends_with("_m") {
        Some((MAX_LENGTH_M, "a length within 100 km (|x| <= 1e5 m)"))
    } else if key.ends_with("_deg") {
        Some((
            MAX_ANGLE_DEG,
            "an angle within 100 turns (|x| <= 36000 deg)",
        ))
    } else {
        None
    }
}

/// The first number of a YAML tree beyond the bound of its field's unit ([`MAX_LENGTH_M`]
/// under `*_m` keys, [`MAX_ANGLE_DEG`] under `*_deg` keys), as its field path, value and
/// what is expected: a length of 1e300 m is finite but no place a vehicle can reach.
pub fn first_out_of_bounds(value: &serde_yaml::Value) -> Option<(String, f64, &'static str)> {
    out_of_bounds_under(value, None)
}

fn out_of_bounds_under(
    value: &serde_yaml::Value,
    bound: Option<(f64, &'static str)>,
) -> Option<(String, f64, &'static str)> {
    use serde_yaml::Value;
    match value {
        Value::Number(n) => {
            let (limit, expected) = bound?;
            n.as_f64()
                .filter(|x| x.abs() > limit)
                .map(|x| (String::new(), x, expected))
        }
        Value::Sequence(items) => items.iter().enumerate().find_map(|(i, v)| {
            out_of_bounds_under(v, bound)
                .map(|(path, x, e)| (format!("[{i}]{}", dotted(&path)), x, e))
        }),
        Value::Mapping(map) => map.iter().find_map(|(k, v)| {
            let key = key_text(k);
            out_of_bounds_under(v, unit_bound(&key).or(bound))
                .map(|(path, x, e)| (format!("{key}{}", dotted(&path)), x, e))
        }),
        Value::Tagged(t) => out_of_bounds_under(&t.value, bound),
        _ => None,
    }
}

/// The range error of the first number of a YAML document that is not finite, or is beyond
/// the bound of its unit ([`first_out_of_bounds`]), if any.
pub fn number_error_in(value: &serde_yaml::Value) -> Option<RangeError> {
    if let Some((path, x)) = first_non_finite(value) {
        return Some(RangeError::new(
            path,
            x,
            "a finite number (no .nan or .inf)",
        ));
    }
    first_out_of_bounds(value).map(|(path, x, expected)| RangeError::new(path, number(x), expected))
}

fn non_finite_error(text: &str) -> Option<RangeError> {
    let value: serde_yaml::Value = serde_yaml::from_str(text).ok()?;
    number_error_in(&value)
}

/// One meaningful line of block-style YAML, for [`locate_field`].
struct YamlLine {
    /// 1-based line number.
    number: usize,
    /// Column of the first character (0-based).
    indent: usize,
    /// The line starts a list item (`- `).
    dash: bool,
    /// The mapping key on the line, if any (after a `- `).
    key: Option<String>,
    /// Column where the key (or the item's content) starts (0-based).
    content_col: usize,
}

fn yaml_lines(text: &str) -> Vec<YamlLine> {
    let mut out = Vec::new();
    for (index, raw) in text.lines().enumerate() {
        let line = raw.split(" #").next().unwrap_or(raw);
        let trimmed = line.trim_start();
        if trimmed.is_empty() || trimmed.starts_with('#') || trimmed.starts_with("---") {
            continue;
        }
        let indent = line.len() - trimmed.len();
        let (dash, content) = match trimmed.strip_prefix("- ") {
            Some(rest) => (true, rest.trim_start()),
            None => (trimmed == "-", trimmed),
        };
        let content_col = indent + (trimmed.len() - content.len());
        let key = content
            .split_once(':')
            .filter(|(k, v)| {
                !k.contains(['[', '{', '"', '\'']) || v.is_empty() || k.starts_with('"')
            })
            .map(|(k, _)| k.trim().trim_matches('"').to_string());
        out.push(YamlLine {
            number: index + 1,
            indent,
            dash,
            key,
            content_col,
        });
    }
    out
}

/// Parses `name[3]` into `("name", Some(3))`.
fn split_index(segment: &str) -> (&str, Option<usize>) {
    match segment.split_once('[') {
        Some((name, rest)) => (name, rest.trim_end_matches(']').parse().ok()),
        None => (segment, None),
    }
}

fn locate_in(
    lines: &[YamlLine],
    range: std::ops::Range<usize>,
    parent_col: Option<usize>,
    segments: &[&str],
) -> Option<(usize, usize)> {
    let (name, index) = split_index(segments.first()?);
    let found = range.clone().find(|&i| {
        lines[i].key.as_deref() == Some(name) && parent_col.is_none_or(|p| lines[i].content_col > p)
    })?;
    let key = &lines[found];
    let here = (key.number, key.content_col + 1);
    let block_end = (found + 1..range.end)
        .find(|&j| {
            lines[j].content_col <= key.content_col
                && !(lines[j].dash && lines[j].indent >= key.content_col)
        })
        .unwrap_or(range.end);
    let block = found + 1..block_end;
    let rest = &segments[1..];
    match index {
        None if rest.is_empty() => Some(here),
        None => locate_in(lines, block, Some(key.content_col), rest).or(Some(here)),
        Some(k) => {
            let dash_indent = block
                .clone()
                .filter(|&j| lines[j].dash)
                .map(|j| lines[j].indent)
                .min();
            let Some(d) = dash_indent else {
                return Some(here);
            };
            let items: Vec<usize> = block
                .clone()
                .filter(|&j| lines[j].dash && lines[j].indent == d)
                .collect();
            let Some(&start) = items.get(k) else {
                return Some(here);
            };
            let end = items.get(k + 1).copied().unwrap_or(block.end);
            if rest.is_empty() {
                return Some((lines[start].number, lines[start].indent + 1));
            }
            locate_in(lines, start..end, Some(d), rest).or(Some((lines[start].number, d + 1)))
        }
    }
}

/// Finds the 1-based (line, column) of a dotted field path such as `leg.a1_m`,
/// `joint_limits.hee_deg[1]` or `steps[2].track.speed_mps` in block-style YAML. Each segment
/// must be a key nested (by indentation) under the previous one; `[i]` selects the i-th item
/// of a block list (a flow list `[a, b]` is located at its key). When the full path is not
/// written (a default value is at fault), the deepest part that is written is returned, and
/// `None` when not even the first key is.
pub fn locate_field(text: &str, path: &str) -> Option<(usize, usize)> {
    let lines = yaml_lines(text);
    let segments: Vec<&str> = path.split('.').collect();
    locate_in(&lines, 0..lines.len(), None, &segments)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file one byte over the cap is refused from its size, before a byte is read (the
    /// file is sparse: 16 MiB of nothing on disk), and one at the cap is read.
    #[test]
    fn a_configuration_file_over_the_cap_is_refused_unread() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.yaml");
        let file = std::fs::File::create(&path).unwrap();
        file.set_len(MAX_CONFIG_FILE_BYTES + 1).unwrap();
        let err = read_text(&path).unwrap_err().to_string();
        assert!(
            err.contains("m.yaml:(whole file)") && err.contains("larger than the 16 MiB"),
            "{err}"
        );
        file.set_len(MAX_CONFIG_FILE_BYTES).unwrap();
        assert_eq!(
            read_text(&path).unwrap().len() as u64,
            MAX_CONFIG_FILE_BYTES
        );
        assert!(matches!(
            read_capped(&path, 10),
            Err(CappedReadError::TooLarge { limit: 10 })
        ));
    }

    /// Lengths and angles are bounded by their key's unit, down nested lists; other numbers
    /// are not, and the bound is found at its path.
    #[test]
    fn lengths_and_angles_are_bounded_by_their_units() {
        let find = |text: &str| first_out_of_bounds(&serde_yaml::from_str(text).unwrap());
        let far = "steps:\n- track: {points_m: [[1, 1], [1.0e5, 2], [100001, 0]]}\n";
        let (path, x, expected) = find(far).unwrap();
        assert_eq!(
            (path.as_str(), x),
            ("steps[0].track.points_m[2][0]", 100_001.0)
        );
        assert!(expected.contains("100 km"), "{expected}");
        let (path, _, expected) = find("start: {yaw_deg: -36001}\n").unwrap();
        assert_eq!(path, "start.yaw_deg");
        assert!(expected.contains("100 turns"), "{expected}");
        assert_eq!(find("seed: 1e300\nlimits: {max_duration_s: 1e300}\n"), None);
        assert_eq!(find("a_m: 99999\nb_deg: 36000\n"), None);
        let err = number_error_in(&serde_yaml::from_str("x_m: 1e300\n").unwrap()).unwrap();
        assert_eq!(err.value, "1e300");
    }

    #[test]
    fn byte_sizes_read_in_their_largest_whole_unit() {
        assert_eq!(byte_size(16 << 20), "16 MiB");
        assert_eq!(byte_size(4 << 30), "4 GiB");
        assert_eq!(byte_size(3 << 10), "3 KiB");
        assert_eq!(byte_size(1000), "1000 bytes");
    }

    /// Flow nesting one past the bound is found at the bracket that crosses it; brackets in
    /// quoted scalars and comments do not count; closing brackets bring the depth back.
    #[test]
    fn deep_flow_nesting_is_located_and_quotes_and_comments_are_not_counted() {
        let deep = |n: usize| format!("a: 1\nb: {}{}\n", "[".repeat(n), "]".repeat(n));
        assert_eq!(flow_nesting_error(&deep(MAX_FLOW_NESTING)), None);
        let (line, column, message) = flow_nesting_error(&deep(MAX_FLOW_NESTING + 1)).unwrap();
        assert_eq!((line, column), (2, 4 + MAX_FLOW_NESTING));
        assert!(message.contains("more than 64 deep"), "{message}");
        let quoted = format!("a: \"{}\"\nb: '{}'\n", "[".repeat(100), "{".repeat(100));
        assert_eq!(flow_nesting_error(&quoted), None);
        let commented = format!("a: 1 # {}\n", "[".repeat(100));
        assert_eq!(flow_nesting_error(&commented), None);
        // An escaped quote does not end a double-quoted scalar.
        let escaped = format!("a: \"x\\\" {}\"\n", "[".repeat(100));
        assert_eq!(flow_nesting_error(&escaped), None);
        let siblings = "a: [[1], [2]]\n".repeat(100);
        assert_eq!(flow_nesting_error(&siblings), None);
        // A mapping nested in flow style counts as sequences do.
        let maps = format!("a: {}1{}\n", "{b: ".repeat(65), "}".repeat(65));
        assert_eq!(
            flow_nesting_error(&maps).map(|(l, c, _)| (l, c)),
            Some((1, 4 + 4 * 64))
        );
    }

    /// Deep nesting is refused by the reader every input goes through, at its place.
    #[test]
    fn parse_yaml_refuses_deep_nesting_before_parsing() {
        let text = format!("x: {}{}\n", "[".repeat(100_000), "]".repeat(100_000));
        let err = parse_yaml::<NoChecks>(&text, Path::new("m.yaml")).unwrap_err();
        assert!(
            err.to_string().starts_with("m.yaml:1:68: flow collections"),
            "{err}"
        );
    }

    #[derive(Debug, serde::Deserialize)]
    struct NoChecks {
        #[allow(dead_code)]
        x: serde_yaml::Value,
    }

    impl Validate for NoChecks {
        fn validate(&self) -> Result<(), RangeError> {
            Ok(())
        }
    }

    #[test]
    fn long_name_lists_are_cut_with_a_count() {
        let few = ["a", "b"];
        assert_eq!(name_list(&few), r#"one of ["a", "b"]"#);
        let names: Vec<String> = (0..100_000).map(|i| format!("s{i}")).collect();
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let list = name_list(&refs);
        assert!(list.starts_with(r#"one of ["s0", "s1""#), "{list}");
        assert!(list.ends_with(r#""s11" ... and 99988 more]"#), "{list}");
    }

    /// A byte that is not UTF-8 is reported at its line and column (in characters, after a
    /// two-byte character earlier on its line), with the byte and the fix.
    #[test]
    fn text_that_is_not_utf8_is_located() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.yaml");
        std::fs::write(&path, b"name: x\nnote: \xc3\xa9t\xe9\n").unwrap();
        let err = read_text(&path).unwrap_err();
        let ConfigError::Parse {
            line,
            column,
            message,
            ..
        } = &err
        else {
            panic!("{err}")
        };
        assert_eq!((*line, *column), (Some(2), Some(9)), "{err}");
        assert!(
            message.contains("0xE9") && message.contains("UTF-8"),
            "{message}"
        );
        assert!(err.to_string().contains("m.yaml:2:9"), "{err}");
        std::fs::write(&path, "name: \u{e9}t\u{e9}\n").unwrap();
        assert_eq!(read_text(&path).unwrap(), "name: \u{e9}t\u{e9}\n");
    }

    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    struct Angles {
        #[serde(default, rename = "yaw_deg", with = "opt_deg")]
        yaw_rad: Option<f64>,
        #[serde(rename = "joints_deg", with = "deg4")]
        joints_rad: [f64; 4],
    }

    #[test]
    fn degree_adapters_read_degrees_and_write_them_back() {
        let a: Angles =
            serde_yaml::from_str("yaw_deg: -30\njoints_deg: [0, -10, 90, 180]").unwrap();
        assert_eq!(a.yaw_rad, Some(-30f64.to_radians()));
        assert_eq!(
            a.joints_rad,
            [
                0.0,
                -10f64.to_radians(),
                90f64.to_radians(),
                180f64.to_radians()
            ]
        );
        let text = serde_yaml::to_string(&a).unwrap();
        assert!(text.contains("yaw_deg: -30.0"), "{text}");
        assert!(
            text.contains("- -10.0") && text.contains("- 180.0"),
            "{text}"
        );
        let b: Angles = serde_yaml::from_str("joints_deg: [1, 2, 3, 4]").unwrap();
        assert_eq!(b.yaw_rad, None);
    }

    const DOC: &str =
        "name: x\nleg:\n  a1_m: 0.072\n  inner:\n    z_m: 3 # note\nthruster:\n  a1_m: 5\n";

    #[test]
    fn locates_nested_fields() {
        assert_eq!(locate_field(DOC, "name"), Some((1, 1)));
        assert_eq!(locate_field(DOC, "leg.a1_m"), Some((3, 3)));
        assert_eq!(locate_field(DOC, "leg.inner.z_m"), Some((5, 5)));
        assert_eq!(locate_field(DOC, "thruster.a1_m"), Some((7, 3)));
        // A path not written is located at its deepest written part.
        assert_eq!(locate_field(DOC, "leg.missing"), Some((2, 1)));
        assert_eq!(locate_field(DOC, "absent.x"), None);
        assert_eq!(locate_field(DOC, "leg.inner.z_m[0]"), Some((5, 5)));
    }

    #[test]
    fn locates_list_items_in_both_indent_styles() {
        let doc = "name: m\nsteps:\n  - name: a\n    wait:\n      duration_s: 1\n  - name: b\n    track:\n      speed_mps: -1\n      points_m: [[0, 0], [1, 1]]\nlimits:\n  max_duration_s: 5\n";
        assert_eq!(locate_field(doc, "steps[1].track.speed_mps"), Some((8, 7)));
        assert_eq!(locate_field(doc, "steps[0].wait.duration_s"), Some((5, 7)));
        assert_eq!(locate_field(doc, "steps[1].name"), Some((6, 5)));
        assert_eq!(locate_field(doc, "steps[1]"), Some((6, 3)));
        assert_eq!(
            locate_field(doc, "steps[1].track.points_m[1]"),
            Some((9, 7))
        );
        assert_eq!(locate_field(doc, "limits.max_duration_s"), Some((11, 3)));
        // Compact style: the dashes at the key's own indentation.
        let compact = "steps:\n- name: a\n  wait: {duration_s: 1}\n- name: b\n  timeout_s: -2\n";
        assert_eq!(locate_field(compact, "steps[1].timeout_s"), Some((5, 3)));
        assert_eq!(locate_field(compact, "steps[0].wait"), Some((3, 3)));
        // An index past the end points at the list's key.
        assert_eq!(locate_field(compact, "steps[5].name"), Some((1, 1)));
    }

    #[test]
    fn non_finite_numbers_are_found_with_their_path() {
        let find = |text: &str| first_non_finite(&serde_yaml::from_str(text).unwrap());
        assert_eq!(find("a: 1\nb: [2, 3]\n"), None);
        let (path, x) =
            find("steps:\n  - wait: {duration_s: 1}\n  - approach: {point_m: [1, .nan]}\n")
                .unwrap();
        assert_eq!(path, "steps[1].approach.point_m[1]");
        assert!(x.is_nan());
        assert_eq!(
            find("start: {yaw_deg: -.inf}").unwrap(),
            ("start.yaw_deg".into(), f64::NEG_INFINITY)
        );
        assert_eq!(find("x: [[0, .inf]]").unwrap().0, "x[0][1]");
        // The error a loader gives names the line.
        let text = "name: m\nstart:\n  position_m: [0, .inf]\n";
        let e = non_finite_error(text).unwrap();
        assert_eq!(e.field, "start.position_m[1]");
        assert_eq!(locate_field(text, &e.field), Some((3, 3)));
    }

    #[test]
    fn file_names_stay_one_path_component() {
        for good in ["pickup-indoor", "wind sweep 2", "a.b_c"] {
            assert!(check_file_name("name", good).is_ok(), "{good}");
        }
        for bad in [
            "", " ", "../x", "/tmp/x", "a/b", "a\\b", "C:x", "..", ".hidden", "a..b", "x\ny",
        ] {
            assert!(check_file_name("name", bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn worker_counts_are_capped_by_the_cores_and_the_work() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        assert_eq!(
            worker_count("--jobs", 0, 1000).unwrap(),
            rayon::current_num_threads().min(1000)
        );
        assert_eq!(worker_count("--jobs", 3, 1000).unwrap(), 3);
        // Never more threads than pieces of work, never none.
        assert_eq!(worker_count("--jobs", 5, 2).unwrap(), 2);
        assert_eq!(worker_count("--jobs", 0, 0).unwrap(), 1);
        let cap = MAX_WORKERS_PER_CORE * cores;
        assert_eq!(worker_count("--threads", cap, 10_000).unwrap(), cap);
        let e = worker_count("--threads", cap + 1, 10_000).unwrap_err();
        assert_eq!(e.field, "--threads");
        assert!(e.to_string().contains(&format!("at most {cap}")), "{e}");
    }

    #[test]
    fn range_checks_reject_nan_and_bounds() {
        assert!(check_range("f", f64::NAN, 0.0, 1.0).is_err());
        assert!(check_range("f", 1.0, 0.0, 1.0).is_ok());
        assert!(check_positive("f", 0.0).is_err());
        assert!(check_non_negative("f", 0.0).is_ok());
        assert_eq!(
            RangeError::new("b", 2, "x").within("a").to_string(),
            "`a.b` = 2: expected x"
        );
        assert_eq!(
            check_range("f", -1e300, -1e5, 1e5).unwrap_err().to_string(),
            "`f` = -1e300: expected a number in [-100000, 100000]"
        );
        assert_eq!(number(0.25), "0.25");
        assert_eq!(number(f64::NAN), "NaN");
    }
}

/// Radians to degrees, rounded to 1e-9 degree so that written files read `-30.0`, not
/// `-29.999999999999996`.
fn round_deg(rad: f64) -> f64 {
    (rad.to_degrees() * 1e9).round() / 1e9
}

/// serde adapter for a `[lo, hi]` pair of angles written in degrees in YAML and held in
/// radians in memory: use as `#[serde(with = "crate::config::deg_pair")]` on a field whose
/// YAML name ends in `_deg`.
pub mod deg_pair {
    use super::round_deg;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Serializes a radian pair as degrees.
    ///
    /// # Errors
    /// Whatever the serializer reports.
    pub fn serialize<S: Serializer>(value: &[f64; 2], serializer: S) -> Result<S::Ok, S::Error> {
        [round_deg(value[0]), round_deg(value[1])].serialize(serializer)
    }

    /// Deserializes a degree pair into radians.
    ///
    /// # Errors
    /// Whatever the deserializer reports (wrong type or length).
    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<[f64; 2], D::Error> {
        let d = <[f64; 2]>::deserialize(deserializer)?;
        Ok([d[0].to_radians(), d[1].to_radians()])
    }
}

/// serde adapter for one angle written in degrees in YAML and held in radians in memory: use
/// as `#[serde(rename = "x_deg", with = "crate::config::deg")]` on a field `x_rad`.
pub mod deg {
    use serde::{Deserialize, Deserializer, Serializer};

    /// Serializes radians as degrees.
    ///
    /// # Errors
    /// Whatever the serializer reports.
    pub fn serialize<S: Serializer>(value: &f64, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_f64(super::round_deg(*value))
    }

    /// Deserializes degrees into radians.
    ///
    /// # Errors
    /// Whatever the deserializer reports (wrong type).
    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<f64, D::Error> {
        Ok(f64::deserialize(deserializer)?.to_radians())
    }
}

/// serde adapter for an optional angle written in degrees in YAML and held in radians in
/// memory: use as `#[serde(default, rename = "x_deg", with = "crate::config::opt_deg")]` on a
/// field `x_rad: Option<f64>`.
pub mod opt_deg {
    use serde::{Deserialize, Deserializer, Serializer};

    /// Serializes optional radians as degrees.
    ///
    /// # Errors
    /// Whatever the serializer reports.
    pub fn serialize<S: Serializer>(value: &Option<f64>, serializer: S) -> Result<S::Ok, S::Error> {
        match value {
            Some(v) => serializer.serialize_some(&super::round_deg(*v)),
            None => serializer.serialize_none(),
        }
    }

    /// Deserializes optional degrees into radians.
    ///
    /// # Errors
    /// Whatever the deserializer reports (wrong type).
    pub fn deserialize<'de, D: Deserializer<'de>>(
        deserializer: D,
    ) -> Result<Option<f64>, D::Error> {
        Ok(Option::<f64>::deserialize(deserializer)?.map(f64::to_radians))
    }
}

/// serde adapter for four angles (one leg's joints) written in degrees in YAML and held in
/// radians in memory: use as `#[serde(rename = "x_deg", with = "crate::config::deg4")]` on a
/// field `x_rad: [f64; 4]`.
pub mod deg4 {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Serializes four radians as degrees.
    ///
    /// # Errors
    /// Whatever the serializer reports.
    pub fn serialize<S: Serializer>(value: &[f64; 4], serializer: S) -> Result<S::Ok, S::Error> {
        value.map(super::round_deg).serialize(serializer)
    }

    /// Deserializes four degrees into radians.
    ///
    /// # Errors
    /// Whatever the deserializer reports (wrong type or length).
    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<[f64; 4], D::Error> {
        Ok(<[f64; 4]>::deserialize(deserializer)?.map(f64::to_radians))
    }
}
