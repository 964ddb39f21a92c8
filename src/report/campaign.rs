//! A campaign's `report.html`: name, hash, version and commit, the varied parameters, the
//! pooled and per-point statistics with failures by cause, the steps, and the plots inline.
//! The page aggregates: its size grows with the sweep points, not with the trials.

use super::html::{svg_element, Page};
use super::REPORT_HTML;
use crate::eval::report::{
    campaign_facts, causes_table, overall_table, parameters_table, partial_text, reasons_table,
    step_times_table, sweep_table, CampaignPlot, CampaignSummary,
};
use crate::eval::spec::Campaign;
use crate::telemetry::writer::WriteError;
use std::path::{Path, PathBuf};

/// Writes `dir/report.html` for a campaign with this summary, inlining the SVG file of each
/// of `plots` in order. Returns the path.
///
/// # Errors
/// [`WriteError::Io`] naming a plot that cannot be read or the page that cannot be written.
pub fn write_campaign_page(
    dir: &Path,
    summary: &CampaignSummary,
    campaign: &Campaign,
    plots: &[CampaignPlot],
) -> Result<PathBuf, WriteError> {
    let figures = plots
        .iter()
        .map(|(caption, files)| Ok((caption.to_string(), svg_element(&files.svg)?)))
        .collect::<Result<Vec<_>, WriteError>>()?;
    campaign_page(summary, campaign, &figures).write(dir, REPORT_HTML)
}

/// The page of a campaign: `figures` are `(caption, SVG element)`.
pub fn campaign_page(
    s: &CampaignSummary,
    campaign: &Campaign,
    figures: &[(String, String)],
) -> Page {
    let mut page = Page::new(&format!("Campaign {}", s.campaign));
    page.paragraph(Some("meta"), &campaign_facts(s, campaign));
    if let Some(p) = &s.partial {
        page.paragraph(Some("note"), &format!("Partial: {}", partial_text(p)));
    }
    let parameters = parameters_table(campaign);
    if !parameters.is_empty() {
        page.heading(2, "Varied parameters").table(&parameters);
    }
    page.heading(2, "Overall").table(&overall_table(s));
    if let Some(sweep) = &s.sweep {
        page.heading(2, "Per sweep point")
            .table(&sweep_table(sweep));
    }
    page.heading(2, "Failure causes");
    if s.overall.causes.is_empty() {
        page.paragraph(None, "No trial failed.");
    } else {
        page.table(&causes_table(&s.overall))
            .table(&reasons_table(&s.overall));
    }
    page.heading(2, "Steps")
        .table(&step_times_table(&s.overall));
    if !figures.is_empty() {
        page.heading(2, "Plots");
        for (caption, svg) in figures {
            page.figure(caption, svg);
        }
    }
    page
}
