//! Reference generation: the paper's interim targets, and time-parametrised trajectories with
//! velocity feed-forward for the MPC.
//!
//! A [`RefPoint`] is a desired pose `eta_d` in the inertial frame with its desired velocity
//! `v_d` expressed in the desired body frame, so that `d eta_d / dt = R(psi_d) v_d`: exactly the
//! `v_d` of the MPC's error model (`d eta_e/dt = v - R^T(psi_e) v_d - S(omega) eta_e`).
//!
//! - [`interim_targets`]: the paper's "target generation": evenly spaced poses on the straight
//!   line from the current pose to the goal.
//! - [`LinearMove`]: the same line, time-parametrised at a cruise speed.
//! - [`Circle`], [`FigureEight`], [`Polyline`]: closed or open paths travelled at constant
//!   speed (arc-length parametrised), with the heading held fixed (the holonomic
//!   fully-actuated mode, as in the paper's pool experiments) or along the path tangent.

use crate::model::{wrap_angle, Pose2, Twist2};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A desired pose and its feed-forward velocity.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RefPoint {
    /// Desired pose `eta_d` in the inertial frame.
    pub pose: Pose2,
    /// Desired velocity `v_d` in the desired body frame.
    pub twist: Twist2,
}

impl RefPoint {
    /// A reference point from a desired pose and its desired body-frame velocity.
    pub fn new(pose: Pose2, twist: Twist2) -> Self {
        Self { pose, twist }
    }
}

/// An error building a reference.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReferenceError {
    /// A size or speed that must be positive is not.
    #[error("{name} must be finite and > 0, got {value}")]
    NotPositive {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A polyline needs at least two distinct points.
    #[error("a waypoint path needs at least two distinct points, got {0}")]
    TooFewWaypoints(usize),
}

fn positive(name: &'static str, value: f64) -> Result<f64, ReferenceError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ReferenceError::NotPositive { name, value })
    }
}

/// How a path reference sets the desired heading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeadingMode {
    /// Hold this heading (radians) while translating: the fully-actuated mode.
    Fixed(f64),
    /// Face along the direction of travel.
    Tangent,
}

/// A reference that gives a [`RefPoint`] at any time since its start.
pub trait Trajectory {
    /// The reference at `t_s` seconds after the start (clamped to `[0, duration]` for finite
    /// trajectories; periodic ones repeat).
    fn sample(&self, t_s: f64) -> RefPoint;

    /// Duration of one pass (one lap for closed paths), seconds.
    fn duration_s(&self) -> f64;

    /// `n` samples `ts_s` apart starting at `t0_s`: the MPC's horizon reference.
    fn horizon(&self, t0_s: f64, ts_s: f64, n: usize) -> Vec<RefPoint> {
        (0..n)
            .map(|k| self.sample(t0_s + k as f64 * ts_s))
            .collect()
    }
}

/// Builds the reference point for a position, path velocity and acceleration (inertial
/// frame) under a heading mode.
fn ref_from_motion(
    p: Vector2<f64>,
    vel: Vector2<f64>,
    acc: Vector2<f64>,
    heading: HeadingMode,
) -> RefPoint {
    let speed_sq = vel.norm_squared();
    let (yaw, yaw_rate) = match heading {
        HeadingMode::Fixed(yaw) => (yaw, 0.0),
        HeadingMode::Tangent => {
            let yaw = vel.y.atan2(vel.x);
            // d/dt atan2(vy, vx) = (vx ay - vy ax) / |v|^2.
            let rate = if speed_sq > 1e-18 {
                (vel.x * acc.y - vel.y * acc.x) / speed_sq
            } else {
                0.0
            };
            (yaw, rate)
        }
    };
    let (s, c) = yaw.sin_cos();
    // v_d = R^T(psi_d) d(p_d)/dt.
    let u = c * vel.x + s * vel.y;
    let v = -s * vel.x + c * vel.y;
    RefPoint {
        pose: Pose2::new(p.x, p.y, wrap_angle(yaw)),
        twist: Twist2::new(u, v, yaw_rate),
    }
}

