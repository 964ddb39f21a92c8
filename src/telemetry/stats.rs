//! Run statistics: the paper's error table (tab:track_error: mean, standard deviation,
//! minimum, median, maximum and Q3 - Q1 of the distance and heading errors), the control
//! effort series it plots (sum of squared thrusts, N^2), mean absolute error and settling
//! time. Everything here serialises for `summary.json`.
//!
//! Conventions, fixed here because the paper does not state them:
//! - standard deviation is the sample one (divisor `n - 1`; 0 for a single sample);
//! - quantiles interpolate linearly between order statistics (Hyndman-Fan type 7, numpy's
//!   default): `q(p) = s[floor(h)] + (h - floor(h)) (s[floor(h)+1] - s[floor(h)])` with
//!   `h = (n - 1) p` over the sorted samples `s`.

use serde::Serialize;
use thiserror::Error;

use super::record::TelemetryRow;
use crate::model::pose::wrap_angle;

/// Why a statistic could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StatsError {
    /// No samples to summarise.
    #[error("no samples for {what}")]
    Empty {
        /// The quantity that had no samples.
        what: &'static str,
    },
    /// A sample is NaN or infinite.
    #[error("{what}: sample {index} is not finite ({value})")]
    NonFinite {
        /// The quantity.
        what: &'static str,
        /// Index of the offending sample.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Two series that must pair up have different lengths.
    #[error("{what}: {left} times but {right} values")]
    LengthMismatch {
        /// The quantity.
        what: &'static str,
        /// Length of the first series.
        left: usize,
        /// Length of the second series.
        right: usize,
    },
    /// A parameter is out of range.
    #[error("{what} must be finite and non-negative, got {value}")]
    BadParameter {
        /// The parameter.
        what: &'static str,
        /// Its value.
        value: f64,
    },
}

/// Summary of one error series, as in a row of the paper's tab:track_error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (divisor `n - 1`).
    pub sd: f64,
    /// Smallest sample.
    pub min: f64,
    /// Median (type-7 quantile at 0.5).
    pub median: f64,
    /// Largest sample.
    pub max: f64,
    /// Interquartile range Q3 - Q1 (type-7 quantiles).
    pub iqr: f64,
    /// Number of samples.
    pub count: usize,
}

