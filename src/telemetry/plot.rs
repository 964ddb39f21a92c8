//! The paper's figures for one run, each written as PNG and SVG into the output directory:
//! the top view of path, reference and scene (fig:tracking (a)(b)), the distance and heading
//! errors over time ((c)(d)), the thrusts and control effort `sum f_i^2` ((e)(f)), and the
//! sixteen joint angles.
//!
//! Text uses DejaVu Sans embedded from the `dejavu` crate and registered with plotters at
//! first use, so no system font or fontconfig is read and the pixels do not depend on the
//! host. Same rows in, same bytes out.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::Serialize;
use thiserror::Error;

use super::record::{Event, EventKind, Scene, TelemetryRow};
use super::stats::{control_effort, tracking_errors};

/// Font family name under which the embedded font is registered.
pub(crate) const FONT: &str = "sans-serif";
/// Outer margin of every chart, px.
pub(crate) const MARGIN_PX: u32 = 12;
/// Height of the x-axis label area, px.
pub(crate) const X_LABEL_AREA_PX: u32 = 42;
/// Width of the y-axis label area, px.
pub(crate) const Y_LABEL_AREA_PX: u32 = 76;
/// Title font size, px.
pub(crate) const TITLE_PX: u32 = 22;
/// Axis label font size, px.
pub(crate) const LABEL_PX: u32 = 15;

/// Series colours: one per leg or thruster (1..4), then the reference.
pub(crate) const SERIES: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
];
/// Colour of the true path (dark, so it stands out on the light scene).
pub const PATH_COLOR: [u8; 3] = [0, 0, 0];
/// Colour of the reference path.
pub const REFERENCE_COLOR: [u8; 3] = [214, 39, 40];
/// Colour of the pool walls.
pub const POOL_COLOR: [u8; 3] = [30, 90, 200];
/// Colour of obstacle and shore polygons.
const POLYGON_COLOR: RGBColor = RGBColor(150, 150, 150);
/// Colour of target discs.
const DISC_COLOR: RGBColor = RGBColor(255, 170, 0);

/// Why a plot could not be written.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlotError {
    /// The requested image size is outside the supported range.
    #[error("plot size {width_px}x{height_px} px is outside {min_px}..={max_px} px per side")]
    BadSize {
        /// Requested width.
        width_px: u32,
        /// Requested height.
        height_px: u32,
        /// Smallest side accepted.
        min_px: u32,
        /// Largest side accepted.
        max_px: u32,
    },
    /// The embedded font could not be registered.
    #[error("the embedded plot font could not be loaded")]
    Font,
    /// The output directory could not be created.
    #[error("cannot create plot directory {path}: {detail}")]
    CreateDir {
        /// The directory.
        path: PathBuf,
        /// The operating-system error.
        detail: String,
    },
    /// Drawing or encoding failed.
    #[error("cannot draw {path}: {detail}")]
    Draw {
        /// The file being written.
        path: PathBuf,
        /// The plotting library's error.
        detail: String,
    },
}

/// Pixel size of a plot (the SVG uses the same numbers as its user units).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct PlotSize {
    /// Width, px.
    pub width_px: u32,
    /// Height, px.
    pub height_px: u32,
}

impl PlotSize {
    /// Smallest side accepted, px: below it the axes and labels do not fit.
    pub const MIN_PX: u32 = 240;
    /// Largest side accepted, px.
    pub const MAX_PX: u32 = 8000;

    fn check(self) -> Result<(), PlotError> {
        let ok = |s: u32| (Self::MIN_PX..=Self::MAX_PX).contains(&s);
        if ok(self.width_px) && ok(self.height_px) {
            Ok(())
        } else {
            Err(PlotError::BadSize {
                width_px: self.width_px,
                height_px: self.height_px,
                min_px: Self::MIN_PX,
                max_px: Self::MAX_PX,
            })
        }
    }
}

impl Default for PlotSize {
    fn default() -> Self {
        Self {
            width_px: 1000,
            height_px: 750,
        }
    }
}

/// The two files of one plot.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct PlotFiles {
    /// The PNG image.
    pub png: PathBuf,
    /// The SVG image.
    pub svg: PathBuf,
}

