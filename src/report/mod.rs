//! `report.html`: one self-contained page per run and per campaign, beside the data files.
//!
//! A page holds everything a reader needs with no other file and no network: the summary
//! tables (the same [`Table`](crate::telemetry::table::Table)s the terminal and `report.md`
//! show), the plots as inline SVG read from the files the plot functions wrote, and the tool
//! version and git commit. Styles are inline and there is no script. The pages carry no
//! wall-clock time, so the same run gives the same bytes. [`html`] has the building blocks
//! (escaping, the page, figures), [`run`] and [`campaign`] the two pages.

pub mod campaign;
pub mod html;
pub mod run;

/// The file name of the page in a run's or a campaign's output directory.
pub const REPORT_HTML: &str = "report.html";
