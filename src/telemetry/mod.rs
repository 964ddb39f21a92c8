//! Output for people and machines: terminal tables, the sink a run streams its telemetry
//! into, the run recorder with its CSV and JSON Lines files, the run's MCAP log for Foxglove,
//! summary JSON, the statistics of the paper's error table, and the paper's plots as PNG and
//! SVG with the camera's own ([`plot_vision`]) and the leg end's ([`plot_leg`]).

pub mod mcap_log;
pub mod plot;
pub mod plot_leg;
pub mod plot_vision;
pub mod record;
pub mod sink;
pub mod stats;
pub mod table;
pub mod writer;

pub use mcap_log::{McapLog, McapSettings, MCAP_FILE};
pub use plot::{
    plot_effort, plot_errors, plot_joints, plot_top_view, PlotError, PlotFiles, PlotSize,
};
pub use record::{Event, EventKind, Scene, TelemetryRow};
pub use sink::{Both, Discard, TagSighting, TelemetrySink};
pub use stats::{
    control_effort, settling_time_s, tracking_errors, tracking_stats, ErrorStats, StatsError,
    TrackingErrors, TrackingStats,
};
pub use table::Table;
pub use writer::{write_json, write_text, RunRecorder, WriteError, TELEMETRY_COLUMNS};
