//! The settle criterion: when the camera errors of a `settle` step count as settled. It owns
//! the decision only (errors within the tolerances, continuously, for the dwell time), not the
//! servoing, so the same rule runs in the closed-loop simulator and open loop on recorded
//! camera errors. It depends on nothing but the step's [`SettleSpec`] and the errors fed in.
//!
//! The criterion can smooth the errors first (a first-order low-pass, `smoothing_s`): in
//! waves the camera and hull rock at the wave period and the instantaneous errors swing
//! through the tolerance while the body sits over the target on average. Hysteresis
//! (`exit_ratio`) keeps a dwell going through a brief excursion just past the tolerance.
//! The heading error is low-passed as a plain number: it jumps where it wraps at +-pi, far
//! outside any heading tolerance the mission accepts (at most 90 deg).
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

/// Decides when a settle step has settled: the body errors, less the wanted offset (and
/// low-passed with time constant `smoothing_s`), stay within `tolerance_m` on each axis and
/// `tolerance_rad` in heading, without a gap in tracking, for `dwell_s`; once inside, within
/// `exit_ratio` times the tolerances. Feed it samples in time order with
/// [`SettleMonitor::update`].
#[derive(Debug, Clone, PartialEq)]
pub struct SettleMonitor {
    offset_m: [f64; 2],
    tolerance_m: f64,
    tolerance_rad: f64,
    dwell_ns: u64,
    smoothing_s: f64,
    exit_ratio: f64,
    inside_since: Option<SimTime>,
    /// The smoothed offset errors and the time of the last sample.
    smoothed: Option<([f64; 3], SimTime)>,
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
            smoothing_s: spec.smoothing_s.max(0.0),
            exit_ratio: spec.exit_ratio.max(1.0),
            inside_since: None,
            smoothed: None,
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
        self.within_scaled(&self.offset_error(e), 1.0)
    }

    /// True when offset errors `[x_m, y_m, yaw_rad]` are within `scale` times the tolerances.
    fn within_scaled(&self, e: &[f64; 3], scale: f64) -> bool {
        let tol_m = self.tolerance_m * scale;
        e[0].abs() <= tol_m && e[1].abs() <= tol_m && e[2].abs() <= self.tolerance_rad * scale
    }

    /// The smoothed offset errors `[x_m, y_m, yaw_rad]` after the last tracked sample (`None`
    /// before one, or after the target was lost).
    pub fn smoothed_error(&self) -> Option<[f64; 3]> {
        self.smoothed.map(|(e, _)| e)
    }

    /// One sample at time `t_s` (s since the run's start, non-decreasing; negative counts as
    /// zero): `body_error` is the target as seen from the body, `detected` whether the target is
    /// tracked now (when not, `body_error` is ignored).
    pub fn update(&mut self, t_s: f64, body_error: BodyError, detected: bool) -> SettleState {
        let now = SimTime::from_secs_f64(t_s);
        if !detected {
            self.inside_since = None;
            self.smoothed = None;
            return SettleState::NotDetected;
        }
        let raw = self.offset_error(&body_error);
        let e = match self.smoothed {
            Some((prev, at)) if self.smoothing_s > 0.0 => {
                let dt_s = SimTime(now.0.saturating_sub(at.0)).as_secs_f64();
                let alpha = 1.0 - (-dt_s / self.smoothing_s).exp();
                [0, 1, 2].map(|i| prev[i] + alpha * (raw[i] - prev[i]))
            }
            _ => raw,
        };
        self.smoothed = Some((e, now));
        let scale = if self.inside_since.is_some() {
            self.exit_ratio
        } else {
            1.0
        };
        if !self.within_scaled(&e, scale) {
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
        self.smoothed = None;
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
            smoothing_s: 0.0,
            exit_ratio: 1.0,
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

    #[test]
    fn smoothing_attenuates_a_wave_swing_as_a_first_order_low_pass() {
        // x error 0.42 + A sin(w t): the low-pass settles to amplitude A / sqrt(1 + (w tau)^2).
        let (a_m, period_s, tau_s) = (0.05, 1.5, 2.0);
        let w = std::f64::consts::TAU / period_s;
        let mut sp = spec(0.02, 3.0, 5.0);
        sp.smoothing_s = tau_s;
        let mut m = SettleMonitor::new(&sp);
        let mut peak: f64 = 0.0;
        let mut settled = false;
        for k in 0..6000u64 {
            let t_s = SimTime(k * 10_000_000).as_secs_f64();
            let s = m.update(t_s, err(0.42 + a_m * (w * t_s).sin(), 0.0, 0.0), true);
            if t_s > 30.0 {
                peak = peak.max(m.smoothed_error().map_or(0.0, |e| e[0].abs()));
                settled |= s == SettleState::Settled;
            }
        }
        let expected = a_m / (1.0 + (w * tau_s).powi(2)).sqrt();
        // The discrete filter at 100 Hz is within a percent of the continuous one.
        assert!(
            (peak - expected).abs() < 0.01 * expected,
            "{peak} vs {expected}"
        );
        // The raw swing (0.05 m) never stays within 0.02 m; the smoothed one (0.006 m) does.
        assert!(settled);
        let mut raw = SettleMonitor::new(&spec(0.02, 3.0, 5.0));
        let never = (0..6000u64).all(|k| {
            let t_s = k as f64 * 0.01;
            raw.update(t_s, err(0.42 + a_m * (w * t_s).sin(), 0.0, 0.0), true)
                != SettleState::Settled
        });
        assert!(never);
    }

    #[test]
    fn hysteresis_keeps_the_dwell_through_a_small_excursion() {
        let mut sp = spec(0.02, 3.0, 2.0);
        sp.exit_ratio = 1.5;
        let mut m = SettleMonitor::new(&sp);
        // Entering needs the tolerance itself: 0.025 m is outside.
        assert_eq!(
            m.update(0.0, err(0.445, 0.0, 0.0), true),
            SettleState::Outside
        );
        assert_eq!(
            m.update(0.5, err(0.43, 0.0, 0.0), true),
            SettleState::Holding { held_s: 0.0 }
        );
        // Inside, 0.025 m (< 1.5 x 0.02) keeps the dwell, 0.031 m ends it.
        assert_eq!(
            m.update(1.0, err(0.445, 0.0, 4.0), true),
            SettleState::Holding { held_s: 0.5 }
        );
        assert_eq!(
            m.update(2.6, err(0.445, 0.0, 0.0), true),
            SettleState::Settled
        );
        assert_eq!(
            m.update(2.7, err(0.451, 0.0, 0.0), true),
            SettleState::Outside
        );
        assert_eq!(
            m.update(2.8, err(0.445, 0.0, 0.0), true),
            SettleState::Outside
        );
    }
}
