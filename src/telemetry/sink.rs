//! Where a run's telemetry goes as it is made: the run loop hands every tick's row to a
//! [`TelemetrySink`] as it is recorded and every event before the next tick, and keeps none
//! of the rows itself.
//!
//! [`crate::telemetry::RunRecorder`] streams them to `telemetry.csv` and `events.jsonl`
//! (and still keeps the rows in memory for the plots drawn at the end: a long run's memory is
//! bounded only with a sink that keeps none); a `Vec<TelemetryRow>` keeps the rows in
//! memory (tests, a run reported later); [`Discard`] drops them (campaign trials whose runs
//! are not kept: their metrics are computed as the rows pass);
//! [`crate::telemetry::McapLog`] writes them, with the targets' true poses, the tag
//! sightings and the rendered camera frames, as `run.mcap`; [`Both`] hands everything to two
//! sinks.

use super::record::{Event, TelemetryRow};
use image::GrayImage;

/// The tracked tag as the camera pipeline detected it in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TagSighting {
    /// The control tick at which the pipeline processed the frame, simulated ns.
    pub time_ns: u64,
    /// The frame's exposure time, simulated ns.
    pub frame_time_ns: u64,
    /// The tag's id.
    pub id: u32,
    /// Its corners `p0..p3` in AprilTag's order and pixel convention (origin at the top-left
    /// corner of the top-left pixel).
    pub corners_px: [[f64; 2]; 4],
}

/// Takes a run's rows and events as they are made.
pub trait TelemetrySink {
    /// One control tick's row.
    fn row(&mut self, row: TelemetryRow);

    /// One event, when it happens (the run's output lists them all again at its end).
    fn event(&mut self, event: &Event) {
        let _ = event;
    }

    /// The targets' true poses `[x, y, psi]` (inertial frame; m, m, rad) at the control tick
    /// `time_ns` (simulated ns), in the scenario's order: the simulator's truth, for reports
    /// only. Called before the tick's row, and only by plants that know the truth.
    fn targets(&mut self, time_ns: u64, poses: &[[f64; 3]]) {
        let _ = (time_ns, poses);
    }

    /// The tracked tag, detected in the frame the pipeline processed this tick (called
    /// before the tick's row).
    fn sighting(&mut self, sighting: &TagSighting) {
        let _ = sighting;
    }

    /// A whole rendered camera frame exposed at `frame_time_ns`, taken out of the simulator
    /// after the control tick `time_ns` (simulated ns; rendered perception mode only).
    fn camera_frame(&mut self, time_ns: u64, frame_time_ns: u64, image: &GrayImage) {
        let _ = (time_ns, frame_time_ns, image);
    }
}

/// Hands everything to both sinks, the first one first.
#[derive(Debug)]
pub struct Both<A, B>(pub A, pub B);

impl<A: TelemetrySink, B: TelemetrySink> TelemetrySink for Both<A, B> {
    fn row(&mut self, row: TelemetryRow) {
        self.0.row(row.clone());
        self.1.row(row);
    }

    fn event(&mut self, event: &Event) {
        self.0.event(event);
        self.1.event(event);
    }

    fn targets(&mut self, time_ns: u64, poses: &[[f64; 3]]) {
        self.0.targets(time_ns, poses);
        self.1.targets(time_ns, poses);
    }

    fn sighting(&mut self, sighting: &TagSighting) {
        self.0.sighting(sighting);
        self.1.sighting(sighting);
    }

    fn camera_frame(&mut self, time_ns: u64, frame_time_ns: u64, image: &GrayImage) {
        self.0.camera_frame(time_ns, frame_time_ns, image);
        self.1.camera_frame(time_ns, frame_time_ns, image);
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
