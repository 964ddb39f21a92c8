//! Output for people and machines: terminal tables now; the recorder, CSV/JSON writers and
//! plots join it as the run loop grows.

pub mod record;
pub mod table;

pub use record::{Event, Scene, TelemetryRow};
pub use table::Table;