/// Registers the embedded font once per process.
pub(crate) fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// A figure that can draw itself on any plotters backend.
pub(crate) trait Figure {
    /// Draws the figure on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Flattens a plotters error to text (its types differ per backend).
pub(crate) fn text<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

/// Draws `figure` to `dir/stem.png` and `dir/stem.svg`.
pub(crate) fn render(
    dir: &Path,
    stem: &str,
    size: PlotSize,
    figure: &impl Figure,
) -> Result<PlotFiles, PlotError> {
    size.check()?;
    ensure_font()?;
    std::fs::create_dir_all(dir).map_err(|e| PlotError::CreateDir {
        path: dir.to_path_buf(),
        detail: e.to_string(),
    })?;
    let dims = (size.width_px, size.height_px);
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    let draw_err = |path: &Path| {
        let path = path.to_path_buf();
        move |detail: String| PlotError::Draw { path, detail }
    };
    {
        let root = BitMapBackend::new(&png, dims).into_drawing_area();
        figure.draw(&root).map_err(draw_err(&png))?;
        root.present().map_err(text).map_err(draw_err(&png))?;
    }
    {
        let root = SVGBackend::new(&svg, dims).into_drawing_area();
        figure.draw(&root).map_err(draw_err(&svg))?;
        root.present().map_err(text).map_err(draw_err(&svg))?;
    }
    Ok(PlotFiles { png, svg })
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Axis-aligned bounds that grow to include points.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    x: (f64, f64),
    y: (f64, f64),
}

impl Bounds {
    fn empty() -> Self {
        Self {
            x: (f64::INFINITY, f64::NEG_INFINITY),
            y: (f64::INFINITY, f64::NEG_INFINITY),
        }
    }

    fn add(&mut self, x: f64, y: f64) {
        // Non-finite samples are not drawn, so they must not stretch the axes either.
        if x.is_finite() && y.is_finite() {
            self.x = (self.x.0.min(x), self.x.1.max(x));
            self.y = (self.y.0.min(y), self.y.1.max(y));
        }
    }

    fn is_empty(&self) -> bool {
        self.x.0 > self.x.1
    }
}

/// A value range padded by 5 % (or ±1 around a constant), never empty or inverted.
pub(crate) fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(1.0) {
        let pad = (0.1 * lo.abs()).max(1e-3);
        return (lo - pad, hi + pad);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// The y range of a set of series, padded.
fn y_range<'a>(series: impl IntoIterator<Item = &'a [f64]>) -> (f64, f64) {
    let (lo, hi) = series
        .into_iter()
        .flatten()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(*v), hi.max(*v))
        });
    padded(lo, hi)
}

/// Time axis of the rows (first to last sample), never empty.
fn time_range(times_s: &[f64]) -> (f64, f64) {
    match (times_s.first(), times_s.last()) {
        (Some(a), Some(b)) if b > a => (*a, *b),
        (Some(a), _) => (*a, *a + 1.0),
        _ => (0.0, 1.0),
    }
}

/// Finite `(t, v)` pairs of a series; a non-finite sample is skipped rather than drawn.
fn points(times_s: &[f64], values: &[f64]) -> Vec<(f64, f64)> {
    times_s
        .iter()
        .zip(values)
        .filter(|(t, v)| t.is_finite() && v.is_finite())
        .map(|(t, v)| (*t, *v))
        .collect()
}

/// One time-series panel: several labelled lines (or one filled area) sharing a y axis,
/// with shaded bands and marked times.
pub(crate) struct Panel<'a> {
    pub(crate) title: String,
    pub(crate) y_desc: &'a str,
    pub(crate) lines: Vec<(String, RGBColor, Vec<f64>)>,
    /// Fill the area under the first line (the control-effort panel).
    pub(crate) area: bool,
    /// Value bands over time spans (a tolerance around a wanted value).
    pub(crate) bands: Vec<Band>,
    /// Marked times (a settling time).
    pub(crate) marks: Vec<Mark>,
}

impl<'a> Panel<'a> {
    /// A panel of lines, without bands or marks.
    pub(crate) fn of_lines(
        title: impl Into<String>,
        y_desc: &'a str,
        lines: Vec<(String, RGBColor, Vec<f64>)>,
    ) -> Self {
        Self {
            title: title.into(),
            y_desc,
            lines,
            area: false,
            bands: Vec::new(),
            marks: Vec::new(),
        }
    }
}

/// A shaded value band `[low, high]` from `from_s` to `to_s`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Band {
    pub(crate) from_s: f64,
    pub(crate) to_s: f64,
    pub(crate) low: f64,
    pub(crate) high: f64,
    pub(crate) label: String,
}

/// A labelled vertical line at `time_s`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Mark {
    pub(crate) time_s: f64,
    pub(crate) label: String,
}

/// A stretch of rows recorded under one step name: where a time plot draws a boundary.
#[derive(Debug, Clone, PartialEq)]
pub struct StepSpan {
    /// The step's name (or its phase label).
    pub name: String,
    /// First row's time, s.
    pub from_s: f64,
    /// Last row's time, s.
    pub to_s: f64,
}

/// The stretches of consecutive rows with one step name, in time order.
pub fn step_spans(rows: &[TelemetryRow]) -> Vec<StepSpan> {
    let mut spans: Vec<StepSpan> = Vec::new();
    for r in rows {
        match spans.last_mut() {
            Some(last) if last.name == r.step => last.to_s = r.time_s,
            _ => spans.push(StepSpan {
                name: r.step.clone(),
                from_s: r.time_s,
                to_s: r.time_s,
            }),
        }
    }
    spans
}

/// Colour of step boundaries and their labels.
const STEP_COLOR: RGBColor = RGBColor(110, 110, 110);
/// Colour of tolerance bands.
const BAND_COLOR: RGBColor = RGBColor(44, 160, 44);
/// Colour of marked times.
const MARK_COLOR: RGBColor = RGBColor(148, 103, 189);
/// Step labels narrower than this share of the time axis are left out (they would overlap).
const MIN_LABELLED_SPAN: f64 = 0.04;

