//! Parameter distributions and the per-trial random streams.
//!
//! Trial `i` of a campaign gets a seed derived from the campaign seed and `i` alone
//! ([`trial_seed`]); its parameter draws come from a ChaCha stream seeded from that seed
//! ([`parameter_rng`]) and the mission runs with it. So a trial's draws and result do not
//! depend on the job count, the order trials run in, sharding or resumption. The same trial
//! index at every sweep point shares its seed and its other draws (common random numbers), so
//! the points differ only by the swept value.

use crate::config::{check_positive, RangeError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution as _, Normal};
use serde_yaml::Value;

/// How one parameter is drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// The same value every trial.
    Fixed(Value),
    /// Uniform on `[low, high]`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// Normal `N(mean, sd^2)`, redrawn until inside `[min, max]` when bounds are given.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        sd: f64,
        /// Lower truncation bound.
        min: Option<f64>,
        /// Upper truncation bound.
        max: Option<f64>,
    },
    /// One of `values`, with probabilities proportional to `weights` (equal when absent).
    Choice {
        /// The values.
        values: Vec<Value>,
        /// Relative weights.
        weights: Option<Vec<f64>>,
    },
}

/// Most redraws of a truncated normal; validation keeps the expected count below 50.
const MAX_REDRAWS: usize = 100_000;

fn finite(field: &str, v: f64) -> Result<(), RangeError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(RangeError::new(field, v, "a finite number"))
    }
}

impl Distribution {
    /// Checks the distribution's own numbers (field paths relative to the parameter).
    ///
    /// # Errors
    /// A [`RangeError`] with the field and the fix.
    pub fn validate(&self) -> Result<(), RangeError> {
        match self {
            Self::Fixed(_) => Ok(()),
            Self::Uniform { low, high } => {
                finite("uniform.low", *low)?;
                finite("uniform.high", *high)?;
                if low > high {
                    return Err(RangeError::new(
                        "uniform.high",
                        high,
                        format!("a number >= low ({low}); swap `low` and `high`"),
                    ));
                }
                if !(high - low).is_finite() {
                    return Err(RangeError::new(
                        "uniform.high",
                        crate::config::number(*high),
                        "bounds whose difference is a finite number (narrow the interval)",
                    ));
                }
                Ok(())
            }
            Self::Normal { mean, sd, min, max } => {
                finite("normal.mean", *mean)?;
                check_positive("normal.sd", *sd)?;
                let lo = min.unwrap_or(f64::NEG_INFINITY);
                let hi = max.unwrap_or(f64::INFINITY);
                if let (Some(a), Some(b)) = (min, max) {
                    if a >= b {
                        return Err(RangeError::new(
                            "normal.max",
                            b,
                            format!("a number > min ({a})"),
                        ));
                    }
                }
                // The bounds must keep a fair share of the mass, or redrawing never ends.
                if hi < mean - 2.0 * sd || lo > mean + 2.0 * sd || lo.is_nan() || hi.is_nan() {
                    return Err(RangeError::new(
                        if min.is_some_and(|a| a > mean + 2.0 * sd) {
                            "normal.min"
                        } else {
                            "normal.max"
                        },
                        format!("[{lo}, {hi}]"),
                        format!(
                            "truncation bounds that overlap mean +- 2 sd = [{}, {}]",
                            mean - 2.0 * sd,
                            mean + 2.0 * sd
                        ),
                    ));
                }
                Ok(())
            }
            Self::Choice { values, weights } => {
                if values.is_empty() {
                    return Err(RangeError::new("choice.values", "[]", "at least one value"));
                }
                if let Some(w) = weights {
                    if w.len() != values.len() {
                        return Err(RangeError::new(
                            "choice.weights",
                            format!("{} weights", w.len()),
                            format!("one weight per value ({})", values.len()),
                        ));
                    }
                    if let Some(k) = w.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                        return Err(RangeError::new(
                            format!("choice.weights[{k}]"),
                            w[k],
                            "a finite weight >= 0",
                        ));
                    }
                    if w.iter().sum::<f64>() <= 0.0 {
                        return Err(RangeError::new(
                            "choice.weights",
                            "all zero",
                            "at least one weight > 0",
                        ));
                    }
                }
                Ok(())
            }
        }
    }

    /// Values that stand for the whole distribution when checking that it fits the mission:
    /// the fixed value, both uniform bounds, the normal's mean and bounds, every choice.
    pub fn representatives(&self) -> Vec<Value> {
        match self {
            Self::Fixed(v) => vec![v.clone()],
            Self::Uniform { low, high } => vec![Value::from(*low), Value::from(*high)],
            Self::Normal { mean, min, max, .. } => std::iter::once(*mean)
                .chain(*min)
                .chain(*max)
                .map(Value::from)
                .collect(),
            Self::Choice { values, .. } => values.clone(),
        }
    }

    /// Draws one value from `rng`. Every kind draws a fixed pattern of numbers, so the
    /// parameters after it see the same stream whatever value came out (the truncated normal
    /// excepted, whose redraws are part of its own definition).
    pub fn sample(&self, rng: &mut impl Rng) -> Value {
        match self {
            Self::Fixed(v) => v.clone(),
            Self::Uniform { low, high } => {
                let u: f64 = rng.gen();
                Value::from(low + (high - low) * u)
            }
            Self::Normal { mean, sd, min, max } => {
                let Ok(normal) = Normal::new(*mean, *sd) else {
                    // Validation rejects such an sd; the mean is the distribution's limit.
                    return Value::from(*mean);
                };
                let lo = min.unwrap_or(f64::NEG_INFINITY);
                let hi = max.unwrap_or(f64::INFINITY);
                let mut x = normal.sample(rng);
                for _ in 0..MAX_REDRAWS {
                    if (lo..=hi).contains(&x) {
                        break;
                    }
                    x = normal.sample(rng);
                }
                Value::from(x.clamp(lo, hi))
            }
            Self::Choice { values, weights } => {
                let u: f64 = rng.gen();
                let k = match weights {
                    None => ((u * values.len() as f64) as usize).min(values.len() - 1),
                    Some(w) => {
                        let total: f64 = w.iter().sum();
                        let mut acc = 0.0;
                        w.iter()
                            .position(|x| {
                                acc += x / total;
                                u < acc
                            })
                            .unwrap_or_else(|| w.iter().rposition(|x| *x > 0.0).unwrap_or(0))
                    }
                };
                values[k].clone()
            }
        }
    }
}

