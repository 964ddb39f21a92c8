//! The settle criterion: when the camera errors of a `settle` step count as settled. It owns
//! the decision only (errors within the tolerances, continuously, for the dwell time), not the
//! servoing, so the same rule runs in the closed-loop simulator and open loop on recorded
//! camera errors. It depends on nothing but the step's [`SettleSpec`] and the errors fed in.
//!
//! Time is quantised to whole nanoseconds (like [`SimTime`]) so that the dwell comparison is
//! exact: an error held for exactly the dwell time settles on that sample.

use crate::mission::spec::SettleSpec;
use crate::model::SimTime;
use nalgebra::Vector3;

/// The target as seen from the body: where it lies in the body frame and its heading relative
/// to the body's (the perception's `[x_e, y_e, psi_e]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyError {
    /// Forward (body X) position of the target, m.
    pub x_m: f64,
    /// Leftward (body Y) position of the target, m.
    pub y_m: f64,
    /// Target heading minus body heading, wrapped to `(-pi, pi]`, rad.
    pub yaw_rad: f64,
}

impl From<Vector3<f64>> for BodyError {
    fn from(e: Vector3<f64>) -> Self {
        Self {
            x_m: e.x,
            y_m: e.y,
            yaw_rad: e.z,
        }
    }
}

/// What the criterion says after a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SettleState {
    /// The target is not tracked: the dwell restarts.
    NotDetected,
    /// Tracked, but an error is outside its tolerance: the dwell restarts.
    Outside,
    /// Within tolerance for `held_s` so far (less than the dwell).
    Holding {
        /// Time within tolerance so far, s.
        held_s: f64,
    },
    /// Within tolerance for at least the dwell time.
    Settled,
}

/// Decides when a settle step has settled: the body errors, less the wanted offset, stay within
/// `tolerance_m` on each axis and `tolerance_rad` in heading, without a gap in tracking, for
/// `dwell_s`. Feed it samples in time order with [`SettleMonitor::update`].
#[derive(Debug, Clone, PartialEq)]
pub struct SettleMonitor {
    offset_m: [f64; 2],
    tolerance_m: f64,
    tolerance_rad: f64,
    dwell_ns: u64,
    inside_since: Option<SimTime>,
}

impl SettleMonitor {
    /// A monitor for the criterion of `spec` (offset, tolerances, dwell), not yet inside.
    pub fn new(spec: &SettleSpec) -> Self {
        Self {
            offset_m: spec.offset_m,
            tolerance_m: spec.tolerance_m,
            tolerance_rad: spec.tolerance_rad,
            // A zero dwell still needs one nanosecond, as a step's timers do.
            dwell_ns: SimTime::from_secs_f64(spec.dwell_s).0.max(1),
            inside_since: None,
        }
    }

    /// The errors of `e` relative to the wanted offset `[x_m, y_m, yaw_rad]`.
    pub fn offset_error(&self, e: &BodyError) -> [f64; 3] {
        [
            e.x_m - self.offset_m[0],
            e.y_m - self.offset_m[1],
            e.yaw_rad,
        ]
    }

    /// True when `e` is within the tolerances around the offset.
    pub fn within(&self, e: &BodyError) -> bool {
        let [x, y, yaw] = self.offset_error(e);
        x.abs() <= self.tolerance_m
            && y.abs() <= self.tolerance_m
            && yaw.abs() <= self.tolerance_rad
    }

    /// One sample at time `t_s` (s since the run's start, non-decreasing; negative counts as
    /// zero): `body_error` is the target as seen from the body, `detected` whether the target is
    /// tracked now (when not, `body_error` is ignored).
    pub fn update(&mut self, t_s: f64, body_error: BodyError, detected: bool) -> SettleState {
        let now = SimTime::from_secs_f64(t_s);
        if !detected {
            self.inside_since = None;
            return SettleState::NotDetected;
        }
        if !self.within(&body_error) {
            self.inside_since = None;
            return SettleState::Outside;
        }
        let since = *self.inside_since.get_or_insert(now);
        let held_ns = now.0.saturating_sub(since.0);
        if held_ns >= self.dwell_ns {
            SettleState::Settled
        } else {
            SettleState::Holding {
                held_s: SimTime(held_ns).as_secs_f64(),
            }
        }
    }