/// Decimals for tick labels on an axis spanning `span`: enough to tell apart ticks about
/// `span / 10` apart, at most six.
pub(crate) fn tick_decimals(span: f64) -> usize {
    if !(span.is_finite() && span > 0.0) {
        return 2;
    }
    (1.0 - span.log10().floor()).clamp(0.0, 6.0) as usize
}

/// A tick label with `decimals` places and no negative zero ("-0.0" reads as a sign error).
pub(crate) fn tick_label(value: f64, decimals: usize) -> String {
    let s = format!("{value:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// Draws a panel; `steps` are drawn as boundaries, labelled when `label_steps`.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    times_s: &[f64],
    panel: &Panel<'_>,
    steps: &[StepSpan],
    label_steps: bool,
) -> Result<(), String> {
    let (t0, t1) = time_range(times_s);
    // An area is filled down to zero, so zero must be on the axis; bands must show whole.
    let zero: &[f64] = if panel.area { &[0.0] } else { &[] };
    let band_edges: Vec<f64> = panel.bands.iter().flat_map(|b| [b.low, b.high]).collect();
    let (y0, y1) = y_range(
        panel
            .lines
            .iter()
            .map(|(_, _, v)| v.as_slice())
            .chain([zero, band_edges.as_slice()]),
    );
    let (xd, yd) = (tick_decimals(t1 - t0), tick_decimals(y1 - y0));
    let x_fmt = move |v: &f64| tick_label(*v, xd);
    let y_fmt = move |v: &f64| tick_label(*v, yd);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, TITLE_PX))
        .margin(MARGIN_PX)
        .x_label_area_size(X_LABEL_AREA_PX)
        .y_label_area_size(Y_LABEL_AREA_PX)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(text)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(panel.y_desc)
        .x_labels(8)
        .y_labels(6)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style((FONT, LABEL_PX))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(text)?;
    for (k, b) in panel.bands.iter().enumerate() {
        let rect = Rectangle::new(
            [(b.from_s.max(t0), b.low), (b.to_s.min(t1), b.high)],
            BAND_COLOR.mix(0.15).filled(),
        );
        let drawn = chart.draw_series(std::iter::once(rect)).map_err(text)?;
        // One legend entry for all bands of a panel.
        if k == 0 {
            drawn.label(&b.label).legend(|(x, y)| {
                Rectangle::new([(x, y - 5), (x + 20, y + 5)], BAND_COLOR.mix(0.3).filled())
            });
        }
    }
    draw_steps(&mut chart, steps, (t0, t1), (y0, y1), label_steps)?;
    for m in &panel.marks {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(m.time_s, y0), (m.time_s, y1)],
                MARK_COLOR.stroke_width(2),
            )))
            .map_err(text)?;
        chart
            .draw_series(std::iter::once(Text::new(
                m.label.clone(),
                (m.time_s, y0 + 0.1 * (y1 - y0)),
                (FONT, LABEL_PX - 2).into_font().color(&MARK_COLOR),
            )))
            .map_err(text)?;
    }
    for (label, color, values) in &panel.lines {
        let pts = points(times_s, values);
        let color = *color;
        let legend = move |(x, y): (i32, i32)| {
            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
        };
        if panel.area {
            chart
                .draw_series(AreaSeries::new(pts, 0.0, color.mix(0.25)).border_style(color))
                .map_err(text)?
                .label(label)
                .legend(legend);
        } else {
            chart
                .draw_series(LineSeries::new(pts, color.stroke_width(1)))
                .map_err(text)?
                .label(label)
                .legend(legend);
        }
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    Ok(())
}

/// Dashed vertical lines where each step after the first begins, with the step's name at
/// the top of its span when `label` and the span is wide enough to hold it.
fn draw_steps<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    steps: &[StepSpan],
    (t0, t1): (f64, f64),
    (y0, y1): (f64, f64),
    label: bool,
) -> Result<(), String> {
    let style = STEP_COLOR.stroke_width(1);
    for (k, s) in steps.iter().enumerate() {
        if k > 0 {
            chart
                .draw_series(DashedLineSeries::new(
                    [(s.from_s, y0), (s.from_s, y1)],
                    6,
                    4,
                    style,
                ))
                .map_err(text)?;
        }
        let wide = (s.to_s - s.from_s) >= MIN_LABELLED_SPAN * (t1 - t0);
        if label && wide {
            chart
                .draw_series(std::iter::once(Text::new(
                    s.name.clone(),
                    (s.from_s, y1),
                    (FONT, LABEL_PX - 2)
                        .into_font()
                        .color(&STEP_COLOR)
                        .pos(Pos::new(HPos::Left, VPos::Top)),
                )))
                .map_err(text)?;
        }
    }
    Ok(())
}

