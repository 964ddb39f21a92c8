//! What a running step asks of the movement controller ([`Motion`]), and the trajectories
//! steps build from: a held pose, a drifting hold and the search patterns.

use crate::control::reference::{RefPoint, Trajectory};
use crate::mission::spec::{SearchPattern, SearchSpec};
use crate::model::{Pose2, SimTime, Twist2};
use nalgebra::Vector2;
use std::sync::Arc;

/// What the running step asks of the movement controller.
#[derive(Clone)]
pub enum Motion {
    /// Hold a pose.
    Hold(Pose2),
    /// Follow a trajectory started at `t0`.
    Follow {
        /// The trajectory.
        trajectory: Arc<dyn Trajectory + Send + Sync>,
        /// When it started.
        t0: SimTime,
    },
    /// Apply a body velocity directly (teleop).
    Velocity(Twist2),
}

impl Motion {
    /// Follow `trajectory` from `t0`.
    pub fn follow(trajectory: impl Trajectory + Send + Sync + 'static, t0: SimTime) -> Self {
        Self::Follow {
            trajectory: Arc::new(trajectory),
            t0,
        }
    }

    /// `n` reference points from `now` at the step `ts_s` (`n = 1`: the reference now);
    /// `pose` stands in for a direct velocity command, which has no reference.
    pub fn horizon(&self, now: SimTime, ts_s: f64, n: usize, pose: &Pose2) -> Vec<RefPoint> {
        match self {
            Self::Hold(p) => vec![RefPoint::new(*p, Twist2::default()); n],
            Self::Follow { trajectory, t0 } => {
                let t = (now.0.saturating_sub(t0.0)) as f64 / 1e9;
                trajectory.horizon(t, ts_s, n)
            }
            Self::Velocity(_) => vec![RefPoint::new(*pose, Twist2::default()); n],
        }
    }
}

/// A pose held still (zero feed-forward velocity).
pub struct Still(pub Pose2);

impl Trajectory for Still {
    fn sample(&self, _t_s: f64) -> RefPoint {
        RefPoint::new(self.0, Twist2::default())
    }

    fn duration_s(&self) -> f64 {
        0.0
    }
}

/// Holding `goal` while it drifts at `drift` (inertial, m/s): the MPC gets the drift as
/// feed-forward instead of lagging behind a floating target.
pub fn drifting_hold(goal: Pose2, drift: Vector2<f64>, now: SimTime) -> Motion {
    Motion::follow(
        Drifting {
            inner: Still(goal),
            drift,
        },
        now,
    )
}

/// A trajectory carried along by a constant drift (a search pattern around a drifting datum).
pub struct Drifting<T> {
    /// The trajectory in the drifting frame.
    pub inner: T,
    /// The drift, inertial, m/s.
    pub drift: Vector2<f64>,
}

impl<T: Trajectory> Trajectory for Drifting<T> {
    fn sample(&self, t_s: f64) -> RefPoint {
        let mut r = self.inner.sample(t_s);
        r.pose.x_m += self.drift.x * t_s;
        r.pose.y_m += self.drift.y * t_s;
        // The drift adds to the feed-forward velocity, seen in the desired body frame.
        let (s, c) = r.pose.yaw_rad.sin_cos();
        r.twist.u_mps += c * self.drift.x + s * self.drift.y;
        r.twist.v_mps += -s * self.drift.x + c * self.drift.y;
        r
    }

    fn duration_s(&self) -> f64 {
        self.inner.duration_s()
    }
}

/// The waypoints of a search pattern around `centre`.
pub fn search_path(s: &SearchSpec, centre: &Pose2) -> Vec<Vector2<f64>> {
    let c = centre.position();
    let mut pts = vec![c];
    match s.pattern {
        SearchPattern::ExpandingSquare => {
            let dirs = [
                Vector2::new(1.0, 0.0),
                Vector2::new(0.0, 1.0),
                Vector2::new(-1.0, 0.0),
                Vector2::new(0.0, -1.0),
            ];
            let mut p = c;
            let mut k = 0;
            loop {
                let len = s.spacing_m * (k / 2 + 1) as f64;
                p += dirs[k % 4] * len;
                if (p - c).abs().max() > s.extent_m {
                    break;
                }
                pts.push(p);
                k += 1;
            }
        }
        SearchPattern::Lawnmower => {
            let mut y = -s.extent_m;
            let mut right = true;
            while y <= s.extent_m + 1e-9 {
                let (a, b) = if right {
                    (-s.extent_m, s.extent_m)
                } else {
                    (s.extent_m, -s.extent_m)
                };
                pts.push(c + Vector2::new(a, y));
                pts.push(c + Vector2::new(b, y));
                right = !right;
                y += s.spacing_m;
            }
        }
    }
    pts
}