/// The paper's target generation: `count` interim targets evenly spaced from `from`
/// (exclusive) to `to` (inclusive), headings interpolated the short way round.
pub fn interim_targets(from: &Pose2, to: &Pose2, count: usize) -> Vec<Pose2> {
    let dyaw = wrap_angle(to.yaw_rad - from.yaw_rad);
    (1..=count)
        .map(|i| {
            let s = i as f64 / count as f64;
            Pose2::new(
                from.x_m + s * (to.x_m - from.x_m),
                from.y_m + s * (to.y_m - from.y_m),
                wrap_angle(from.yaw_rad + s * dyaw),
            )
        })
        .collect()
}

/// A straight move from one pose to another at a cruise speed and yaw rate; position and
/// heading arrive together (the slower of the two sets the duration).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearMove {
    from: Pose2,
    to: Pose2,
    duration_s: f64,
}

impl LinearMove {
    /// A move at most `speed_mps` and `yaw_rate_radps`.
    ///
    /// # Errors
    /// [`ReferenceError::NotPositive`] for a non-positive speed or rate.
    pub fn new(
        from: Pose2,
        to: Pose2,
        speed_mps: f64,
        yaw_rate_radps: f64,
    ) -> Result<Self, ReferenceError> {
        let speed = positive("speed_mps", speed_mps)?;
        let rate = positive("yaw_rate_radps", yaw_rate_radps)?;
        let distance = (to.position() - from.position()).norm();
        let turn = wrap_angle(to.yaw_rad - from.yaw_rad).abs();
        Ok(Self {
            from,
            to,
            duration_s: (distance / speed).max(turn / rate),
        })
    }
}

impl Trajectory for LinearMove {
    fn sample(&self, t_s: f64) -> RefPoint {
        if self.duration_s <= 0.0 {
            return RefPoint {
                pose: self.to,
                twist: Twist2::default(),
            };
        }
        let t = t_s.clamp(0.0, self.duration_s);
        let s = t / self.duration_s;
        let dyaw = wrap_angle(self.to.yaw_rad - self.from.yaw_rad);
        let yaw = wrap_angle(self.from.yaw_rad + s * dyaw);
        let moving = t_s >= 0.0 && t_s < self.duration_s;
        let vel = if moving {
            (self.to.position() - self.from.position()) / self.duration_s
        } else {
            Vector2::zeros()
        };
        let rate = if moving { dyaw / self.duration_s } else { 0.0 };
        let p = self.from.position() + s * (self.to.position() - self.from.position());
        let (sn, c) = yaw.sin_cos();
        RefPoint {
            pose: Pose2::new(p.x, p.y, yaw),
            twist: Twist2::new(c * vel.x + sn * vel.y, -sn * vel.x + c * vel.y, rate),
        }
    }

    fn duration_s(&self) -> f64 {
        self.duration_s
    }
}

/// A circle travelled at constant speed, counter-clockwise seen from above, starting at
/// angle `start_angle_rad` around the centre.
#[derive(Debug, Clone, PartialEq)]
pub struct Circle {
    centre: Vector2<f64>,
    radius_m: f64,
    speed_mps: f64,
    start_angle_rad: f64,
    heading: HeadingMode,
}

impl Circle {
    /// A circle of `diameter_m` around `centre` at `speed_mps`.
    ///
    /// # Errors
    /// [`ReferenceError::NotPositive`] for a non-positive diameter or speed.
    pub fn new(
        centre: Vector2<f64>,
        diameter_m: f64,
        speed_mps: f64,
        start_angle_rad: f64,
        heading: HeadingMode,
    ) -> Result<Self, ReferenceError> {
        Ok(Self {
            centre,
            radius_m: positive("diameter_m", diameter_m)? / 2.0,
            speed_mps: positive("speed_mps", speed_mps)?,
            start_angle_rad,
            heading,
        })
    }
}

