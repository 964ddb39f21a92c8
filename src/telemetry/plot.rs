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

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Serialize;
use thiserror::Error;

use super::record::{Scene, TelemetryRow};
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

/// One time-series panel: several labelled lines (or one filled area) sharing a y axis.
struct Panel<'a> {
    title: String,
    y_desc: &'a str,
    lines: Vec<(String, RGBColor, Vec<f64>)>,
    /// Fill the area under the first line (the control-effort panel).
    area: bool,
}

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

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    times_s: &[f64],
    panel: &Panel<'_>,
) -> Result<(), String> {
    let (t0, t1) = time_range(times_s);
    // An area is filled down to zero, so zero must be on the axis.
    let zero: &[f64] = if panel.area { &[0.0] } else { &[] };
    let (y0, y1) = y_range(
        panel
            .lines
            .iter()
            .map(|(_, _, v)| v.as_slice())
            .chain(std::iter::once(zero)),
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
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, LABEL_PX))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(120, 120, 120))
        .draw()
        .map_err(text)?;
    Ok(())
}

/// Panels over a shared time axis, laid out row by row in a grid.
struct Stacked<'a> {
    times_s: Vec<f64>,
    panels: Vec<Panel<'a>>,
    /// Grid `(rows, columns)`.
    grid: (usize, usize),
}

impl Figure for Stacked<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(text)?;
        let areas = root.split_evenly((self.grid.0.max(1), self.grid.1.max(1)));
        for (area, panel) in areas.iter().zip(&self.panels) {
            draw_panel(area, &self.times_s, panel)?;
        }
        Ok(())
    }
}

/// The top view, in metres with equal scales on both axes.
struct TopView<'a> {
    scene: &'a Scene,
    path: Vec<(f64, f64)>,
    reference: Vec<(f64, f64)>,
}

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
    fn bounds(&self) -> Bounds {
        let mut b = Bounds::empty();
        if let Some([x0, y0, x1, y1]) = self.scene.pool {
            b.add(x0, y0);
            b.add(x1, y1);
        }
        for (_, poly) in &self.scene.polygons {
            poly.iter().for_each(|p| b.add(p[0], p[1]));
        }
        for (_, c, r) in &self.scene.discs {
            b.add(c[0] - r, c[1] - r);
            b.add(c[0] + r, c[1] + r);
        }
        self.path
            .iter()
            .chain(&self.reference)
            .for_each(|p| b.add(p.0, p.1));
        b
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

impl Figure for TopView<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(text)?;
        let area = root.titled("Top view", (FONT, TITLE_PX)).map_err(text)?;
        let (w, h) = area.dim_in_pixel();
        // The plotting area is what remains after the margins and the label areas; the
        // aspect correction needs its exact pixel size.
        let plot_w = f64::from(w.saturating_sub(2 * MARGIN_PX + Y_LABEL_AREA_PX).max(1));
        let plot_h = f64::from(h.saturating_sub(2 * MARGIN_PX + X_LABEL_AREA_PX).max(1));
        let mut b = self.bounds();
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
        for (_, poly) in &self.scene.polygons {
            let pts: Vec<(f64, f64)> = poly.iter().map(|p| (p[0], p[1])).collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    pts.clone(),
                    POLYGON_COLOR.mix(0.35).filled(),
                )))
                .map_err(text)?;
            let mut outline = pts;
            if let Some(first) = outline.first().copied() {
                outline.push(first);
            }
            chart
                .draw_series(std::iter::once(PathElement::new(outline, POLYGON_COLOR)))
                .map_err(text)?;
        }
        for (_, centre, radius_m) in &self.scene.discs {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    disc_polygon(*centre, *radius_m),
                    DISC_COLOR.mix(0.6).filled(),
                )))
                .map_err(text)?;
        }
        if let Some([px0, py0, px1, py1]) = self.scene.pool {
            let wall = rgb(POOL_COLOR).stroke_width(2);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(px0, py0), (px1, py0), (px1, py1), (px0, py1), (px0, py0)],
                    wall,
                )))
                .map_err(text)?
                .label("pool")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], wall));
        }
        let reference = rgb(REFERENCE_COLOR).stroke_width(2);
        chart
            .draw_series(LineSeries::new(self.reference.iter().copied(), reference))
            .map_err(text)?
            .label("reference")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], reference));
        let path = rgb(PATH_COLOR).stroke_width(2);
        chart
            .draw_series(LineSeries::new(self.path.iter().copied(), path))
            .map_err(text)?
            .label("path")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], path));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, LABEL_PX))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(120, 120, 120))
            .draw()
            .map_err(text)?;
        Ok(())
    }
}

fn finite_xy(p: &[f64; 3]) -> Option<(f64, f64)> {
    (p[0].is_finite() && p[1].is_finite()).then_some((p[0], p[1]))
}

/// Top view (`top_view.png`, `top_view.svg`) at the default size: the true path, the
/// reference path, the pool walls, the scene's polygons and discs; metres, equal scales.
///
/// # Errors
/// See [`plot_top_view_sized`].
pub fn plot_top_view(
    dir: impl AsRef<Path>,
    scene: &Scene,
    rows: &[TelemetryRow],
) -> Result<PlotFiles, PlotError> {
    plot_top_view_sized(dir, scene, rows, PlotSize::default())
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
    size: PlotSize,
) -> Result<PlotFiles, PlotError> {
    let figure = TopView {
        scene,
        path: rows.iter().filter_map(|r| finite_xy(&r.pose)).collect(),
        reference: rows
            .iter()
            .filter_map(|r| r.reference.as_ref().and_then(finite_xy))
            .collect(),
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
            Panel {
                title: "Distance error".into(),
                y_desc: "distance (m)",
                lines: vec![("|p - p_d|".into(), SERIES[0], e.distance_m)],
                area: false,
            },
            Panel {
                title: "Heading error".into(),
                y_desc: "psi - psi_d (rad)",
                lines: vec![("psi - psi_d".into(), SERIES[1], e.heading_rad)],
                area: false,
            },
        ],
        grid: (2, 1),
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
            Panel {
                title: "Thrusts".into(),
                y_desc: "thrust (N)",
                lines: thrusts,
                area: false,
            },
            Panel {
                title: "Control effort".into(),
                y_desc: "sum f^2 (N^2)",
                lines: vec![("sum f^2".into(), SERIES[0], control_effort(rows))],
                area: true,
            },
        ],
        grid: (2, 1),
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
        .map(|leg| Panel {
            title: format!("Leg {}", leg + 1),
            y_desc: "angle (rad)",
            lines: (0..4)
                .map(|j| {
                    (
                        JOINTS[j].to_string(),
                        SERIES[j],
                        rows.iter().map(|r| r.joints_rad[leg][j]).collect(),
                    )
                })
                .collect(),
            area: false,
        })
        .collect();
    // Two by two: four stacked panels leave too little height for four legend entries.
    let figure = Stacked {
        times_s,
        panels,
        grid: (2, 2),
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
