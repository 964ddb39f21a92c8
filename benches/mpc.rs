//! mpc benchmarks (criterion): one closed-loop MPC step (update + solve) on the paper's
//! circle, at N = 10, 20, 40, against a baseline that rebuilds the solver every step. A
//! separate timed loop prints the median and 99th percentile of 2000 steps and the
//! interior-point iteration counts, also for the other slack grouping and without state
//! bounds. `clarabel_only` turns off the equality-constrained first solve
//! (`MpcSettings::equality_first`): every step calls Clarabel, as before it existed; the
//! `eq_share` column is the share of steps the equality-constrained solve answered.

use criterion::{black_box, BenchmarkId, Criterion};
use nalgebra::Vector3;
use quadboat::control::mpc::{
    pose_from_error, Mpc, MpcSettings, RefPoint, SlackGrouping, UpdateMode,
};
use quadboat::model::{wrap_angle, Pose2, Twist2};
use std::time::Instant;

const TS: f64 = 0.1;

/// Exact pose after holding the body twist `v` for `dt_s`.
fn propagate(pose: &Pose2, v: &Vector3<f64>, dt_s: f64) -> Pose2 {
    let th = v.z * dt_s;
    let (dx, dy) = if th.abs() < 1e-9 {
        (v.x * dt_s, v.y * dt_s)
    } else {
        let (s, c) = th.sin_cos();
        (
            (s * v.x - (1.0 - c) * v.y) / v.z,
            ((1.0 - c) * v.x + s * v.y) / v.z,
        )
    };
    let (sp, cp) = pose.yaw_rad.sin_cos();
    Pose2::new(
        pose.x_m + cp * dx - sp * dy,
        pose.y_m + sp * dx + cp * dy,
        pose.yaw_rad + th,
    )
}

/// The paper's 2.4 m circle at 0.06 m/s, sampled from step `start` over `n + 1` points.
fn circle(start: usize, n: usize) -> Vec<RefPoint> {
    let (radius, speed) = (1.2, 0.06);
    let rate = speed / radius;
    (0..=n)
        .map(|k| {
            let a = rate * (start + k) as f64 * TS;
            let pose = Pose2::new(
                radius * a.cos(),
                radius * a.sin(),
                wrap_angle(a + std::f64::consts::FRAC_PI_2),
            );
            RefPoint::new(pose, Twist2::new(speed, 0.0, rate))
        })
        .collect()
}

/// A closed loop: controller, simulated pose and precomputed references.
struct Loop {
    mpc: Mpc,
    pose: Pose2,
    refs: Vec<Vec<RefPoint>>,
    tick: usize,
}

impl Loop {
    fn new(n: usize, mode: UpdateMode, equality_first: bool) -> Self {
        Self::with_state_bounds(n, mode, Some(SlackGrouping::PerStage), equality_first)
    }

    /// `state_rows`: `None` drops the soft state rows and slacks, to show their cost.
    fn with_state_bounds(
        n: usize,
        mode: UpdateMode,
        state_rows: Option<SlackGrouping>,
        equality_first: bool,
    ) -> Self {
        let mut settings = MpcSettings {
            horizon_steps: n,
            update_mode: mode,
            equality_first,
            ..MpcSettings::default()
        };
        match state_rows {
            Some(grouping) => {
                if let Some(b) = settings.state_bounds.as_mut() {
                    b.slack_grouping = grouping;
                }
            }
            None => settings.state_bounds = None,
        }
        let refs: Vec<_> = (0..500).map(|s| circle(s, n)).collect();
        let pose = pose_from_error(&Vector3::new(0.15, 0.125, 0.49), &refs[0][0].pose);
        Self {
            mpc: Mpc::new(settings).expect("benchmark settings are valid"),
            pose,
            refs,
            tick: 0,
        }
    }

    /// One control period; returns the iteration count of the solve.
    fn step(&mut self) -> u32 {
        let reference = &self.refs[self.tick % self.refs.len()];
        if self.tick.is_multiple_of(self.refs.len()) {
            // Wrapping the reference table: restart the vehicle from the same offset.
            self.pose = pose_from_error(&Vector3::new(0.15, 0.125, 0.49), &reference[0].pose);
            self.mpc.reset();
        }
        let out = self
            .mpc
            .step_from_pose(&self.pose, reference)
            .expect("benchmark inputs are valid");
        self.pose = propagate(&self.pose, &out.command, TS);
        self.tick += 1;
        black_box(out.iterations)
    }
}

fn bench_steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("mpc_step");
    for n in [10, 20, 40] {
        let mut lp = Loop::new(n, UpdateMode::InPlace, true);
        group.bench_with_input(BenchmarkId::new("in_place", n), &n, |b, _| {
            b.iter(|| lp.step())
        });
        let mut lp = Loop::new(n, UpdateMode::InPlace, false);
        group.bench_with_input(BenchmarkId::new("clarabel_only", n), &n, |b, _| {
            b.iter(|| lp.step())
        });
        let mut lp = Loop::new(n, UpdateMode::Rebuild, false);
        group.bench_with_input(BenchmarkId::new("rebuild", n), &n, |b, _| {
            b.iter(|| lp.step())
        });
    }
    group.finish();
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let idx = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[idx]
}

fn tail_report() {
    println!("\n2000 closed-loop steps per case (wall clock, this machine):");
    println!(
        "{:<10} {:>12} {:>6} {:>4} {:>12} {:>12} {:>12} {:>10} {:>10} {:>8}",
        "mode",
        "state_rows",
        "eq_1st",
        "N",
        "median_us",
        "p99_us",
        "max_us",
        "iter_mean",
        "iter_max",
        "eq_share"
    );
    for n in [10, 20, 40] {
        for (mode, bounds, equality_first) in [
            (UpdateMode::InPlace, Some(SlackGrouping::PerStage), true),
            (UpdateMode::InPlace, Some(SlackGrouping::PerStage), false),
            (UpdateMode::Rebuild, Some(SlackGrouping::PerStage), false),
            (
                UpdateMode::InPlace,
                Some(SlackGrouping::PerComponent),
                false,
            ),
            (UpdateMode::InPlace, None, false),
        ] {
            let mut lp = Loop::with_state_bounds(n, mode, bounds, equality_first);
            for _ in 0..50 {
                lp.step();
            }
            let mut times = Vec::with_capacity(2000);
            let mut iters = Vec::with_capacity(2000);
            for _ in 0..2000 {
                let t = Instant::now();
                let it = lp.step();
                times.push(t.elapsed().as_secs_f64() * 1e6);
                iters.push(it);
            }
            times.sort_by(f64::total_cmp);
            let stats = lp.mpc.stats();
            let eq_share = stats.equality_solves as f64 / stats.solves.max(1) as f64;
            let mean_it = iters.iter().map(|&i| f64::from(i)).sum::<f64>() / iters.len() as f64;
            println!(
                "{:<10} {:>12} {:>6} {:>4} {:>12.1} {:>12.1} {:>12.1} {:>10.2} {:>10} {:>8.3}",
                format!("{mode:?}"),
                match bounds {
                    Some(SlackGrouping::PerStage) => "per_stage",
                    Some(SlackGrouping::PerComponent) => "per_comp",
                    None => "none",
                },
                equality_first,
                n,
                percentile(&times, 0.5),
                percentile(&times, 0.99),
                times[times.len() - 1],
                mean_it,
                iters.iter().max().copied().unwrap_or(0),
                eq_share
            );
        }
    }
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    bench_steps(&mut c);
    c.final_summary();
    tail_report();
}
