//! Run output files: [`RunRecorder`] streams `telemetry.csv` and `events.jsonl` into a run's
//! output directory and keeps the rows for plots and statistics; [`write_json`] writes
//! summaries.
//!
//! Runs are compared bit for bit, so the bytes depend only on the recorded values: no wall
//! clock, no host names, floats in the CSV always as `{:.6}` and JSON keys in sorted order.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;
use thiserror::Error;

use super::record::{Event, TelemetryRow};
use super::sink::TelemetrySink;

/// File name of the per-tick table inside the output directory.
pub const TELEMETRY_CSV: &str = "telemetry.csv";
/// File name of the event log inside the output directory.
pub const EVENTS_JSONL: &str = "events.jsonl";

/// Column names of `telemetry.csv`, in order, each with its unit.
///
/// Optional triples (`ref_*`, `err_*`, `target_*`) are empty cells when absent; the two flags
/// are `1` or `0`. Leg `j` (1..4) has the joints `hee, hfe, kfe, aee` of the paper's D-H table.
pub const TELEMETRY_COLUMNS: [&str; 55] = [
    "time_s",
    "step",
    "x_m",
    "y_m",
    "psi_rad",
    "est_x_m",
    "est_y_m",
    "est_psi_rad",
    "ref_x_m",
    "ref_y_m",
    "ref_psi_rad",
    "err_x_m",
    "err_y_m",
    "err_psi_rad",
    "u_mps",
    "v_mps",
    "r_radps",
    "cmd_u_mps",
    "cmd_v_mps",
    "cmd_r_radps",
    "thrust1_n",
    "thrust2_n",
    "thrust3_n",
    "thrust4_n",
    "duty1_pct",
    "duty2_pct",
    "duty3_pct",
    "duty4_pct",
    "leg1_hee_rad",
    "leg1_hfe_rad",
    "leg1_kfe_rad",
    "leg1_aee_rad",
    "leg2_hee_rad",
    "leg2_hfe_rad",
    "leg2_kfe_rad",
    "leg2_aee_rad",
    "leg3_hee_rad",
    "leg3_hfe_rad",
    "leg3_kfe_rad",
    "leg3_aee_rad",
    "leg4_hee_rad",
    "leg4_hfe_rad",
    "leg4_kfe_rad",
    "leg4_aee_rad",
    "tag_detected",
    "target_tracked",
    "target_ex_m",
    "target_ey_m",
    "target_epsi_rad",
    "leg_end_x_m",
    "leg_end_y_m",
    "leg_end_z_m",
    "leg_ref_x_m",
    "leg_ref_y_m",
    "leg_ref_z_m",
];

const COLUMN_COUNT: usize = TELEMETRY_COLUMNS.len();

/// Failure to write a run's output files; every variant names the file.
#[derive(Debug, Error)]
pub enum WriteError {
    /// The output directory could not be created.
    #[error("cannot create output directory {path}: {source}")]
    CreateDir {
        /// The directory.
        path: PathBuf,
        /// The operating-system error.
        source: io::Error,
    },
    /// An output file could not be created or written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: io::Error,
    },
    /// A CSV record could not be written.
    #[error("cannot write a CSV row to {path}: {source}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The CSV writer's error.
        source: csv::Error,
    },
    /// The MCAP log could not be written.
    #[error("cannot write the MCAP log {path}: {source}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The MCAP writer's error.
        source: mcap::McapError,
    },
    /// A camera frame could not be encoded.
    #[error("cannot encode a camera frame for {path}: {source}")]
    Image {
        /// The file.
        path: PathBuf,
        /// The encoder's error.
        source: image::ImageError,
    },
    /// A value could not be serialised as JSON.
    #[error("cannot serialise JSON for {path}: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The serialiser's error.
        source: serde_json::Error,
    },
}

/// Streams one run's telemetry into an output directory and keeps it in memory.
///
/// Rows go through a buffered CSV writer (flushed by [`RunRecorder::finish`] and on drop, so a
/// crash loses at most one buffer); events are flushed line by line, since they are rare and
/// the last one before a crash is the one worth having.
///
/// ```
/// use quadboat::telemetry::{Event, EventKind, RunRecorder};
/// let dir = tempfile::tempdir().unwrap();
/// let mut rec = RunRecorder::create(dir.path()).unwrap();
/// rec.event(Event {
///     time_s: 0.0,
///     kind: EventKind::StepStarted,
///     step: Some("hold".into()),
///     detail: String::new(),
/// })
/// .unwrap();
/// rec.finish().unwrap();
/// let csv = std::fs::read_to_string(dir.path().join("telemetry.csv")).unwrap();
/// assert!(csv.starts_with("time_s,step,x_m,y_m,psi_rad,"));
/// ```
#[derive(Debug)]
pub struct RunRecorder {
    dir: PathBuf,
    csv_path: PathBuf,
    events_path: PathBuf,
    csv: csv::Writer<BufWriter<File>>,
    events_file: File,
    rows: Vec<TelemetryRow>,
    events: Vec<Event>,
    /// Reused cell buffer, so a row costs no allocation beyond its strings' growth.
    cells: Vec<String>,
    /// The first write error met while recording as a [`TelemetrySink`].
    sink_error: Option<WriteError>,
}

