//! Output for people and machines: terminal tables now; the recorder, CSV/JSON writers and
//! plots join it as the run loop grows.

pub mod table;

pub use table::Table;