    /// Forgets the time spent inside (a retry re-settles from scratch).
    pub fn reset(&mut self) {
        self.inside_since = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(tol_m: f64, tol_deg: f64, dwell_s: f64) -> SettleSpec {
        SettleSpec {
            target: "t".into(),
            offset_m: [0.42, 0.0],
            tolerance_m: tol_m,
            tolerance_rad: tol_deg.to_radians(),
            dwell_s,
            search_when_lost: None,
        }
    }

    fn err(x_m: f64, y_m: f64, yaw_deg: f64) -> BodyError {
        BodyError {
            x_m,
            y_m,
            yaw_rad: yaw_deg.to_radians(),
        }
    }

    #[test]
    fn settles_after_exactly_the_dwell_at_a_10_hz_rate() {
        let mut m = SettleMonitor::new(&spec(0.02, 3.0, 16.0));
        // 0.1 s samples: the one 16 s after the first inside sample settles, not before
        // (f64 sums of 0.1 would drift; times come from integer ticks as in the run loop).
        let mut first = None;
        for k in 0..400u64 {
            let t_s = SimTime(k * 100_000_000).as_secs_f64();
            let inside = k >= 50;
            let e = if inside {
                err(0.43, -0.01, 1.0)
            } else {
                err(0.5, 0.0, 0.0)
            };
            let s = m.update(t_s, e, true);
            if !inside {
                assert_eq!(s, SettleState::Outside);
            } else if s == SettleState::Settled {
                first = Some(k);
                break;
            }
        }
        assert_eq!(first, Some(50 + 160));
    }

    #[test]
    fn each_axis_and_heading_limit_the_tolerance_at_the_offset() {
        let m = SettleMonitor::new(&spec(0.02, 3.0, 1.0));
        assert!(m.within(&err(0.42, 0.0, 0.0)));
        assert!(m.within(&err(0.4399, -0.0199, -2.99)));
        assert!(!m.within(&err(0.4401, 0.0, 0.0)));
        assert!(!m.within(&err(0.3999, 0.0, 0.0)));
        assert!(!m.within(&err(0.42, 0.0201, 0.0)));
        assert!(!m.within(&err(0.42, 0.0, 3.01)));
        // Raw errors near zero are 0.42 m off the default offset under the camera.
        assert!(!m.within(&err(0.0, 0.0, 0.0)));
        assert_eq!(m.offset_error(&err(0.5, 0.1, 0.0))[0], 0.5 - 0.42);
    }

    #[test]
    fn leaving_tolerance_or_losing_the_target_restarts_the_dwell() {
        let mut m = SettleMonitor::new(&spec(0.02, 3.0, 2.0));
        let good = err(0.42, 0.0, 0.0);
        assert_eq!(
            m.update(0.0, good, true),
            SettleState::Holding { held_s: 0.0 }
        );
        assert_eq!(
            m.update(1.5, good, true),
            SettleState::Holding { held_s: 1.5 }
        );
        assert_eq!(
            m.update(1.6, err(0.5, 0.0, 0.0), true),
            SettleState::Outside
        );
        assert_eq!(
            m.update(2.0, good, true),
            SettleState::Holding { held_s: 0.0 }
        );
        assert_eq!(
            m.update(3.9, good, true),
            SettleState::Holding { held_s: 1.9 }
        );
        // A lost target breaks the dwell even when the (stale) errors look good.
        assert_eq!(m.update(3.95, good, false), SettleState::NotDetected);
        assert_eq!(
            m.update(4.0, good, true),
            SettleState::Holding { held_s: 0.0 }
        );
        assert_eq!(m.update(6.0, good, true), SettleState::Settled);
        // It stays settled while inside; reset starts over.
        assert_eq!(m.update(7.0, good, true), SettleState::Settled);
        m.reset();
        assert_eq!(
            m.update(7.5, good, true),
            SettleState::Holding { held_s: 0.0 }
        );
    }

    #[test]
    fn a_zero_dwell_settles_one_tick_after_entering() {
        let mut m = SettleMonitor::new(&spec(0.02, 3.0, 0.0));
        let good = err(0.42, 0.0, 0.0);
        assert_eq!(
            m.update(1.0, good, true),
            SettleState::Holding { held_s: 0.0 }
        );
        assert_eq!(m.update(1.01, good, true), SettleState::Settled);
    }
}