impl Trajectory for Circle {
    fn sample(&self, t_s: f64) -> RefPoint {
        let w = self.speed_mps / self.radius_m;
        let a = self.start_angle_rad + w * t_s;
        let (s, c) = a.sin_cos();
        let r = self.radius_m;
        ref_from_motion(
            self.centre + Vector2::new(r * c, r * s),
            Vector2::new(-r * w * s, r * w * c),
            Vector2::new(-r * w * w * c, -r * w * w * s),
            self.heading,
        )
    }

    fn duration_s(&self) -> f64 {
        2.0 * PI * self.radius_m / self.speed_mps
    }
}

/// Arc-length table of a closed parametric curve `phi in [0, 2 pi)`, for constant-speed
/// travel: `phi(s)` is found by bisection on the cumulative length.
#[derive(Debug, Clone, PartialEq)]
struct ArcTable {
    /// Cumulative length at `phi_k = 2 pi k / n`, `len[0] = 0`, `len[n]` = total.
    len: Vec<f64>,
}

impl ArcTable {
    fn new(speed_at: impl Fn(f64) -> f64, n: usize) -> Self {
        // Simpson's rule on each cell: the curves here are smooth, so this is accurate to
        // ~1e-12 relative with a few thousand cells.
        let h = 2.0 * PI / n as f64;
        let mut len = Vec::with_capacity(n + 1);
        len.push(0.0);
        let mut total = 0.0;
        for k in 0..n {
            let a = k as f64 * h;
            total += h / 6.0 * (speed_at(a) + 4.0 * speed_at(a + h / 2.0) + speed_at(a + h));
            len.push(total);
        }
        Self { len }
    }

    fn total(&self) -> f64 {
        self.len[self.len.len() - 1]
    }

    /// `phi` at arc length `s` in `[0, total)`, with Newton refinement inside the cell.
    fn phi_at(&self, s: f64, speed_at: impl Fn(f64) -> f64) -> f64 {
        let n = self.len.len() - 1;
        let h = 2.0 * PI / n as f64;
        let k = self.len.partition_point(|&l| l <= s).clamp(1, n) - 1;
        let mut phi = k as f64 * h + h * (s - self.len[k]) / (self.len[k + 1] - self.len[k]);
        for _ in 0..3 {
            // Length from phi_k to phi by a 2-point Gauss rule is enough within one cell.
            let a = k as f64 * h;
            let m = 0.5 * (phi - a);
            let c = 0.5 * (phi + a);
            let g = 1.0 / 3f64.sqrt();
            let partial = m * (speed_at(c - m * g) + speed_at(c + m * g));
            let residual = self.len[k] + partial - s;
            phi -= residual / speed_at(phi);
        }
        phi
    }
}

/// A figure-eight (Gerono lemniscate) `x = (Lx/2) sin(2 phi)`, `y = (Ly/2) sin(phi)`
/// centred on `centre`, of extent `Lx` by `Ly` (the paper's is 2 m by 2.12 m), travelled at
/// constant speed; it crosses itself at the centre.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureEight {
    centre: Vector2<f64>,
    half_x_m: f64,
    half_y_m: f64,
    speed_mps: f64,
    heading: HeadingMode,
    table: ArcTable,
}

impl FigureEight {
    /// A figure-eight of extent `extent_x_m` by `extent_y_m` at `speed_mps`.
    ///
    /// # Errors
    /// [`ReferenceError::NotPositive`] for a non-positive extent or speed.
    pub fn new(
        centre: Vector2<f64>,
        extent_x_m: f64,
        extent_y_m: f64,
        speed_mps: f64,
        heading: HeadingMode,
    ) -> Result<Self, ReferenceError> {
        let half_x_m = positive("extent_x_m", extent_x_m)? / 2.0;
        let half_y_m = positive("extent_y_m", extent_y_m)? / 2.0;
        let speed_mps = positive("speed_mps", speed_mps)?;
        let table = ArcTable::new(|p| Self::dp(half_x_m, half_y_m, p).norm(), 4096);
        Ok(Self {
            centre,
            half_x_m,
            half_y_m,
            speed_mps,
            heading,
            table,
        })
    }