impl RunRecorder {
    /// Creates `dir` (and its parents) if needed and starts `telemetry.csv` (header written)
    /// and an empty `events.jsonl`, replacing files of those names.
    ///
    /// # Errors
    /// [`WriteError::CreateDir`] if the directory cannot be made, [`WriteError::Io`] or
    /// [`WriteError::Csv`] naming the file that cannot be created.
    pub fn create(dir: impl AsRef<Path>) -> Result<Self, WriteError> {
        let dir = dir.as_ref().to_path_buf();
        fs::create_dir_all(&dir).map_err(|source| WriteError::CreateDir {
            path: dir.clone(),
            source,
        })?;
        let csv_path = dir.join(TELEMETRY_CSV);
        let events_path = dir.join(EVENTS_JSONL);
        let csv_file = File::create(&csv_path).map_err(|source| WriteError::Io {
            path: csv_path.clone(),
            source,
        })?;
        let events_file = File::create(&events_path).map_err(|source| WriteError::Io {
            path: events_path.clone(),
            source,
        })?;
        // Unix line ends on every platform: the bytes must not depend on the host.
        let mut csv = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(BufWriter::new(csv_file));
        csv.write_record(TELEMETRY_COLUMNS)
            .map_err(|source| WriteError::Csv {
                path: csv_path.clone(),
                source,
            })?;
        Ok(Self {
            dir,
            csv_path,
            events_path,
            csv,
            events_file,
            rows: Vec::new(),
            events: Vec::new(),
            cells: Vec::with_capacity(COLUMN_COUNT),
            sink_error: None,
        })
    }

    /// Appends one tick's row to `telemetry.csv` and keeps it.
    ///
    /// # Errors
    /// [`WriteError::Csv`] naming `telemetry.csv` when the write fails; the row is kept in
    /// memory all the same.
    pub fn record(&mut self, row: TelemetryRow) -> Result<(), WriteError> {
        row_cells(&row, &mut self.cells);
        let result = self
            .csv
            .write_record(&self.cells)
            .map_err(|source| WriteError::Csv {
                path: self.csv_path.clone(),
                source,
            });
        self.rows.push(row);
        result
    }

    /// Appends one event as a JSON line to `events.jsonl`, flushed at once, and keeps it.
    ///
    /// # Errors
    /// [`WriteError::Json`] or [`WriteError::Io`] naming `events.jsonl`; the event is kept in
    /// memory all the same.
    pub fn event(&mut self, event: Event) -> Result<(), WriteError> {
        let result = serde_json::to_string(&event)
            .map_err(|source| WriteError::Json {
                path: self.events_path.clone(),
                source,
            })
            .and_then(|mut line| {
                line.push('\n');
                // One write call per line: an unbuffered file, so nothing waits in memory.
                self.events_file
                    .write_all(line.as_bytes())
                    .map_err(|source| WriteError::Io {
                        path: self.events_path.clone(),
                        source,
                    })
            });
        self.events.push(event);
        result
    }

    /// Flushes both files to the operating system. Safe to call more than once; recording may
    /// go on after it.
    ///
    /// # Errors
    /// [`WriteError::Io`] naming the file that cannot be flushed.
    pub fn finish(&mut self) -> Result<(), WriteError> {
        self.csv.flush().map_err(|source| WriteError::Io {
            path: self.csv_path.clone(),
            source,
        })?;
        self.events_file.flush().map_err(|source| WriteError::Io {
            path: self.events_path.clone(),
            source,
        })
    }

    /// The output directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Every row recorded so far, in order.
    pub fn rows(&self) -> &[TelemetryRow] {
        &self.rows
    }

    /// Every event recorded so far, in order.
    pub fn events(&self) -> &[Event] {
        &self.events
    }
}

/// Streams a run as it goes. A failed write does not stop the run: the row or event is kept
/// in memory all the same, and the first error waits in [`RunRecorder::take_sink_error`].
impl TelemetrySink for RunRecorder {
    fn row(&mut self, row: TelemetryRow) {
        if let Err(e) = self.record(row) {
            self.sink_error.get_or_insert(e);
        }
    }

    fn event(&mut self, event: &Event) {
        if let Err(e) = RunRecorder::event(self, event.clone()) {
            self.sink_error.get_or_insert(e);
        }
    }
}

impl RunRecorder {
    /// The first write error met while recording as a sink, if any.
    pub fn take_sink_error(&mut self) -> Option<WriteError> {
        self.sink_error.take()
    }
}

impl Drop for RunRecorder {
    fn drop(&mut self) {
        // Best effort: drop cannot report, and a caller who cares calls `finish` first.
        let _ = self.finish();
    }
}

