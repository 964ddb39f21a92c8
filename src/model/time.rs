//! Simulated time as integer nanoseconds, so that schedules never drift and runs are
//! bit-reproducible; seconds are derived, never accumulated.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Nanoseconds per second.
pub const NANOS_PER_SEC: u64 = 1_000_000_000;

/// A point in simulated time, nanoseconds since the start of a run.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
pub struct SimTime(pub u64);

impl SimTime {
    /// The start of a run.
    pub const ZERO: SimTime = SimTime(0);

    /// Seconds since the start, as `f64` (derived from the integer count).
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 / NANOS_PER_SEC as f64
    }

    /// The time `period` later.
    pub fn after(self, period: Period) -> SimTime {
        SimTime(self.0 + period.0)
    }

    /// Rounds seconds to the nearest nanosecond (negative and non-finite values give zero).
    pub fn from_secs_f64(seconds: f64) -> SimTime {
        if seconds.is_finite() && seconds > 0.0 {
            SimTime((seconds * NANOS_PER_SEC as f64).round() as u64)
        } else {
            SimTime::ZERO
        }
    }
}

impl fmt::Display for SimTime {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.3} s", self.as_secs_f64())
    }
}

/// A fixed period between two events of a component, nanoseconds (> 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Period(pub u64);

impl Period {
    /// The period of a rate in hertz, rounded to whole nanoseconds; `None` for a rate that is
    /// not finite and positive, or above 1 GHz.
    pub fn from_hz(rate_hz: f64) -> Option<Period> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return None;
        }
        let ns = (NANOS_PER_SEC as f64 / rate_hz).round();
        (ns >= 1.0).then_some(Period(ns as u64))
    }

    /// The period in seconds.
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 / NANOS_PER_SEC as f64
    }

    /// True when an event of this period falls at `t` (every multiple of the period).
    pub fn is_due(self, t: SimTime) -> bool {
        t.0.is_multiple_of(self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periods_from_rates_are_exact_for_the_usual_rates() {
        assert_eq!(Period::from_hz(200.0), Some(Period(5_000_000)));
        assert_eq!(Period::from_hz(15.0), Some(Period(66_666_667)));
        assert_eq!(Period::from_hz(0.0), None);
        assert_eq!(Period::from_hz(f64::NAN), None);
    }

    #[test]
    fn integer_time_does_not_drift() {
        let p = Period::from_hz(200.0).unwrap();
        let mut t = SimTime::ZERO;
        let mut seconds = 0.0f64;
        for _ in 0..24_000 * 100 {
            t = t.after(p);
            seconds += 0.005;
        }
        assert_eq!(t.as_secs_f64(), 12_000.0);
        // Accumulating f64 seconds would have drifted.
        assert_ne!(seconds, 12_000.0);
        assert!(Period::from_hz(10.0)
            .unwrap()
            .is_due(SimTime::from_secs_f64(0.3)));
        assert!(!Period::from_hz(10.0)
            .unwrap()
            .is_due(SimTime::from_secs_f64(0.305)));
    }
}