    fn dp(ax: f64, ay: f64, phi: f64) -> Vector2<f64> {
        Vector2::new(2.0 * ax * (2.0 * phi).cos(), ay * phi.cos())
    }

    fn ddp(ax: f64, ay: f64, phi: f64) -> Vector2<f64> {
        Vector2::new(-4.0 * ax * (2.0 * phi).sin(), -ay * phi.sin())
    }

    /// Length of one lap, metres.
    pub fn length_m(&self) -> f64 {
        self.table.total()
    }
}

impl Trajectory for FigureEight {
    fn sample(&self, t_s: f64) -> RefPoint {
        let (ax, ay) = (self.half_x_m, self.half_y_m);
        let s = (self.speed_mps * t_s).rem_euclid(self.table.total());
        let phi = self.table.phi_at(s, |p| Self::dp(ax, ay, p).norm());
        let dp = Self::dp(ax, ay, phi);
        let ddp = Self::ddp(ax, ay, phi);
        let g = dp.norm();
        // phi' = V / |dp|, phi'' = -V^2 (dp . ddp) / |dp|^4.
        let phi_dot = self.speed_mps / g;
        let phi_ddot = -self.speed_mps * self.speed_mps * dp.dot(&ddp) / g.powi(4);
        let p = self.centre + Vector2::new(ax * (2.0 * phi).sin(), ay * phi.sin());
        ref_from_motion(
            p,
            dp * phi_dot,
            ddp * phi_dot * phi_dot + dp * phi_ddot,
            self.heading,
        )
    }

    fn duration_s(&self) -> f64 {
        self.table.total() / self.speed_mps
    }
}

/// A waypoint polyline travelled at constant speed, stopping at the last point. With
/// [`HeadingMode::Tangent`] the heading jumps at corners (the MPC's heading weight smooths it).
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    points: Vec<Vector2<f64>>,
    cumulative_m: Vec<f64>,
    speed_mps: f64,
    heading: HeadingMode,
}

impl Polyline {
    /// A path through `points` (repeated consecutive points are dropped) at `speed_mps`.
    ///
    /// # Errors
    /// [`ReferenceError::TooFewWaypoints`] with fewer than two distinct points,
    /// [`ReferenceError::NotPositive`] for a non-positive speed.
    pub fn new(
        points: &[Vector2<f64>],
        speed_mps: f64,
        heading: HeadingMode,
    ) -> Result<Self, ReferenceError> {
        let speed_mps = positive("speed_mps", speed_mps)?;
        let mut kept: Vec<Vector2<f64>> = Vec::with_capacity(points.len());
        for p in points {
            if kept.last().is_none_or(|q| (p - q).norm() > 1e-9) {
                kept.push(*p);
            }
        }
        if kept.len() < 2 {
            return Err(ReferenceError::TooFewWaypoints(kept.len()));
        }
        let mut cumulative_m = vec![0.0];
        for w in kept.windows(2) {
            let last = cumulative_m[cumulative_m.len() - 1];
            cumulative_m.push(last + (w[1] - w[0]).norm());
        }
        Ok(Self {
            points: kept,
            cumulative_m,
            speed_mps,
            heading,
        })
    }

    /// Total length, metres.
    pub fn length_m(&self) -> f64 {
        self.cumulative_m[self.cumulative_m.len() - 1]
    }
}

impl Trajectory for Polyline {
    fn sample(&self, t_s: f64) -> RefPoint {
        let total = self.length_m();
        let s = (self.speed_mps * t_s).clamp(0.0, total);
        let seg = self
            .cumulative_m
            .partition_point(|&c| c <= s)
            .clamp(1, self.points.len() - 1)
            - 1;
        let (a, b) = (self.points[seg], self.points[seg + 1]);
        let dir = (b - a) / (b - a).norm();
        let p = a + dir * (s - self.cumulative_m[seg]);
        let moving = t_s >= 0.0 && s < total;
        let vel = if moving {
            dir * self.speed_mps
        } else {
            Vector2::zeros()
        };
        let heading = match self.heading {
            // At the end the tangent is the last segment's direction.
            HeadingMode::Tangent => HeadingMode::Fixed(dir.y.atan2(dir.x)),
            fixed => fixed,
        };
        ref_from_motion(p, vel, Vector2::zeros(), heading)
    }