/// The legend of `chart`'s labelled series at `position`, on a light box.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT, LABEL_PX))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(120, 120, 120))
        .draw()
        .map_err(text)
}

/// Panels over a shared time axis, laid out row by row in a grid, with the run's step
/// boundaries on each (labelled on the first row).
pub(crate) struct Stacked<'a> {
    pub(crate) times_s: Vec<f64>,
    pub(crate) panels: Vec<Panel<'a>>,
    /// Grid `(rows, columns)`.
    pub(crate) grid: (usize, usize),
    /// The run's steps.
    pub(crate) steps: Vec<StepSpan>,
}

impl Figure for Stacked<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(text)?;
        let columns = self.grid.1.max(1);
        let areas = root.split_evenly((self.grid.0.max(1), columns));
        for (k, (area, panel)) in areas.iter().zip(&self.panels).enumerate() {
            draw_panel(area, &self.times_s, panel, &self.steps, k < columns)?;
        }
        Ok(())
    }
}

/// The top view, in metres with equal scales on both axes: the scene, the path and its
/// reference, the start, collisions and the vehicle's outline at intervals; zoomed to the
/// action when it fills little of the arena, with the whole arena in an inset.
struct TopView<'a> {
    scene: &'a Scene,
    path: Vec<(f64, f64)>,
    reference: Vec<(f64, f64)>,
    /// Where the run started.
    start: Option<(f64, f64)>,
    /// Where the vehicle was when each collision began.
    collisions: Vec<(f64, f64)>,
    /// The vehicle's outline (world frame) at intervals along the path.
    outlines: Vec<Vec<(f64, f64)>>,
}

/// Colour of the start marker.
const START_COLOR: RGBColor = RGBColor(44, 160, 44);
/// Colour of collision markers.
const COLLISION_COLOR: RGBColor = RGBColor(214, 39, 40);
/// Colour of the vehicle's outline along the path.
const OUTLINE_COLOR: RGBColor = RGBColor(90, 90, 160);
/// Outlines drawn along a path (at even intervals of time).
const OUTLINES_PER_RUN: usize = 8;
/// The action's view is zoomed into when it spans less than this share of the arena on both
/// axes.
const ZOOM_BELOW_SHARE: f64 = 0.5;
/// The smallest zoomed view, m: a 15 cm step still shows the target beside it.
const MIN_ZOOM_SPAN_M: f64 = 1.0;
/// The inset's width as a share of the plot's.
const INSET_SHARE: f64 = 0.3;

/// Vertices of a disc as a closed polygon; 64 sides keep the chord error below 0.12 % of r.
fn disc_polygon(centre: [f64; 2], radius_m: f64) -> Vec<(f64, f64)> {
    (0..64)
        .map(|k| {
            let a = std::f64::consts::TAU * f64::from(k) / 64.0;
            (
                centre[0] + radius_m * a.cos(),
                centre[1] + radius_m * a.sin(),
            )
        })
        .collect()
}

impl TopView<'_> {
    /// Everything: the arena, its contents and the run.
    fn bounds(&self) -> Bounds {
        let mut b = self.action_bounds();
        if let Some([x0, y0, x1, y1]) = self.scene.pool {
            b.add(x0, y0);
            b.add(x1, y1);
        }
        for (_, poly) in &self.scene.polygons {
            poly.iter().for_each(|p| b.add(p[0], p[1]));
        }
        b
    }

    /// The run and its targets.
    fn action_bounds(&self) -> Bounds {
        let mut b = Bounds::empty();
        for (_, c, r) in &self.scene.discs {
            b.add(c[0] - r, c[1] - r);
            b.add(c[0] + r, c[1] + r);
        }
        self.path
            .iter()
            .chain(&self.reference)
            .chain(self.outlines.iter().flatten())
            .for_each(|p| b.add(p.0, p.1));
        b
    }

    /// The zoomed view, when the action fills little of the arena.
    fn zoom(&self) -> Option<Bounds> {
        let (all, action) = (self.bounds(), self.action_bounds());
        if all.is_empty() || action.is_empty() {
            return None;
        }
        let grown = |(lo, hi): (f64, f64)| {
            let (c, half) = (0.5 * (lo + hi), 0.5 * (hi - lo).max(MIN_ZOOM_SPAN_M));
            (c - half, c + half)
        };
        let zoomed = Bounds {
            x: grown(action.x),
            y: grown(action.y),
        };
        let share =
            |(lo, hi): (f64, f64), (alo, ahi): (f64, f64)| (hi - lo) / (ahi - alo).max(1e-9);
        (share(zoomed.x, all.x) < ZOOM_BELOW_SHARE && share(zoomed.y, all.y) < ZOOM_BELOW_SHARE)
            .then_some(zoomed)
    }
}

