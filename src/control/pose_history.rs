//! The engine's recent pose estimates, so that a sensor message that arrives late (a camera
//! frame detected 60 ms after its exposure) can be placed with the pose the vehicle had when
//! it was measured rather than the pose it has when the message arrives.
//!
//! The history keeps one estimate per control tick over a bounded window and interpolates
//! between them (the heading along the shorter arc).

use crate::model::{wrap_angle, Pose2, SimTime};
use std::collections::VecDeque;

/// The recent pose estimates (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseHistory {
    window_ns: u64,
    entries: VecDeque<(SimTime, Pose2)>,
}

impl PoseHistory {
    /// A history keeping the estimates of the last `window_s` seconds (at least the latest).
    pub fn new(window_s: f64) -> Self {
        Self {
            window_ns: SimTime::from_secs_f64(window_s.max(0.0)).0,
            entries: VecDeque::new(),
        }
    }

    /// Records the estimate at `time`, forgetting what is older than the window. An estimate
    /// at the latest time replaces it; one earlier than the latest replaces the history (time
    /// went backwards: a new run).
    pub fn push(&mut self, time: SimTime, pose: Pose2) {
        match self.entries.back() {
            Some((t, _)) if *t == time => {
                self.entries.pop_back();
            }
            Some((t, _)) if *t > time => self.entries.clear(),
            _ => {}
        }
        self.entries.push_back((time, pose));
        let oldest = time.0.saturating_sub(self.window_ns);
        while self.entries.len() > 1 && self.entries.front().is_some_and(|(t, _)| t.0 < oldest) {
            self.entries.pop_front();
        }
    }

    /// The estimate at `time`: interpolated between the two recorded estimates around it,
    /// the latest one for a later time, the oldest one kept for an earlier time; `None` before
    /// anything was recorded.
    pub fn at(&self, time: SimTime) -> Option<Pose2> {
        let (last_t, last) = *self.entries.back()?;
        if time >= last_t {
            return Some(last);
        }
        let after = self.entries.partition_point(|(t, _)| *t <= time);
        if after == 0 {
            return self.entries.front().map(|(_, p)| *p);
        }
        let (t0, p0) = self.entries[after - 1];
        let (t1, p1) = self.entries[after];
        if t0 == time {
            return Some(p0);
        }
        let f = (time.0 - t0.0) as f64 / (t1.0 - t0.0) as f64;
        Some(Pose2::new(
            p0.x_m + f * (p1.x_m - p0.x_m),
            p0.y_m + f * (p1.y_m - p0.y_m),
            wrap_angle(p0.yaw_rad + f * wrap_angle(p1.yaw_rad - p0.yaw_rad)),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(t: u64) -> SimTime {
        SimTime(t * 1_000_000)
    }

    #[test]
    fn interpolates_between_ticks_and_across_the_heading_wrap() {
        let mut h = PoseHistory::new(1.0);
        assert_eq!(h.at(ms(0)), None);
        h.push(ms(0), Pose2::new(0.0, 0.0, 3.0));
        h.push(ms(20), Pose2::new(0.2, -0.4, -3.0));
        let mid = h.at(ms(5)).unwrap();
        assert!((mid.x_m - 0.05).abs() < 1e-12 && (mid.y_m + 0.1).abs() < 1e-12);
        // From 3.0 to -3.0 the short way is +0.283 rad through pi, a quarter of it by 5 ms.
        let expect = wrap_angle(3.0 + 0.25 * (2.0 * std::f64::consts::PI - 6.0));
        assert!((mid.yaw_rad - expect).abs() < 1e-12, "{}", mid.yaw_rad);
        assert_eq!(h.at(ms(20)), Some(Pose2::new(0.2, -0.4, -3.0)));
        assert_eq!(h.at(ms(0)), Some(Pose2::new(0.0, 0.0, 3.0)));
        // Later than the latest: the latest.
        assert_eq!(h.at(ms(50)), Some(Pose2::new(0.2, -0.4, -3.0)));
    }

    #[test]
    fn keeps_only_its_window() {
        let mut h = PoseHistory::new(0.1);
        for k in 0..=50 {
            h.push(ms(20 * k), Pose2::new(k as f64, 0.0, 0.0));
        }
        // 1.0 s is the latest; 0.9 s is the oldest inside the window; earlier asks get it.
        assert_eq!(h.at(ms(900)).unwrap().x_m, 45.0);
        assert_eq!(h.at(ms(100)).unwrap().x_m, 45.0);
        assert!(h.entries.len() <= 6, "{}", h.entries.len());
        // The same time again replaces the latest estimate only.
        h.push(ms(1000), Pose2::new(99.0, 0.0, 0.0));
        assert_eq!(h.at(ms(1000)).unwrap().x_m, 99.0);
        assert_eq!(h.at(ms(990)).unwrap().x_m, 0.5 * (49.0 + 99.0));
        // Time going backwards starts over.
        h.push(ms(0), Pose2::new(-1.0, 0.0, 0.0));
        assert_eq!(h.at(ms(1000)).unwrap().x_m, -1.0);
    }
}
