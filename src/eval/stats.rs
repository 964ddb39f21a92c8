//! Campaign statistics: the Wilson score interval of a success rate and sample quantiles.

use serde::Serialize;

/// The two-sided 95 % standard normal quantile `z_{0.975}`.
pub const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval `[lo, hi]` of a binomial proportion with `successes` out of
/// `trials` at normal quantile `z` (E. B. Wilson, 1927):
///
/// `(p + z^2/(2n) -+ z sqrt(p(1-p)/n + z^2/(4n^2))) / (1 + z^2/n)`, `p = successes / n`.
///
/// Unlike the Wald interval it stays inside `[0, 1]` and keeps its coverage at 0 or n
/// successes, which matters for the 10-trial experiments the paper reports. With no trials the
/// interval is the whole `[0, 1]`.
pub fn wilson_interval(successes: u64, trials: u64, z: f64) -> [f64; 2] {
    if trials == 0 {
        return [0.0, 1.0];
    }
    let n = trials as f64;
    let p = successes.min(trials) as f64 / n;
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z / denom * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    // At 0 or n successes one bound is exactly 0 or 1; rounding would leave 1 - 1e-16.
    let lo = if successes == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if successes >= trials {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    [lo, hi]
}

/// The `q` quantile of `sorted` (ascending), interpolating linearly between order statistics
/// at position `q (n - 1)` (Hyndman and Fan's definition 7, the default of R and NumPy).
/// `None` for an empty sample.
pub fn quantile_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = q.clamp(0.0, 1.0) * (n - 1) as f64;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// Mean, median and 90th percentile of a sample of times, s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimeStats {
    /// Mean, s.
    pub mean: f64,
    /// Median, s.
    pub median: f64,
    /// 90th percentile, s.
    pub p90: f64,
}

impl TimeStats {
    /// The statistics of `samples` (any order); `None` when empty or not all finite.
    pub fn of(samples: &[f64]) -> Option<Self> {
        if samples.is_empty() || samples.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let mut sorted = samples.to_vec();
        sorted.sort_by(f64::total_cmp);
        // Summed in sorted order, so the mean does not depend on the order trials finished.
        let mean = sorted.iter().sum::<f64>() / sorted.len() as f64;
        Some(Self {
            mean,
            median: quantile_sorted(&sorted, 0.5)?,
            p90: quantile_sorted(&sorted, 0.9)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        // By hand: positions q (n - 1) in 1, 2, 3, 4.
        let s = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile_sorted(&s, 0.5), Some(2.5));
        assert!((quantile_sorted(&s, 0.9).unwrap() - 3.7).abs() < 1e-12);
        assert_eq!(quantile_sorted(&s, 0.0), Some(1.0));
        assert_eq!(quantile_sorted(&s, 1.0), Some(4.0));
        assert_eq!(quantile_sorted(&[7.0], 0.9), Some(7.0));
        assert_eq!(quantile_sorted(&[], 0.5), None);
        let t = TimeStats::of(&[4.0, 1.0, 3.0, 2.0, 10.0]).unwrap();
        assert_eq!((t.mean, t.median), (4.0, 3.0));
        // Position 3.6 between 4 and 10.
        assert!((t.p90 - 7.6).abs() < 1e-12);
        assert!(TimeStats::of(&[]).is_none());
    }

    #[test]
    fn wilson_extremes_stay_in_the_unit_interval() {
        assert_eq!(wilson_interval(0, 0, Z95), [0.0, 1.0]);
        let [lo, hi] = wilson_interval(10, 10, Z95);
        assert_eq!(hi, 1.0);
        // At k = n the lower bound is n / (n + z^2).
        assert!((lo - 10.0 / (10.0 + Z95 * Z95)).abs() < 1e-12, "{lo}");
        let [lo, hi] = wilson_interval(0, 10, Z95);
        assert_eq!(lo, 0.0);
        assert!((hi - Z95 * Z95 / (10.0 + Z95 * Z95)).abs() < 1e-12, "{hi}");
    }
}