/// Widens the shorter of two spans about its centre so that metres per pixel match on both
/// axes (an equal-aspect top view: circles stay circles).
fn equal_aspect(b: Bounds, plot_w_px: f64, plot_h_px: f64) -> ((f64, f64), (f64, f64)) {
    let (x0, x1) = padded(b.x.0, b.x.1);
    let (y0, y1) = padded(b.y.0, b.y.1);
    let m_per_px = ((x1 - x0) / plot_w_px).max((y1 - y0) / plot_h_px);
    let grow = |lo: f64, hi: f64, px: f64| {
        let c = 0.5 * (lo + hi);
        let half = 0.5 * m_per_px * px;
        (c - half, c + half)
    };
    (grow(x0, x1, plot_w_px), grow(y0, y1, plot_h_px))
}

/// The pool's four walls `[x_min, y_min, x_max, y_max]` cut to the view `((x0, x1), (y0,
/// y1))`: the parts inside it, as segments.
fn clipped_walls(pool: [f64; 4], view: ((f64, f64), (f64, f64))) -> Vec<[(f64, f64); 2]> {
    let [px0, py0, px1, py1] = pool;
    let ((x0, x1), (y0, y1)) = view;
    let inside = |v: f64, (lo, hi): (f64, f64)| (lo..=hi).contains(&v);
    let cut = |(a, b): (f64, f64), (lo, hi): (f64, f64)| (a.max(lo), b.min(hi));
    let mut walls = Vec::new();
    for y in [py0, py1] {
        let (a, b) = cut((px0, px1), (x0, x1));
        if inside(y, (y0, y1)) && a < b {
            walls.push([(a, y), (b, y)]);
        }
    }
    for x in [px0, px1] {
        let (a, b) = cut((py0, py1), (y0, y1));
        if inside(x, (x0, x1)) && a < b {
            walls.push([(x, a), (x, b)]);
        }
    }
    walls
}

/// A top-view chart's coordinates.
type TopChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A legend entry drawn as a short line.
fn line_legend(style: ShapeStyle) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style)
}

impl TopView<'_> {
    /// The scene: polygons and discs with their labels (when `labels`), the pool walls.
    fn draw_scene<DB: DrawingBackend>(
        &self,
        chart: &mut TopChart<'_, DB>,
        labels: bool,
    ) -> Result<(), String> {
        let font = (FONT, LABEL_PX - 2)
            .into_font()
            .color(&RGBColor(60, 60, 60));
        for (label, poly) in &self.scene.polygons {
            let pts: Vec<(f64, f64)> = poly.iter().map(|p| (p[0], p[1])).collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    pts.clone(),
                    POLYGON_COLOR.mix(0.35).filled(),
                )))
                .map_err(text)?;
            let mut outline = pts.clone();
            if let Some(first) = outline.first().copied() {
                outline.push(first);
            }
            chart
                .draw_series(std::iter::once(PathElement::new(outline, POLYGON_COLOR)))
                .map_err(text)?;
            if labels && !pts.is_empty() {
                let n = pts.len() as f64;
                let c = pts
                    .iter()
                    .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
                chart
                    .draw_series(std::iter::once(Text::new(label.clone(), c, font.clone())))
                    .map_err(text)?;
            }
        }
        for (label, centre, radius_m) in &self.scene.discs {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    disc_polygon(*centre, *radius_m),
                    DISC_COLOR.mix(0.6).filled(),
                )))
                .map_err(text)?;
            if labels {
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("target {label}"),
                        (centre[0] + radius_m, centre[1] + radius_m),
                        font.clone(),
                    )))
                    .map_err(text)?;
            }
        }
        if let Some(pool) = self.scene.pool {
            let wall = rgb(POOL_COLOR).stroke_width(2);
            // Only the walls (and their parts) inside the view: a zoomed view is drawn
            // clamped to its edges, where a wall outside it would show as a false border.
            let (xs, ys) = (
                chart.plotting_area().get_x_range(),
                chart.plotting_area().get_y_range(),
            );
            let walls = clipped_walls(pool, ((xs.start, xs.end), (ys.start, ys.end)));
            chart
                .draw_series(
                    walls
                        .into_iter()
                        .map(|w| PathElement::new(w.to_vec(), wall)),
                )
                .map_err(text)?
                .label("pool")
                .legend(line_legend(wall));
        }
        Ok(())
    }

    /// The run: outlines, reference, path, start and collisions, with legend entries.
    fn draw_run<DB: DrawingBackend>(&self, chart: &mut TopChart<'_, DB>) -> Result<(), String> {
        for (k, outline) in self.outlines.iter().enumerate() {
            let mut closed = outline.clone();
            if let Some(first) = closed.first().copied() {
                closed.push(first);
            }
            let style = OUTLINE_COLOR.mix(0.7).stroke_width(1);
            let drawn = chart
                .draw_series(std::iter::once(PathElement::new(closed, style)))
                .map_err(text)?;
            if k == 0 {
                drawn.label("vehicle outline").legend(line_legend(style));
            }
        }
        let reference = rgb(REFERENCE_COLOR).stroke_width(2);
        chart
            .draw_series(LineSeries::new(self.reference.iter().copied(), reference))
            .map_err(text)?
            .label("reference")
            .legend(line_legend(reference));
        let path = rgb(PATH_COLOR).stroke_width(2);
        chart
            .draw_series(LineSeries::new(self.path.iter().copied(), path))
            .map_err(text)?
            .label("path")
            .legend(line_legend(path));
        if let Some(start) = self.start {
            chart
                .draw_series(std::iter::once(Circle::new(start, 6, START_COLOR.filled())))
                .map_err(text)?
                .label("start")
                .legend(|(x, y)| Circle::new((x + 10, y), 5, START_COLOR.filled()));
        }
        if !self.collisions.is_empty() {
            chart
                .draw_series(
                    self.collisions
                        .iter()
                        .map(|p| Cross::new(*p, 7, COLLISION_COLOR.stroke_width(3))),
                )
                .map_err(text)?
                .label("collision")
                .legend(|(x, y)| Cross::new((x + 10, y), 5, COLLISION_COLOR.stroke_width(2)));
        }
        Ok(())
    }

    /// The whole arena, small, in the lower left of `area`, with the zoomed view outlined.
    fn draw_inset<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        zoomed: ((f64, f64), (f64, f64)),
    ) -> Result<(), String> {
        let (w, h) = area.dim_in_pixel();
        let all = self.bounds();
        let (ax, ay) = (padded(all.x.0, all.x.1), padded(all.y.0, all.y.1));
        let inset_w = (f64::from(w) * INSET_SHARE).max(60.0);
        let inset_h = (inset_w * (ay.1 - ay.0) / (ax.1 - ax.0).max(1e-9)).min(0.45 * f64::from(h));
        let inset_w = inset_h * (ax.1 - ax.0) / (ay.1 - ay.0).max(1e-9);
        let left = MARGIN_PX + Y_LABEL_AREA_PX + 8;
        let top = h.saturating_sub(MARGIN_PX + X_LABEL_AREA_PX + 8 + inset_h as u32);
        let inset = area
            .clone()
            .shrink((left, top), (inset_w as u32, inset_h as u32));
        inset.fill(&WHITE).map_err(text)?;
        let mut chart = ChartBuilder::on(&inset)
            .build_cartesian_2d(ax.0..ax.1, ay.0..ay.1)
            .map_err(text)?;
        self.draw_scene(&mut chart, false)?;
        chart
            .draw_series(LineSeries::new(self.path.iter().copied(), rgb(PATH_COLOR)))
            .map_err(text)?;
        let ((x0, x1), (y0, y1)) = zoomed;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(x0, y0), (x1, y1)],
                COLLISION_COLOR.stroke_width(2),
            )))
            .map_err(text)?;
        let (iw, ih) = inset.dim_in_pixel();
        inset
            .draw(&Rectangle::new(
                [(0, 0), (iw as i32 - 1, ih as i32 - 1)],
                RGBColor(120, 120, 120).stroke_width(1),
            ))
            .map_err(text)?;
        Ok(())
    }
}

