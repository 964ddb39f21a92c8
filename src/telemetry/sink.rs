//! Where a run's telemetry goes as it is made: the run loop hands every tick's row and every
//! event to a [`TelemetrySink`] at once, and keeps none of the rows itself.
//!
//! [`crate::telemetry::RunRecorder`] streams them to `telemetry.csv` and `events.jsonl`
//! (keeping the rows for the plots drawn at the end); a `Vec<TelemetryRow>` keeps the rows in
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
