//! The leg-end figure of a `leg_track` run (`leg_end`): the tracked leg end's path against
//! its reference in the plane the reference spans (the leg base frame's two axes along which
//! the reference moves most), with equal scales, beside both over time on every axis.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::plot::{
    draw_legend, padded, render, step_spans, text, tick_decimals, tick_label, Figure, Panel,
    PlotError, PlotFiles, PlotSize, Stacked, FONT, LABEL_PX, MARGIN_PX, SERIES, TITLE_PX,
    X_LABEL_AREA_PX, Y_LABEL_AREA_PX,
};
use super::record::TelemetryRow;

/// Axis names of the leg base frame.
const AXES: [&str; 3] = ["x", "y", "z"];

/// The two axes along which `points` spread most, in axis order.
pub fn plane_axes(points: &[[f64; 3]]) -> (usize, usize) {
    let spread = |a: usize| {
        let (lo, hi) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[a]), hi.max(p[a]))
            });
        hi - lo
    };
    let mut order = [0, 1, 2];
    order.sort_by(|a, b| spread(*b).total_cmp(&spread(*a)));
    let (a, b) = (order[0].min(order[1]), order[0].max(order[1]));
    (a, b)
}

/// The path and reference in one plane, equal scales.
struct LegPlane {
    measured: Vec<[f64; 3]>,
    reference: Vec<[f64; 3]>,
}

impl Figure for LegPlane {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(text)?;
        let (a, b) = plane_axes(&self.reference);
        let area = root
            .titled("Leg end in its plane", (FONT, TITLE_PX))
            .map_err(text)?;
        let all = self.measured.iter().chain(&self.reference);
        let range = |k: usize| {
            let (lo, hi) = all
                .clone()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p[k]), hi.max(p[k]))
                });
            padded(lo, hi)
        };
        let (xa, ya) = (range(a), range(b));
        // Equal scales: metres per pixel the same on both axes of the plotting area.
        let (w, h) = area.dim_in_pixel();
        let plot_w = f64::from(w.saturating_sub(2 * MARGIN_PX + Y_LABEL_AREA_PX).max(1));
        let plot_h = f64::from(h.saturating_sub(2 * MARGIN_PX + X_LABEL_AREA_PX).max(1));
        let m_per_px = ((xa.1 - xa.0) / plot_w).max((ya.1 - ya.0) / plot_h);
        let centred = |(lo, hi): (f64, f64), px: f64| {
            let (c, half) = (0.5 * (lo + hi), 0.5 * m_per_px * px);
            (c - half, c + half)
        };
        let (xa, ya) = (centred(xa, plot_w), centred(ya, plot_h));
        let d = tick_decimals((xa.1 - xa.0).max(ya.1 - ya.0));
        let fmt = move |v: &f64| tick_label(*v, d);
        let mut chart = ChartBuilder::on(&area)
            .margin(MARGIN_PX)
            .x_label_area_size(X_LABEL_AREA_PX)
            .y_label_area_size(Y_LABEL_AREA_PX)
            .build_cartesian_2d(xa.0..xa.1, ya.0..ya.1)
            .map_err(text)?;
        let (x_desc, y_desc) = (format!("{} (m)", AXES[a]), format!("{} (m)", AXES[b]));
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .x_label_formatter(&fmt)
            .y_label_formatter(&fmt)
            .label_style((FONT, LABEL_PX))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(text)?;
        let series = [
            ("reference", SERIES[3], &self.reference),
            ("leg end", SERIES[0], &self.measured),
        ];
        for (label, color, points) in series {
            let style = color.stroke_width(2);
            chart
                .draw_series(LineSeries::new(points.iter().map(|p| (p[a], p[b])), style))
                .map_err(text)?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        Ok(())
    }
}

/// Both parts of the figure: the plane on the left, the axes over time on the right.
struct LegEndFigure<'a> {
    plane: LegPlane,
    time: Stacked<'a>,
}

impl Figure for LegEndFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (left, right) = root.split_horizontally(root.dim_in_pixel().0 / 2);
        self.plane.draw(&left)?;
        self.time.draw(&right)
    }
}

/// The leg-end figure (`leg_end.png`, `leg_end.svg`) of the rows that hold a tracked leg
/// end; default size. `None` when no row does.
///
/// # Errors
/// See [`super::plot::plot_top_view_sized`].
pub fn plot_leg_end(
    dir: impl AsRef<Path>,
    rows: &[TelemetryRow],
) -> Result<Option<PlotFiles>, PlotError> {
    plot_leg_end_sized(dir, rows, PlotSize::default())
}

/// [`plot_leg_end`] at a chosen size.
///
/// # Errors
/// See [`super::plot::plot_top_view_sized`].
pub fn plot_leg_end_sized(
    dir: impl AsRef<Path>,
    rows: &[TelemetryRow],
    size: PlotSize,
) -> Result<Option<PlotFiles>, PlotError> {
    let tracked: Vec<&TelemetryRow> = rows
        .iter()
        .filter(|r| r.leg_end_m.is_some() && r.leg_end_reference_m.is_some())
        .collect();
    if tracked.is_empty() {
        return Ok(None);
    }
    let measured: Vec<[f64; 3]> = tracked.iter().filter_map(|r| r.leg_end_m).collect();
    let reference: Vec<[f64; 3]> = tracked
        .iter()
        .filter_map(|r| r.leg_end_reference_m)
        .collect();
    let panels = (0..3)
        .map(|k| {
            Panel::of_lines(
                format!("Leg end {}", AXES[k]),
                ["x (m)", "y (m)", "z (m)"][k],
                vec![
                    (
                        "reference".into(),
                        SERIES[3],
                        reference.iter().map(|p| p[k]).collect(),
                    ),
                    (
                        "leg end".into(),
                        SERIES[0],
                        measured.iter().map(|p| p[k]).collect(),
                    ),
                ],
            )
        })
        .collect();
    let owned: Vec<TelemetryRow> = tracked.iter().map(|r| (*r).clone()).collect();
    let figure = LegEndFigure {
        plane: LegPlane {
            measured,
            reference,
        },
        time: Stacked {
            times_s: owned.iter().map(|r| r.time_s).collect(),
            panels,
            grid: (3, 1),
            steps: step_spans(&owned),
        },
    };
    render(dir.as_ref(), "leg_end", size, &figure).map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plane_is_the_two_axes_the_reference_moves_along() {
        let circle = |a: usize, b: usize| -> Vec<[f64; 3]> {
            (0..36)
                .map(|k| {
                    let t = f64::from(k) * std::f64::consts::TAU / 36.0;
                    let mut p = [0.3, -0.2, 0.1];
                    p[a] += 0.05 * t.cos();
                    p[b] += 0.05 * t.sin();
                    p
                })
                .collect()
        };
        assert_eq!(plane_axes(&circle(0, 1)), (0, 1));
        assert_eq!(plane_axes(&circle(2, 0)), (0, 2));
        assert_eq!(plane_axes(&circle(1, 2)), (1, 2));
    }
}
