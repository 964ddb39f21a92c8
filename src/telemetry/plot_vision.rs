//! The camera's figures for one run: the camera-to-body errors `x_e`, `y_e`, `psi_e` over
//! time with each settle step's tolerance band and settling times (`camera_errors`), and the
//! tag detections with the target filter's state (`detection`). Both carry the run's step
//! boundaries, as every time plot does.

use std::path::Path;

use super::plot::{
    render, step_spans, Band, Mark, Panel, PlotError, PlotFiles, PlotSize, Stacked, StepSpan,
    SERIES,
};
use super::record::TelemetryRow;

/// What a settle step was scored against, for its band and marks on the camera-error plot.
#[derive(Debug, Clone, PartialEq)]
pub struct SettleBand {
    /// The step's name.
    pub step: String,
    /// When its scored run started, s.
    pub started_s: f64,
    /// The wanted error `[x_e, y_e, psi_e]` (m, m, rad).
    pub wanted: [f64; 3],
    /// Tolerance on each axis around `wanted`.
    pub tolerance: [f64; 3],
    /// Settling time of each axis from `started_s`, s (`None`: never).
    pub settling_time_s: [Option<f64>; 3],
}

/// Axis names and units of the camera error.
const AXES: [(&str, &str); 3] = [
    ("x_e", "x_e (m)"),
    ("y_e", "y_e (m)"),
    ("psi_e", "psi_e (rad)"),
];

/// The end of the span of rows of `band`'s step that holds its start.
fn band_end(spans: &[StepSpan], band: &SettleBand) -> f64 {
    spans
        .iter()
        .filter(|s| s.name == band.step && s.to_s >= band.started_s - 1e-9)
        .map(|s| s.to_s)
        .next()
        .unwrap_or(band.started_s)
}

/// The camera errors over time (`camera_errors.png`, `camera_errors.svg`): one panel per
/// axis, the error where the target is tracked, each settle step's band `wanted ±
/// tolerance` over its span and a mark at each axis's settling time; default size.
///
/// # Errors
/// See [`super::plot::plot_top_view_sized`].
pub fn plot_camera_errors(
    dir: impl AsRef<Path>,
    rows: &[TelemetryRow],
    settles: &[SettleBand],
) -> Result<PlotFiles, PlotError> {
    plot_camera_errors_sized(dir, rows, settles, PlotSize::default())
}

/// [`plot_camera_errors`] at a chosen size.
///
/// # Errors
/// See [`super::plot::plot_top_view_sized`].
pub fn plot_camera_errors_sized(
    dir: impl AsRef<Path>,
    rows: &[TelemetryRow],
    settles: &[SettleBand],
    size: PlotSize,
) -> Result<PlotFiles, PlotError> {
    let steps = step_spans(rows);
    let panels = AXES
        .iter()
        .enumerate()
        .map(|(axis, (name, unit))| {
            let values = rows
                .iter()
                .map(|r| r.target_error_body.map_or(f64::NAN, |e| e[axis]))
                .collect();
            let mut panel = Panel::of_lines(
                format!("Camera error {name}"),
                unit,
                vec![(name.to_string(), SERIES[axis], values)],
            );
            for b in settles {
                let (wanted, tol) = (b.wanted[axis], b.tolerance[axis]);
                panel.bands.push(Band {
                    from_s: b.started_s,
                    to_s: band_end(&steps, b),
                    low: wanted - tol,
                    high: wanted + tol,
                    label: "tolerance".into(),
                });
                if let Some(t) = b.settling_time_s[axis] {
                    panel.marks.push(Mark {
                        time_s: b.started_s + t,
                        label: format!("settled {t:.1} s"),
                    });
                }
            }
            panel
        })
        .collect();
    let figure = Stacked {
        times_s: rows.iter().map(|r| r.time_s).collect(),
        panels,
        grid: (3, 1),
        steps,
    };
    render(dir.as_ref(), "camera_errors", size, &figure)
}

/// The frames with a detection in the [`DETECTION_WINDOW_S`] up to each row, per second.
/// (Frames arrive slower than control ticks, so a tick's own flag is mostly "no frame".)
pub fn detection_rate_hz(rows: &[TelemetryRow]) -> Vec<f64> {
    let mut first = 0;
    let mut count = 0usize;
    rows.iter()
        .enumerate()
        .map(|(k, r)| {
            count += usize::from(r.tag_detected);
            while rows[first].time_s <= r.time_s - DETECTION_WINDOW_S {
                count -= usize::from(rows[first].tag_detected);
                first += 1;
            }
            debug_assert!(first <= k);
            count as f64 / DETECTION_WINDOW_S
        })
        .collect()
}

/// The window of [`detection_rate_hz`], s.
pub const DETECTION_WINDOW_S: f64 = 1.0;

/// Tag detections and the target filter's state over time (`detection.png`,
/// `detection.svg`): detections per second, whether the filter tracked the target, and the
/// filtered distance to it (`|(x_e, y_e)|`); default size.
///
/// # Errors
/// See [`super::plot::plot_top_view_sized`].
pub fn plot_detection(
    dir: impl AsRef<Path>,
    rows: &[TelemetryRow],
) -> Result<PlotFiles, PlotError> {
    plot_detection_sized(dir, rows, PlotSize::default())
}

/// [`plot_detection`] at a chosen size.
///
/// # Errors
/// See [`super::plot::plot_top_view_sized`].
pub fn plot_detection_sized(
    dir: impl AsRef<Path>,
    rows: &[TelemetryRow],
    size: PlotSize,
) -> Result<PlotFiles, PlotError> {
    let distance = rows
        .iter()
        .map(|r| r.target_error_body.map_or(f64::NAN, |e| e[0].hypot(e[1])))
        .collect();
    let panels = vec![
        Panel {
            area: true,
            ..Panel::of_lines(
                "Tag detections",
                "detections per second",
                vec![("detections/s".into(), SERIES[0], detection_rate_hz(rows))],
            )
        },
        Panel {
            area: true,
            ..Panel::of_lines(
                "Target tracked by the filter",
                "tracked (1) or lost (0)",
                vec![(
                    "tracked".into(),
                    SERIES[2],
                    rows.iter()
                        .map(|r| f64::from(u8::from(r.target_tracked)))
                        .collect(),
                )],
            )
        },
        Panel::of_lines(
            "Filtered distance to the target",
            "|(x_e, y_e)| (m)",
            vec![("distance".into(), SERIES[1], distance)],
        ),
    ];
    let figure = Stacked {
        times_s: rows.iter().map(|r| r.time_s).collect(),
        panels,
        grid: (3, 1),
        steps: step_spans(rows),
    };
    render(dir.as_ref(), "detection", size, &figure)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(time_s: f64, detected: bool) -> TelemetryRow {
        TelemetryRow {
            time_s,
            tag_detected: detected,
            ..TelemetryRow::default()
        }
    }

    #[test]
    fn the_detection_rate_counts_the_last_second_by_brute_force() {
        // 50 Hz ticks, a detection on every third: 16 or 17 per second once a second is in.
        let rows: Vec<TelemetryRow> = (0..500)
            .map(|k| row(f64::from(k) * 0.02, k % 3 == 0))
            .collect();
        let rate = detection_rate_hz(&rows);
        for (k, r) in rows.iter().enumerate() {
            let brute = rows
                .iter()
                .filter(|o| o.tag_detected && o.time_s > r.time_s - 1.0 && o.time_s <= r.time_s)
                .count() as f64;
            assert_eq!(rate[k], brute, "row {k}");
        }
        assert!(rate[400] == 16.0 || rate[400] == 17.0, "{}", rate[400]);
    }
}
