//! Where a run's telemetry goes as it is made: the run loop hands every tick's row to a
//! [`TelemetrySink`] as it is recorded and every event before the next tick, and keeps none
//! of the rows itself.
//!
//! [`crate::telemetry::RunRecorder`] streams them to `telemetry.csv` and `events.jsonl`
//! (and still keeps the rows in memory for the plots drawn at the end: a long run's memory is
//! bounded only with a sink that keeps none); a `Vec<TelemetryRow>` keeps the rows in
//! memory (tests, a run reported later); [`Discard`] drops them (campaign trials whose runs
//! are not kept: their metrics are computed as the rows pass).

use super::record::{Event, TelemetryRow};

/// Takes a run's rows and events as they are made.
pub trait TelemetrySink {
    /// One control tick's row.
    fn row(&mut self, row: TelemetryRow);

    /// One event, when it happens (the run's output lists them all again at its end).
    fn event(&mut self, event: &Event) {
        let _ = event;
    }
}

/// Keeps the rows in memory; events are left to the run's output.
impl TelemetrySink for Vec<TelemetryRow> {
    fn row(&mut self, row: TelemetryRow) {
        self.push(row);
    }
}

/// Drops everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct Discard;

impl TelemetrySink for Discard {
    fn row(&mut self, _row: TelemetryRow) {}
}