    fn duration_s(&self) -> f64 {
        self.length_m() / self.speed_mps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Checks `d eta_d/dt = R(psi_d) v_d` by central differences over one lap.
    fn check_feed_forward(traj: &dyn Trajectory, tol: f64) {
        let h = 1e-4;
        let n = 500;
        for k in 1..n {
            let t = traj.duration_s() * k as f64 / n as f64;
            let a = traj.sample(t - h).pose;
            let b = traj.sample(t + h).pose;
            let r = traj.sample(t);
            let d = (b.position() - a.position()) / (2.0 * h);
            let dyaw = wrap_angle(b.yaw_rad - a.yaw_rad) / (2.0 * h);
            let (s, c) = r.pose.yaw_rad.sin_cos();
            let v = r.twist;
            let world = Vector2::new(c * v.u_mps - s * v.v_mps, s * v.u_mps + c * v.v_mps);
            assert!((world - d).norm() < tol, "t = {t}: {world:?} vs {d:?}");
            assert!(
                (v.r_radps - dyaw).abs() < tol,
                "t = {t}: {} vs {dyaw}",
                v.r_radps
            );
        }
    }

    #[test]
    fn interim_targets_are_evenly_spaced_and_end_at_the_goal() {
        let from = Pose2::new(0.0, 0.0, 3.0);
        let to = Pose2::new(1.0, -2.0, -3.0);
        let t = interim_targets(&from, &to, 4);
        assert_eq!(t.len(), 4);
        assert!((t[3].position() - to.position()).norm() < 1e-12);
        assert!((t[0].position() - Vector2::new(0.25, -0.5)).norm() < 1e-12);
        // Heading goes the short way through pi, not through zero.
        let step = 2.0 * PI - 6.0;
        assert!((wrap_angle(t[0].yaw_rad - 3.0) - step / 4.0).abs() < 1e-12);
    }

    #[test]
    fn circle_has_radius_speed_and_feed_forward() {
        let c = Circle::new(
            Vector2::new(3.0, 3.0),
            2.4,
            0.06,
            0.0,
            HeadingMode::Fixed(0.5),
        )
        .unwrap();
        assert!((c.duration_s() - PI * 2.4 / 0.06).abs() < 1e-9);
        for k in 0..100 {
            let r = c.sample(k as f64 * 1.7);
            assert!(((r.pose.position() - Vector2::new(3.0, 3.0)).norm() - 1.2).abs() < 1e-12);
            assert!((r.twist.as_vector().xy().norm() - 0.06).abs() < 1e-12);
            assert_eq!(r.pose.yaw_rad, 0.5);
        }
        check_feed_forward(&c, 1e-7);
        let tangent = Circle::new(Vector2::zeros(), 2.0, 0.5, 1.0, HeadingMode::Tangent).unwrap();
        check_feed_forward(&tangent, 1e-7);
        // Along the tangent the whole speed is surge and the yaw rate is V / R.
        let r = tangent.sample(2.0);
        assert!((r.twist.u_mps - 0.5).abs() < 1e-12 && r.twist.v_mps.abs() < 1e-12);
        assert!((r.twist.r_radps - 0.5).abs() < 1e-12);
    }

    #[test]
    fn figure_eight_has_the_requested_extents_and_constant_speed() {
        let f =
            FigureEight::new(Vector2::zeros(), 2.0, 2.12, 0.06, HeadingMode::Fixed(0.0)).unwrap();
        let n = 20_000;
        let (mut min, mut max) = (Vector2::repeat(f64::MAX), Vector2::repeat(f64::MIN));
        for k in 0..n {
            let p = f
                .sample(f.duration_s() * k as f64 / n as f64)
                .pose
                .position();
            min = min.inf(&p);
            max = max.sup(&p);
        }
        assert!(
            ((max.x - min.x) - 2.0).abs() < 1e-6,
            "x extent {}",
            max.x - min.x
        );
        assert!(
            ((max.y - min.y) - 2.12).abs() < 1e-6,
            "y extent {}",
            max.y - min.y
        );
        // Brute-force lap length by fine chords matches the arc table.
        let chords: f64 = (0..200_000)
            .map(|k| {
                let a = 2.0 * PI * k as f64 / 200_000.0;
                let b = 2.0 * PI * (k + 1) as f64 / 200_000.0;
                let p = |t: f64| Vector2::new((2.0 * t).sin(), 1.06 * t.sin());
                (p(b) - p(a)).norm()
            })
            .sum();
        assert!(
            (chords - f.length_m()).abs() < 1e-6,
            "{chords} vs {}",
            f.length_m()
        );
        // Equal time steps cover equal arc lengths: constant speed.
        let dt = 0.5;
        for k in 0..200 {
            let a = f.sample(k as f64 * dt).pose.position();
            let b = f.sample(k as f64 * dt + 1e-3).pose.position();
            assert!(((b - a).norm() / 1e-3 - 0.06).abs() < 1e-5);
        }
        check_feed_forward(&f, 1e-6);
        let t = FigureEight::new(Vector2::zeros(), 2.0, 2.12, 0.3, HeadingMode::Tangent).unwrap();
        check_feed_forward(&t, 1e-5);
    }

    #[test]
    fn polyline_passes_through_every_waypoint_and_stops() {
        let pts = [
            Vector2::new(0.0, 0.0),
            Vector2::new(2.0, 0.0),
            Vector2::new(2.0, 0.0),
            Vector2::new(2.0, 1.0),
        ];
        let p = Polyline::new(&pts, 0.5, HeadingMode::Tangent).unwrap();
        assert!((p.length_m() - 3.0).abs() < 1e-12);
        assert!((p.sample(4.0).pose.position() - pts[1]).norm() < 1e-12);
        let end = p.sample(100.0);
        assert!((end.pose.position() - pts[3]).norm() < 1e-12);
        assert_eq!(end.twist, Twist2::default());
        // On the second leg the tangent heading is north and the motion is pure surge.
        let r = p.sample(5.0);
        assert!((r.pose.yaw_rad - PI / 2.0).abs() < 1e-12);
        assert!((r.twist.u_mps - 0.5).abs() < 1e-12);
        assert_eq!(
            Polyline::new(&pts[1..3], 0.5, HeadingMode::Tangent).unwrap_err(),
            ReferenceError::TooFewWaypoints(1)
        );
    }

    #[test]
    fn linear_move_arrives_at_the_goal_and_respects_rates() {
        let m = LinearMove::new(
            Pose2::new(0.0, 0.0, 0.0),
            Pose2::new(0.3, 0.4, 1.0),
            0.1,
            0.5,
        )
        .unwrap();
        assert!((m.duration_s() - 5.0).abs() < 1e-12);
        let mid = m.sample(2.5);
        assert!((mid.pose.position() - Vector2::new(0.15, 0.2)).norm() < 1e-12);
        assert!((mid.twist.as_vector().xy().norm() - 0.1).abs() < 1e-12);
        assert!((mid.twist.r_radps - 0.2).abs() < 1e-12);
        let end = m.sample(9.0);
        assert_eq!(end.pose, Pose2::new(0.3, 0.4, 1.0));
        assert_eq!(end.twist, Twist2::default());
        assert!(LinearMove::new(Pose2::default(), Pose2::default(), 0.0, 1.0).is_err());
    }

    #[test]
    fn horizon_samples_at_the_step() {
        let c = Circle::new(Vector2::zeros(), 2.0, 0.1, 0.0, HeadingMode::Fixed(0.0)).unwrap();
        let h = c.horizon(3.0, 0.1, 5);
        assert_eq!(h.len(), 5);
        assert_eq!(h[4], c.sample(3.4));
    }
}