impl Figure for TopView<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(text)?;
        let zoom = self.zoom();
        let title = if zoom.is_some() {
            "Top view (zoomed; the whole arena inset)"
        } else {
            "Top view"
        };
        let area = root.titled(title, (FONT, TITLE_PX)).map_err(text)?;
        let (w, h) = area.dim_in_pixel();
        // The plotting area is what remains after the margins and the label areas; the
        // aspect correction needs its exact pixel size.
        let plot_w = f64::from(w.saturating_sub(2 * MARGIN_PX + Y_LABEL_AREA_PX).max(1));
        let plot_h = f64::from(h.saturating_sub(2 * MARGIN_PX + X_LABEL_AREA_PX).max(1));
        let mut b = zoom.unwrap_or_else(|| self.bounds());
        if b.is_empty() {
            b.add(-1.0, -1.0);
            b.add(1.0, 1.0);
        }
        let ((x0, x1), (y0, y1)) = equal_aspect(b, plot_w, plot_h);
        let (xd, yd) = (tick_decimals(x1 - x0), tick_decimals(y1 - y0));
        let x_fmt = move |v: &f64| tick_label(*v, xd);
        let y_fmt = move |v: &f64| tick_label(*v, yd);
        let mut chart = ChartBuilder::on(&area)
            .margin(MARGIN_PX)
            .x_label_area_size(X_LABEL_AREA_PX)
            .y_label_area_size(Y_LABEL_AREA_PX)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(text)?;
        chart
            .configure_mesh()
            .x_desc("x east (m)")
            .y_desc("y north (m)")
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .label_style((FONT, LABEL_PX))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(text)?;
        self.draw_scene(&mut chart, true)?;
        self.draw_run(&mut chart)?;
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        if zoom.is_some() {
            self.draw_inset(&area, ((x0, x1), (y0, y1)))?;
        }
        Ok(())
    }
}

fn finite_xy(p: &[f64; 3]) -> Option<(f64, f64)> {
    (p[0].is_finite() && p[1].is_finite()).then_some((p[0], p[1]))
}

