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
}