impl ErrorStats {
    /// Summarises `samples`; `what` names the series in errors.
    ///
    /// # Errors
    /// [`StatsError::Empty`] for no samples, [`StatsError::NonFinite`] for a NaN or infinite
    /// sample (it would make every order statistic meaningless).
    pub fn from_samples(what: &'static str, samples: &[f64]) -> Result<Self, StatsError> {
        check_finite(what, samples)?;
        if samples.is_empty() {
            return Err(StatsError::Empty { what });
        }
        let mut sorted = samples.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let mean = sorted.iter().sum::<f64>() / n as f64;
        let sd = if n > 1 {
            let ss: f64 = sorted.iter().map(|x| (x - mean).powi(2)).sum();
            (ss / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Ok(Self {
            mean,
            sd,
            min: sorted[0],
            median: quantile_sorted(&sorted, 0.5),
            max: sorted[n - 1],
            iqr: quantile_sorted(&sorted, 0.75) - quantile_sorted(&sorted, 0.25),
            count: n,
        })
    }
}

fn check_finite(what: &'static str, samples: &[f64]) -> Result<(), StatsError> {
    match samples.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(StatsError::NonFinite {
            what,
            index,
            value: samples[index],
        }),
        None => Ok(()),
    }
}

/// Type-7 quantile of non-empty, ascending `sorted` at `p` in `[0, 1]` (clamped).
fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    let Some(last) = sorted.len().checked_sub(1) else {
        return f64::NAN;
    };
    let h = last as f64 * p.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(last);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Type-7 (linear-interpolation, numpy default) quantile of `samples` at `p` in `[0, 1]`.
///
/// # Errors
/// [`StatsError::Empty`] for no samples, [`StatsError::NonFinite`] for a NaN or infinite
/// sample, [`StatsError::BadParameter`] for `p` outside `[0, 1]`.
pub fn quantile(samples: &[f64], p: f64) -> Result<f64, StatsError> {
    if !(0.0..=1.0).contains(&p) {
        return Err(StatsError::BadParameter {
            what: "quantile level",
            value: p,
        });
    }
    check_finite("quantile", samples)?;
    if samples.is_empty() {
        return Err(StatsError::Empty { what: "quantile" });
    }
    let mut sorted = samples.to_vec();
    sorted.sort_by(f64::total_cmp);
    Ok(quantile_sorted(&sorted, p))
}

/// Mean absolute value of `samples`.
///
/// # Errors
/// [`StatsError::Empty`] for no samples, [`StatsError::NonFinite`] for a NaN or infinite one.
pub fn mean_absolute(samples: &[f64]) -> Result<f64, StatsError> {
    check_finite("mean absolute error", samples)?;
    if samples.is_empty() {
        return Err(StatsError::Empty {
            what: "mean absolute error",
        });
    }
    Ok(samples.iter().map(|x| x.abs()).sum::<f64>() / samples.len() as f64)
}

/// Tracking errors of the rows that carry a reference, per sample.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct TrackingErrors {
    /// Time of each sample, s.
    pub time_s: Vec<f64>,
    /// Planar distance `|(x, y) - (x_d, y_d)|`, m.
    pub distance_m: Vec<f64>,
    /// Signed heading error `wrap(psi - psi_d)` in `(-pi, pi]`, rad.
    pub heading_rad: Vec<f64>,
}

/// The distance and heading errors of every row with a reference, in row order; rows without
/// a reference are skipped.
pub fn tracking_errors(rows: &[TelemetryRow]) -> TrackingErrors {
    let mut out = TrackingErrors::default();
    for row in rows {
        out.push(row);
    }
    out
}

impl TrackingErrors {
    /// Adds the errors of `row` when it has a reference.
    pub fn push(&mut self, row: &TelemetryRow) {
        if let Some(reference) = row.reference {
            self.time_s.push(row.time_s);
            self.distance_m
                .push((row.pose[0] - reference[0]).hypot(row.pose[1] - reference[1]));
            // Signed and wrapped: the paper's heading minima are negative, so it is not |e|.
            self.heading_rad
                .push(wrap_angle(row.pose[2] - reference[2]));
        }
    }
}

/// Tracking summary of a run, the two halves of a row of the paper's tab:track_error plus
/// the mean absolute errors its text quotes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackingStats {
    /// Planar distance between true pose and reference, m.
    pub distance_error_m: ErrorStats,
    /// Signed, wrapped heading error `psi - psi_d`, rad.
    pub heading_error_rad: ErrorStats,
    /// Mean absolute distance error, m (equals the distance mean, as distances are >= 0).
    pub distance_mae_m: f64,
    /// Mean absolute heading error, rad.
    pub heading_mae_rad: f64,
}

/// Statistics of the true pose against the reference over the rows that have one.
///
/// # Errors
/// [`StatsError::Empty`] when no row has a reference, [`StatsError::NonFinite`] when a pose
/// or reference is not finite.
pub fn tracking_stats(rows: &[TelemetryRow]) -> Result<TrackingStats, StatsError> {
    TrackingStats::of(&tracking_errors(rows))
}

impl TrackingStats {
    /// The statistics of collected tracking errors.
    ///
    /// # Errors
    /// As [`tracking_stats`].
    pub fn of(e: &TrackingErrors) -> Result<Self, StatsError> {
        Ok(Self {
            distance_error_m: ErrorStats::from_samples("distance error", &e.distance_m)?,
            heading_error_rad: ErrorStats::from_samples("heading error", &e.heading_rad)?,
            distance_mae_m: mean_absolute(&e.distance_m)?,
            heading_mae_rad: mean_absolute(&e.heading_rad)?,
        })
    }
}