/// SplitMix64's finaliser: a bijective, well-mixing map of 64-bit integers.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of trial `index` of a campaign seeded with `campaign_seed`; it is also the
/// mission's seed for that trial.
pub fn trial_seed(campaign_seed: u64, index: u64) -> u64 {
    mix(mix(campaign_seed).wrapping_add(mix(index ^ 0x9e37_79b9_7f4a_7c15)))
}

/// The stream trial parameters are drawn from (distinct from the mission's own streams,
/// which are seeded with the trial seed directly).
pub fn parameter_rng(trial_seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(mix(trial_seed ^ 0x7061_7261_6d73_0001))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trial_seeds_differ_across_indices_and_campaigns() {
        let mut seen = std::collections::BTreeSet::new();
        for c in 0..4 {
            for i in 0..1000 {
                assert!(seen.insert(trial_seed(c, i)), "collision at {c}/{i}");
            }
        }
        assert_ne!(trial_seed(1, 0), trial_seed(0, 1));
    }

    #[test]
    fn validation_names_the_bad_field() {
        let e = Distribution::Uniform {
            low: 2.0,
            high: 1.0,
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "uniform.high");
        let e = Distribution::Normal {
            mean: 0.0,
            sd: 0.0,
            min: None,
            max: None,
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "normal.sd");
        let e = Distribution::Normal {
            mean: 0.0,
            sd: 1.0,
            min: Some(5.0),
            max: None,
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "normal.min");
        let e = Distribution::Choice {
            values: vec![Value::from(1)],
            weights: Some(vec![1.0, 2.0]),
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "choice.weights");
    }

    /// Sample mean and variance of `n` draws.
    fn moments(d: &Distribution, n: usize) -> (f64, f64) {
        let mut rng = parameter_rng(trial_seed(11, 0));
        let xs: Vec<f64> = (0..n)
            .map(|_| d.sample(&mut rng).as_f64().unwrap())
            .collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        (mean, var)
    }

    /// Within 5 standard errors: the mean's is `sqrt(var / n)`, the variance's about
    /// `var sqrt(2 / n)` (the normal case; looser distributions get their own factor).
    fn close(got: f64, want: f64, se: f64, what: &str) {
        assert!(
            (got - want).abs() < 5.0 * se,
            "{what}: {got} vs {want} (se {se})"
        );
    }

    #[test]
    fn uniform_moments_match_the_analytic_ones() {
        let n = 40_000;
        let (a, b) = (-1.0, 3.0);
        let (mean, var) = moments(&Distribution::Uniform { low: a, high: b }, n);
        let v = (b - a) * (b - a) / 12.0;
        close(mean, (a + b) / 2.0, (v / n as f64).sqrt(), "mean");
        // Var of the sample variance of a uniform: (mu4 - v^2) / n with mu4 = (b-a)^4 / 80.
        let mu4 = (b - a).powi(4) / 80.0;
        close(var, v, ((mu4 - v * v) / n as f64).sqrt(), "variance");
    }

    #[test]
    fn normal_moments_match_the_analytic_ones() {
        let n = 40_000;
        let d = Distribution::Normal {
            mean: 2.0,
            sd: 0.5,
            min: None,
            max: None,
        };
        let (mean, var) = moments(&d, n);
        close(mean, 2.0, (0.25 / n as f64).sqrt(), "mean");
        close(var, 0.25, 0.25 * (2.0 / n as f64).sqrt(), "variance");
    }

    #[test]
    fn a_normal_truncated_at_its_mean_is_half_normal() {
        // Half-normal: mean mu + sd sqrt(2/pi), variance sd^2 (1 - 2/pi).
        let n = 40_000;
        let (mu, sd) = (1.0, 2.0);
        let d = Distribution::Normal {
            mean: mu,
            sd,
            min: Some(mu),
            max: None,
        };
        let (mean, var) = moments(&d, n);
        let v = sd * sd * (1.0 - 2.0 / std::f64::consts::PI);
        close(
            mean,
            mu + sd * (2.0 / std::f64::consts::PI).sqrt(),
            (v / n as f64).sqrt(),
            "mean",
        );
        close(var, v, 2.0 * v * (2.0 / n as f64).sqrt(), "variance");
        let mut rng = parameter_rng(5);
        assert!((0..1000).all(|_| d.sample(&mut rng).as_f64().unwrap() >= mu));
    }

    #[test]
    fn choice_frequencies_match_the_weights() {
        let n = 40_000;
        let d = Distribution::Choice {
            values: vec![Value::from("a"), Value::from("b"), Value::from("c")],
            weights: Some(vec![1.0, 0.0, 3.0]),
        };
        let mut rng = parameter_rng(9);
        let mut counts = [0usize; 3];
        for _ in 0..n {
            match d.sample(&mut rng).as_str() {
                Some("a") => counts[0] += 1,
                Some("b") => counts[1] += 1,
                _ => counts[2] += 1,
            }
        }
        assert_eq!(counts[1], 0, "a zero weight is never drawn");
        let p = counts[0] as f64 / n as f64;
        close(p, 0.25, (0.25 * 0.75 / n as f64).sqrt(), "share of a");
        let equal = Distribution::Choice {
            values: vec![Value::from(1), Value::from(2)],
            weights: None,
        };
        let ones = (0..n)
            .filter(|_| equal.sample(&mut rng).as_i64() == Some(1))
            .count();
        close(
            ones as f64 / n as f64,
            0.5,
            (0.25 / n as f64).sqrt(),
            "equal weights",
        );
    }

    #[test]
    fn the_same_seed_draws_the_same_values() {
        let d = Distribution::Normal {
            mean: 0.0,
            sd: 1.0,
            min: Some(-1.0),
            max: Some(1.0),
        };
        let draw = |seed| {
            let mut rng = parameter_rng(seed);
            (0..50).map(|_| d.sample(&mut rng)).collect::<Vec<_>>()
        };
        assert_eq!(draw(trial_seed(3, 7)), draw(trial_seed(3, 7)));
        assert_ne!(draw(trial_seed(3, 7)), draw(trial_seed(3, 8)));
    }
}