/// The scene's footprint placed at the poses of rows at even intervals of the run
/// ([`OUTLINES_PER_RUN`] of them, the first at the start).
fn outlines(scene: &Scene, rows: &[TelemetryRow]) -> Vec<Vec<(f64, f64)>> {
    let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
        return Vec::new();
    };
    if scene.footprint.is_empty() {
        return Vec::new();
    }
    let every_s = ((last.time_s - first.time_s) / OUTLINES_PER_RUN as f64).max(1e-9);
    let mut next_s = first.time_s;
    let mut out = Vec::new();
    for r in rows {
        if r.time_s + 1e-9 < next_s || finite_xy(&r.pose).is_none() {
            continue;
        }
        next_s += every_s;
        let (c, s) = (r.pose[2].cos(), r.pose[2].sin());
        for poly in &scene.footprint {
            out.push(
                poly.iter()
                    .map(|p| {
                        (
                            r.pose[0] + c * p[0] - s * p[1],
                            r.pose[1] + s * p[0] + c * p[1],
                        )
                    })
                    .collect(),
            );
        }
    }
    out
}

/// Where the vehicle was (the row at or after the event) when each collision began.
fn collision_points(rows: &[TelemetryRow], events: &[Event]) -> Vec<(f64, f64)> {
    events
        .iter()
        .filter(|e| e.kind == EventKind::Collision)
        .filter_map(|e| {
            let k = rows.partition_point(|r| r.time_s < e.time_s - 1e-9);
            rows.get(k.min(rows.len().saturating_sub(1)))
                .and_then(|r| finite_xy(&r.pose))
        })
        .collect()
}

/// Top view (`top_view.png`, `top_view.svg`) at the default size: the true path, the
/// reference path, the start, the vehicle's outline at intervals, collisions (from
/// `events`), the pool walls, the scene's labelled polygons and targets; metres, equal
/// scales, zoomed to the action with an inset of the arena when the action is small in it.
///
/// # Errors
/// See [`plot_top_view_sized`].
pub fn plot_top_view(
    dir: impl AsRef<Path>,
    scene: &Scene,
    rows: &[TelemetryRow],
    events: &[Event],
) -> Result<PlotFiles, PlotError> {
    plot_top_view_sized(dir, scene, rows, events, PlotSize::default())
}

/// [`plot_top_view`] at a chosen size.
///
/// # Errors
/// [`PlotError::BadSize`] for a size outside [`PlotSize::MIN_PX`]..=[`PlotSize::MAX_PX`],
/// [`PlotError::Font`], [`PlotError::CreateDir`] or [`PlotError::Draw`] naming the file.
pub fn plot_top_view_sized(
    dir: impl AsRef<Path>,
    scene: &Scene,
    rows: &[TelemetryRow],
    events: &[Event],
    size: PlotSize,
) -> Result<PlotFiles, PlotError> {
    let figure = TopView {
        scene,
        path: rows.iter().filter_map(|r| finite_xy(&r.pose)).collect(),
        reference: rows
            .iter()
            .filter_map(|r| r.reference.as_ref().and_then(finite_xy))
            .collect(),
        start: rows.first().and_then(|r| finite_xy(&r.pose)),
        collisions: collision_points(rows, events),
        outlines: outlines(scene, rows),
    };
    render(dir.as_ref(), "top_view", size, &figure)
}

/// Distance and heading tracking errors over time (`errors.png`, `errors.svg`), two panels,
/// over the rows that have a reference; at the default size.
///
/// # Errors
/// See [`plot_top_view_sized`].
pub fn plot_errors(dir: impl AsRef<Path>, rows: &[TelemetryRow]) -> Result<PlotFiles, PlotError> {
    plot_errors_sized(dir, rows, PlotSize::default())
}

/// [`plot_errors`] at a chosen size.
///
/// # Errors
/// See [`plot_top_view_sized`].
pub fn plot_errors_sized(
    dir: impl AsRef<Path>,
    rows: &[TelemetryRow],
    size: PlotSize,
) -> Result<PlotFiles, PlotError> {
    let e = tracking_errors(rows);
    let figure = Stacked {
        times_s: e.time_s,
        panels: vec![
            Panel::of_lines(
                "Distance error",
                "distance (m)",
                vec![("|p - p_d|".into(), SERIES[0], e.distance_m)],
            ),
            Panel::of_lines(
                "Heading error",
                "psi - psi_d (rad)",
                vec![("psi - psi_d".into(), SERIES[1], e.heading_rad)],
            ),
        ],
        grid: (2, 1),
        steps: step_spans(rows),
    };
    render(dir.as_ref(), "errors", size, &figure)
}

/// The four thrusts and the control effort `sum f_i^2` over time (`effort.png`,
/// `effort.svg`), two panels; at the default size.
///
/// # Errors
/// See [`plot_top_view_sized`].
pub fn plot_effort(dir: impl AsRef<Path>, rows: &[TelemetryRow]) -> Result<PlotFiles, PlotError> {
    plot_effort_sized(dir, rows, PlotSize::default())
}