/// Fixed float format of every CSV number: six decimals (µm, µrad, mN resolution), with a
/// negative zero written as zero so a sign flip in noise does not change the bytes.
fn push_f64(cells: &mut Vec<String>, value: f64) {
    let mut s = format!("{value:.6}");
    if s == "-0.000000" {
        s.remove(0);
    }
    cells.push(s);
}

fn push_opt3(cells: &mut Vec<String>, value: Option<[f64; 3]>) {
    match value {
        Some(v) => v.iter().for_each(|x| push_f64(cells, *x)),
        None => cells.extend(std::iter::repeat_n(String::new(), 3)),
    }
}

/// The CSV cells of one row, in [`TELEMETRY_COLUMNS`] order.
fn row_cells(row: &TelemetryRow, cells: &mut Vec<String>) {
    cells.clear();
    push_f64(cells, row.time_s);
    cells.push(row.step.clone());
    row.pose.iter().for_each(|x| push_f64(cells, *x));
    row.pose_estimate.iter().for_each(|x| push_f64(cells, *x));
    push_opt3(cells, row.reference);
    push_opt3(cells, row.error_body);
    row.velocity.iter().for_each(|x| push_f64(cells, *x));
    row.velocity_command
        .iter()
        .for_each(|x| push_f64(cells, *x));
    row.thrust_n.iter().for_each(|x| push_f64(cells, *x));
    row.duty_pct.iter().for_each(|x| push_f64(cells, *x));
    row.joints_rad
        .iter()
        .flatten()
        .for_each(|x| push_f64(cells, *x));
    cells.push(if row.tag_detected { "1" } else { "0" }.to_string());
    cells.push(if row.target_tracked { "1" } else { "0" }.to_string());
    push_opt3(cells, row.target_error_body);
    push_opt3(cells, row.leg_end_m);
    push_opt3(cells, row.leg_end_reference_m);
}

/// Writes `value` as pretty JSON with a trailing newline to `dir/name` (`name` is the whole
/// file name, e.g. `summary.json`), creating `dir` if needed.
///
/// The value goes through [`serde_json::Value`], whose objects are sorted maps, so every key
/// (struct fields included) comes out in sorted order and a `HashMap` cannot make two runs
/// differ.
///
/// # Errors
/// [`WriteError::Json`] if the value cannot be serialised (e.g. a map with non-string keys),
/// [`WriteError::CreateDir`] or [`WriteError::Io`] naming the directory or file.
pub fn write_json(
    dir: impl AsRef<Path>,
    name: &str,
    value: &impl Serialize,
) -> Result<PathBuf, WriteError> {
    let dir = dir.as_ref();
    let path = dir.join(name);
    let json = serde_json::to_value(value)
        .and_then(|v| serde_json::to_string_pretty(&v))
        .map_err(|source| WriteError::Json {
            path: path.clone(),
            source,
        })?;
    write_text(dir, name, &format!("{json}\n"))
}

/// Writes `text` to `dir/name`, creating `dir` if needed. Returns the path.
///
/// # Errors
/// [`WriteError::CreateDir`] or [`WriteError::Io`] naming the folder or file.
pub fn write_text(dir: impl AsRef<Path>, name: &str, text: &str) -> Result<PathBuf, WriteError> {
    let dir = dir.as_ref();
    let path = dir.join(name);
    fs::create_dir_all(dir).map_err(|source| WriteError::CreateDir {
        path: dir.to_path_buf(),
        source,
    })?;
    fs::write(&path, text).map_err(|source| WriteError::Io {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row() -> TelemetryRow {
        TelemetryRow {
            time_s: 0.02,
            step: "track".into(),
            pose: [1.0, 2.0, 0.5],
            pose_estimate: [1.001, 2.0, 0.5],
            reference: Some([1.1, 2.0, 0.4]),
            error_body: None,
            velocity: [0.1, 0.0, -0.01],
            velocity_command: [0.1, 0.0, 0.0],
            thrust_n: [1.0, -1.0, 0.5, 0.0],
            duty_pct: [7.5; 4],
            joints_rad: [[0.0, 0.1, 0.2, 0.3]; 4],
            tag_detected: true,
            target_tracked: false,
            target_error_body: None,
            leg_end_m: None,
            leg_end_reference_m: None,
        }
    }

    #[test]
    fn every_column_gets_one_cell() {
        let mut cells = Vec::new();
        row_cells(&row(), &mut cells);
        assert_eq!(cells.len(), TELEMETRY_COLUMNS.len());
        let mut unique = TELEMETRY_COLUMNS.to_vec();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), COLUMN_COUNT);
    }

    #[test]
    fn negative_zero_prints_as_zero() {
        let mut cells = Vec::new();
        push_f64(&mut cells, -1e-9);
        push_f64(&mut cells, -0.0);
        push_f64(&mut cells, -0.25);
        assert_eq!(cells, ["0.000000", "0.000000", "-0.250000"]);
    }
}