/// Control effort of each row, `sum_i f_i^2` over the four thrusts, N^2 (the quantity of the
/// paper's control-effort panels).
pub fn control_effort(rows: &[TelemetryRow]) -> Vec<f64> {
    rows.iter()
        .map(|r| r.thrust_n.iter().map(|f| f * f).sum())
        .collect()
}

/// Settling time: the earliest sample time `t_i` from which `|error|` stays within
/// `tolerance` for at least `dwell_s` (all samples with `t_i <= t < t_i + dwell_s`), or
/// without a break until the last sample. `None` if there is no such time.
///
/// A run that enters the band and stays there to its end counts as settled even if that
/// stretch is shorter than `dwell_s`; pass `dwell_s = f64::INFINITY` to require "until the
/// end" only. Times must be non-decreasing.
///
/// # Errors
/// [`StatsError::LengthMismatch`] when the series differ in length,
/// [`StatsError::BadParameter`] for a negative or NaN `tolerance` or `dwell_s`,
/// [`StatsError::NonFinite`] for a NaN or infinite time or error.
pub fn settling_time_s(
    times_s: &[f64],
    errors: &[f64],
    tolerance: f64,
    dwell_s: f64,
) -> Result<Option<f64>, StatsError> {
    if times_s.len() != errors.len() {
        return Err(StatsError::LengthMismatch {
            what: "settling time",
            left: times_s.len(),
            right: errors.len(),
        });
    }
    if !tolerance.is_finite() || tolerance < 0.0 {
        return Err(StatsError::BadParameter {
            what: "settling tolerance",
            value: tolerance,
        });
    }
    if dwell_s.is_nan() || dwell_s < 0.0 {
        return Err(StatsError::BadParameter {
            what: "settling dwell",
            value: dwell_s,
        });
    }
    check_finite("settling time: times", times_s)?;
    check_finite("settling time: errors", errors)?;
    // One forward pass: `start` is the first sample of the current in-band stretch.
    let mut start: Option<usize> = None;
    for (i, (&t, &e)) in times_s.iter().zip(errors).enumerate() {
        if e.abs() <= tolerance {
            let s = *start.get_or_insert(i);
            if t - times_s[s] >= dwell_s {
                return Ok(Some(times_s[s]));
            }
        } else {
            start = None;
        }
    }
    Ok(start.map(|s| times_s[s]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_hand_values() {
        // s = [1, 2, 3, 4]: h = 3p; Q1 at h = 0.75 -> 1.75, median 2.5, Q3 at 2.25 -> 3.25.
        let s = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(quantile(&s, 0.25), Ok(1.75));
        assert_eq!(quantile(&s, 0.5), Ok(2.5));
        assert_eq!(quantile(&s, 0.75), Ok(3.25));
        assert_eq!(quantile(&s, 0.0), Ok(1.0));
        assert_eq!(quantile(&s, 1.0), Ok(4.0));
        assert!(quantile(&s, 1.5).is_err());
    }

    #[test]
    fn single_sample_has_zero_spread() {
        let st = ErrorStats::from_samples("x", &[2.5]).unwrap();
        assert_eq!((st.mean, st.sd, st.iqr, st.median), (2.5, 0.0, 0.0, 2.5));
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        assert_eq!(
            ErrorStats::from_samples("x", &[]),
            Err(StatsError::Empty { what: "x" })
        );
        assert!(matches!(
            ErrorStats::from_samples("x", &[1.0, f64::NAN]),
            Err(StatsError::NonFinite { index: 1, .. })
        ));
        assert!(settling_time_s(&[0.0], &[], 1.0, 0.0).is_err());
        assert!(settling_time_s(&[0.0], &[0.0], -1.0, 0.0).is_err());
    }
}