/// [`plot_effort`] at a chosen size.
///
/// # Errors
/// See [`plot_top_view_sized`].
pub fn plot_effort_sized(
    dir: impl AsRef<Path>,
    rows: &[TelemetryRow],
    size: PlotSize,
) -> Result<PlotFiles, PlotError> {
    let times_s: Vec<f64> = rows.iter().map(|r| r.time_s).collect();
    let thrusts = (0..4)
        .map(|i| {
            (
                format!("f{}", i + 1),
                SERIES[i],
                rows.iter().map(|r| r.thrust_n[i]).collect(),
            )
        })
        .collect();
    let figure = Stacked {
        times_s,
        panels: vec![
            Panel::of_lines("Thrusts", "thrust (N)", thrusts),
            Panel {
                area: true,
                ..Panel::of_lines(
                    "Control effort",
                    "sum f^2 (N^2)",
                    vec![("sum f^2".into(), SERIES[0], control_effort(rows))],
                )
            },
        ],
        grid: (2, 1),
        steps: step_spans(rows),
    };
    render(dir.as_ref(), "effort", size, &figure)
}

/// The sixteen joint angles over time (`joints.png`, `joints.svg`), one panel per leg with
/// HEE, HFE, KFE and AEE; at the default size. Worth drawing only when the legs move.
///
/// # Errors
/// See [`plot_top_view_sized`].
pub fn plot_joints(dir: impl AsRef<Path>, rows: &[TelemetryRow]) -> Result<PlotFiles, PlotError> {
    plot_joints_sized(dir, rows, PlotSize::default())
}

/// [`plot_joints`] at a chosen size.
///
/// # Errors
/// See [`plot_top_view_sized`].
pub fn plot_joints_sized(
    dir: impl AsRef<Path>,
    rows: &[TelemetryRow],
    size: PlotSize,
) -> Result<PlotFiles, PlotError> {
    const JOINTS: [&str; 4] = ["HEE", "HFE", "KFE", "AEE"];
    let times_s: Vec<f64> = rows.iter().map(|r| r.time_s).collect();
    let panels = (0..4)
        .map(|leg| {
            Panel::of_lines(
                format!("Leg {}", leg + 1),
                "angle (rad)",
                (0..4)
                    .map(|j| {
                        (
                            JOINTS[j].to_string(),
                            SERIES[j],
                            rows.iter().map(|r| r.joints_rad[leg][j]).collect(),
                        )
                    })
                    .collect(),
            )
        })
        .collect();
    // Two by two: four stacked panels leave too little height for four legend entries.
    let figure = Stacked {
        times_s,
        panels,
        grid: (2, 2),
        steps: step_spans(rows),
    };
    render(dir.as_ref(), "joints", size, &figure)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_aspect_matches_metres_per_pixel() {
        let mut b = Bounds::empty();
        b.add(0.0, 0.0);
        b.add(6.0, 2.0);
        let ((x0, x1), (y0, y1)) = equal_aspect(b, 800.0, 400.0);
        assert!(((x1 - x0) / 800.0 - (y1 - y0) / 400.0).abs() < 1e-12);
        // The data still fits, centred.
        assert!(x0 <= 0.0 && x1 >= 6.0 && y0 <= 0.0 && y1 >= 2.0);
        assert!((0.5 * (y0 + y1) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn pool_walls_are_cut_to_the_view() {
        let pool = [0.0, 0.0, 6.0, 6.0];
        assert!(clipped_walls(pool, ((1.0, 2.0), (1.0, 2.0))).is_empty());
        assert_eq!(
            clipped_walls(pool, ((-1.0, 2.0), (5.0, 7.0))),
            vec![[(0.0, 6.0), (2.0, 6.0)], [(0.0, 5.0), (0.0, 6.0)]]
        );
        assert_eq!(clipped_walls(pool, ((-1.0, 7.0), (-1.0, 7.0))).len(), 4);
    }

    #[test]
    fn ranges_never_collapse() {
        assert_eq!(padded(f64::INFINITY, f64::NEG_INFINITY), (0.0, 1.0));
        let (a, b) = padded(2.0, 2.0);
        assert!(a < 2.0 && b > 2.0);
        let (a, b) = y_range([[f64::NAN, 1.0, 3.0].as_slice()]);
        assert!((a - 0.9).abs() < 1e-12 && (b - 3.1).abs() < 1e-12);
    }

    #[test]
    fn tick_labels_have_no_negative_zero() {
        assert_eq!(tick_label(-1e-9, 2), "0.00");
        assert_eq!(tick_label(-0.25, 2), "-0.25");
        // Ticks about 0.2, 10 and 0.005 apart.
        assert_eq!(tick_decimals(2.0), 1);
        assert_eq!(tick_decimals(120.0), 0);
        assert_eq!(tick_decimals(0.05), 3);
    }

    #[test]
    fn sizes_out_of_range_are_rejected() {
        let tiny = PlotSize {
            width_px: 10,
            height_px: 600,
        };
        assert!(matches!(tiny.check(), Err(PlotError::BadSize { .. })));
        assert!(PlotSize::default().check().is_ok());
    }
}
