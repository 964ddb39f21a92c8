//! Integration tests of the mpc module: the error model against exact kinematics, closed-loop
//! convergence on the kinematic model, LQR and dense-KKT optimality in the unconstrained
//! case, in-place updates against rebuilt solvers, the fallback path and soft bounds.

use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverJSONReadWrite, SolverStatus,
};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use quadboat::control::mpc::model::euler_step;
use quadboat::control::mpc::{
    pose_from_error, FallbackMode, FallbackReason, Mpc, MpcSettings, MpcStatus, RefPoint,
    SlackGrouping, UpdateMode,
};
use quadboat::model::{wrap_angle, Pose2, Twist2};

const TS: f64 = 0.1;

/// Exact pose after holding the body twist `v` for `dt_s` (closed-form SE(2) exponential).
fn propagate(pose: &Pose2, v: &Vector3<f64>, dt_s: f64) -> Pose2 {
    let (u, w, r) = (v.x, v.y, v.z);
    let th = r * dt_s;
    let (dx, dy) = if th.abs() < 1e-9 {
        (u * dt_s, w * dt_s)
    } else {
        let (s, c) = th.sin_cos();
        ((s * u - (1.0 - c) * w) / r, ((1.0 - c) * u + s * w) / r)
    };
    let (sp, cp) = pose.yaw_rad.sin_cos();
    Pose2::new(
        pose.x_m + cp * dx - sp * dy,
        pose.y_m + sp * dx + cp * dy,
        pose.yaw_rad + th,
    )
}

/// `d eta / dt = R(psi) v`, the paper's kinematics.
fn eta_rate(eta: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let (s, c) = eta.z.sin_cos();
    Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

fn rk4(eta: &Vector3<f64>, t: f64, dt: f64, v: impl Fn(f64) -> Vector3<f64>) -> Vector3<f64> {
    let k1 = eta_rate(eta, &v(t));
    let k2 = eta_rate(&(eta + 0.5 * dt * k1), &v(t + 0.5 * dt));
    let k3 = eta_rate(&(eta + 0.5 * dt * k2), &v(t + 0.5 * dt));
    let k4 = eta_rate(&(eta + dt * k3), &v(t + dt));
    eta + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
}

fn pose_of(eta: &Vector3<f64>) -> Pose2 {
    Pose2::new(eta.x, eta.y, eta.z)
}

#[test]
fn exact_propagation_matches_rk4() {
    let v = Vector3::new(0.5, -0.2, 0.8);
    let start = Pose2::new(1.0, -1.0, 0.4);
    let mut eta = start.as_vector();
    let steps = 1000;
    for i in 0..steps {
        eta = rk4(&eta, i as f64 * 1e-3, 1e-3, |_| v);
    }
    let exact = propagate(&start, &v, 1.0);
    assert!((exact.as_vector() - eta).norm() < 1e-12);
}

/// Integrates the vehicle and the reference with RK4 and the error model with forward Euler
/// at step `dt`; returns the largest error-model deviation over 2 s.
fn error_model_deviation(dt: f64) -> f64 {
    let v = |t: f64| {
        Vector3::new(
            0.3 + 0.2 * t.sin(),
            0.2 * (0.7 * t).cos(),
            0.4 * (0.5 * t).cos(),
        )
    };
    let v_d = |t: f64| Vector3::new(0.25, -0.1, 0.3 - 0.1 * t);
    let mut eta = Vector3::new(0.2, -0.1, 0.3);
    let mut eta_d = Vector3::new(0.0, 0.05, -0.1);
    let mut eta_e = pose_of(&eta).error_to(&pose_of(&eta_d));
    let steps = (2.0 / dt).round() as usize;
    let mut worst: f64 = 0.0;
    for i in 0..steps {
        let t = i as f64 * dt;
        // The error model takes the input held over the step at its left end.
        eta_e = euler_step(&eta_e, &v(t), &v_d(t), dt);
        eta = rk4(&eta, t, dt, v);
        eta_d = rk4(&eta_d, t, dt, v_d);
        let truth = pose_of(&eta).error_to(&pose_of(&eta_d));
        worst = worst.max((truth - eta_e).norm());
    }
    worst
}

#[test]
fn error_model_is_consistent_with_exact_kinematics() {
    let coarse = error_model_deviation(1e-3);
    let fine = error_model_deviation(1e-4);
    // First-order (Euler) convergence: ten times smaller step, about ten times smaller error.
    assert!(fine < 2e-4, "fine deviation {fine}");
    let ratio = coarse / fine;
    assert!((7.0..13.0).contains(&ratio), "ratio {ratio}");
}

fn hold(goal: Pose2, n: usize) -> Vec<RefPoint> {
    vec![RefPoint::new(goal, Twist2::default()); n + 1]
}

fn assert_within_bounds(cmd: &Vector3<f64>, s: &MpcSettings) {
    for i in 0..3 {
        assert!(
            cmd[i] >= s.v_min[i] - 1e-9 && cmd[i] <= s.v_max[i] + 1e-9,
            "command {cmd:?} outside bounds"
        );
    }
}

/// Runs the closed loop on the exact kinematics towards a fixed goal; returns the error
/// norm after each step and whether any command saturated.
fn regulate(offset_body: Vector3<f64>, seconds: f64) -> (Vec<Vector3<f64>>, bool) {
    let settings = MpcSettings::default();
    let n = settings.horizon_steps;
    let goal = Pose2::new(1.0, 2.0, 0.3);
    let reference = hold(goal, n);
    let mut mpc = Mpc::new(settings.clone()).unwrap();
    let mut pose = pose_from_error(&offset_body, &goal);
    let mut errors = Vec::new();
    let mut saturated = false;
    for _ in 0..(seconds / TS).round() as usize {
        let out = mpc.step_from_pose(&pose, &reference).unwrap();
        assert!(out.status.is_solved(), "{:?}", out.status);
        assert_within_bounds(&out.command, &settings);
        saturated |= (0..3).any(|i| (out.command[i].abs() - settings.v_max[i]).abs() < 1e-6);
        pose = propagate(&pose, &out.command, TS);
        errors.push(pose.error_to(&goal));
    }
    (errors, saturated)
}

#[test]
fn converges_from_the_papers_visual_step_offsets() {
    for offset in [
        Vector3::new(0.15, 0.0, 0.0),
        Vector3::new(0.0, 0.125, 0.0),
        Vector3::new(0.0, 0.0, 0.49),
        Vector3::new(0.15, 0.125, 0.49),
    ] {
        let (errors, _) = regulate(offset, 5.0);
        // 3 s in: below a tenth of a millimetre and milliradian.
        for e in &errors[30..] {
            assert!(
                e.xy().norm() < 1e-4 && e.z.abs() < 1e-4,
                "{offset:?}: {e:?}"
            );
        }
    }
}

#[test]
fn large_offset_saturates_and_still_converges() {
    for offset in [Vector3::new(3.0, 0.0, 0.0), Vector3::new(-2.0, 2.5, 2.8)] {
        let (errors, saturated) = regulate(offset, 15.0);
        assert!(saturated, "{offset:?} never saturated");
        // With |u|, |v| <= 0.8 m/s the distance shrinks by at most 0.8 sqrt(2) m/s.
        let speed_limit = 0.8 * 2f64.sqrt();
        for (k, e) in errors.iter().enumerate() {
            let floor = offset.xy().norm() - speed_limit * (k + 1) as f64 * TS;
            assert!(
                e.xy().norm() >= floor - 1e-9,
                "step {k}: faster than the bounds allow"
            );
        }
        let last = errors.last().unwrap();
        assert!(
            last.xy().norm() < 1e-4 && last.z.abs() < 1e-4,
            "{offset:?}: {last:?}"
        );
    }
}

/// A circle of diameter 2.4 m at 0.06 m/s (the paper's pool trajectory), counter-clockwise
/// around the origin, starting at `t0_s`.
fn circle(t0_s: f64, n: usize) -> Vec<RefPoint> {
    let radius = 1.2;
    let speed = 0.06;
    let rate = speed / radius;
    (0..=n)
        .map(|k| {
            let t = t0_s + k as f64 * TS;
            let a = rate * t;
            let pose = Pose2::new(
                radius * a.cos(),
                radius * a.sin(),
                wrap_angle(a + std::f64::consts::FRAC_PI_2),
            );
            RefPoint::new(pose, Twist2::new(speed, 0.0, rate))
        })
        .collect()
}

#[test]
fn tracks_the_papers_circle() {
    let settings = MpcSettings::default();
    let n = settings.horizon_steps;
    let mut mpc = Mpc::new(settings.clone()).unwrap();
    let mut pose = pose_from_error(&Vector3::new(0.1, -0.08, 0.2), &circle(0.0, n)[0].pose);
    let mut worst_late: f64 = 0.0;
    for step in 0..600 {
        let reference = circle(step as f64 * TS, n);
        let out = mpc.step_from_pose(&pose, &reference).unwrap();
        assert!(out.status.is_solved());
        assert_within_bounds(&out.command, &settings);
        pose = propagate(&pose, &out.command, TS);
        if step >= 100 {
            let e = pose.error_to(&circle((step + 1) as f64 * TS, n)[0].pose);
            worst_late = worst_late.max(e.norm());
        }
    }
    assert!(worst_late < 1e-4, "worst error after 10 s: {worst_late}");
}

fn unconstrained(n: usize) -> MpcSettings {
    MpcSettings {
        horizon_steps: n,
        v_min: [-1e3; 3],
        v_max: [1e3; 3],
        state_bounds: None,
        ..MpcSettings::default()
    }
}

#[test]
fn first_input_matches_riccati_lqr_at_the_zero_point() {
    for n in [5, 20] {
        let s = unconstrained(n);
        let q = Matrix3::from_diagonal(&Vector3::from(s.q));
        let qn = Matrix3::from_diagonal(&Vector3::from(s.qn));
        let r = Matrix3::from_diagonal(&Vector3::from(s.qv));
        let a = Matrix3::identity();
        let b = Matrix3::identity() * s.ts_s;
        // Backward Riccati recursion; K_0 is the first gain.
        let mut p = qn;
        let mut k_gain = Matrix3::zeros();
        for _ in 0..n {
            let m = (r + b.transpose() * p * b).try_inverse().unwrap();
            k_gain = m * b.transpose() * p * a;
            p = q + a.transpose() * p * (a - b * k_gain);
        }
        let x0 = Vector3::new(0.15, -0.125, 0.49);
        let lqr = -k_gain * x0;
        // Both paths: the equality-constrained solve (no bound can be active here) and
        // Clarabel alone.
        for equality_first in [true, false] {
            let mut mpc = Mpc::new(MpcSettings {
                equality_first,
                ..s.clone()
            })
            .unwrap();
            let out = mpc.step(&x0, &hold(Pose2::default(), n)).unwrap();
            assert_eq!(out.status, MpcStatus::Solved);
            assert_eq!(mpc.stats().equality_solves, u64::from(equality_first));
            let diff = (out.command - lqr).norm();
            assert!(
                diff < 1e-6,
                "N = {n}, equality_first {equality_first}: MPC {:?} LQR {lqr:?} diff {diff}",
                out.command
            );
        }
    }
}

/// The paper's Euler map, written out independently of the library.
fn euler_map(x: &Vector3<f64>, u: &Vector3<f64>, vd: &Vector3<f64>, ts: f64) -> Vector3<f64> {
    let (s, c) = x.z.sin_cos();
    let rt_vd = Vector3::new(c * vd.x + s * vd.y, -s * vd.x + c * vd.y, vd.z);
    let omega_cross = Vector3::new(-u.z * x.y, u.z * x.x, 0.0);
    x + ts * (u - rt_vd - omega_cross)
}

/// Solves the equality-constrained QP over the affine model linearised (by central
/// differences) at the given trajectory, by a dense KKT system; returns `v_0`.
fn dense_kkt_first_input(
    s: &MpcSettings,
    x0: &Vector3<f64>,
    xbar: &[Vector3<f64>],
    ubar: &[Vector3<f64>],
    reference: &[RefPoint],
) -> Vector3<f64> {
    let n = s.horizon_steps;
    let nx = 3 * (n + 1);
    let nz = nx + 3 * n;
    let ne = 3 + 3 * n;
    let mut h = DMatrix::<f64>::zeros(nz, nz);
    for k in 0..=n {
        let w = if k < n { s.q } else { s.qn };
        for i in 0..3 {
            h[(3 * k + i, 3 * k + i)] = 2.0 * w[i];
        }
    }
    for k in 0..n {
        for i in 0..3 {
            h[(nx + 3 * k + i, nx + 3 * k + i)] = 2.0 * s.qv[i];
        }
    }
    let mut c = DMatrix::<f64>::zeros(ne, nz);
    let mut d = DVector::<f64>::zeros(ne);
    for i in 0..3 {
        c[(i, i)] = 1.0;
        d[i] = x0[i];
    }
    let hstep = 1e-5;
    for k in 0..n {
        let vd = reference[k].twist.as_vector();
        let f0 = euler_map(&xbar[k], &ubar[k], &vd, s.ts_s);
        let mut affine = f0;
        for j in 0..3 {
            let mut e = Vector3::zeros();
            e[j] = hstep;
            let da = (euler_map(&(xbar[k] + e), &ubar[k], &vd, s.ts_s)
                - euler_map(&(xbar[k] - e), &ubar[k], &vd, s.ts_s))
                / (2.0 * hstep);
            let db = (euler_map(&xbar[k], &(ubar[k] + e), &vd, s.ts_s)
                - euler_map(&xbar[k], &(ubar[k] - e), &vd, s.ts_s))
                / (2.0 * hstep);
            affine -= da * xbar[k][j] + db * ubar[k][j];
            for i in 0..3 {
                c[(3 + 3 * k + i, 3 * k + j)] = da[i];
                c[(3 + 3 * k + i, nx + 3 * k + j)] = db[i];
            }
        }
        for i in 0..3 {
            c[(3 + 3 * k + i, 3 * (k + 1) + i)] = -1.0;
            d[3 + 3 * k + i] = -affine[i];
        }
    }
    let mut kkt = DMatrix::<f64>::zeros(nz + ne, nz + ne);
    kkt.view_mut((0, 0), (nz, nz)).copy_from(&h);
    kkt.view_mut((nz, 0), (ne, nz)).copy_from(&c);
    kkt.view_mut((0, nz), (nz, ne)).copy_from(&c.transpose());
    let mut rhs = DVector::<f64>::zeros(nz + ne);
    rhs.rows_mut(nz, ne).copy_from(&d);
    let sol = kkt.lu().solve(&rhs).unwrap();
    Vector3::new(sol[nx], sol[nx + 1], sol[nx + 2])
}

#[test]
fn first_input_matches_dense_kkt_on_time_varying_linearisation() {
    // Gentler weights than the paper's (whose plans are nearly dead-beat, so zero after the
    // first stage): the plan, and so the linearisation trajectory, stays away from zero.
    let s = MpcSettings {
        q: [40.0, 40.0, 10.0],
        qn: [40.0, 40.0, 10.0],
        qv: [1.0, 1.0, 1.0],
        ..unconstrained(20)
    };
    let n = s.horizon_steps;
    for equality_first in [true, false] {
        let s = MpcSettings {
            equality_first,
            ..s.clone()
        };
        let mut mpc = Mpc::new(s.clone()).unwrap();
        let mut pose = pose_from_error(&Vector3::new(0.12, -0.1, 0.4), &circle(0.0, n)[0].pose);
        let mut checked_nonzero_point = false;
        for step in 0..6 {
            let reference = circle(step as f64 * TS, n);
            let x0 = pose.error_to(&reference[0].pose);
            let out = mpc.step(&x0, &reference).unwrap();
            assert_eq!(out.status, MpcStatus::Solved);
            let (xbar, ubar) = mpc.linearisation_point();
            checked_nonzero_point |= step > 0 && xbar[1].norm() > 1e-2;
            let truth = dense_kkt_first_input(&s, &x0, xbar, ubar, &reference);
            let diff = (out.command - truth).norm();
            assert!(
                diff < 1e-6,
                "step {step}, equality_first {equality_first}: diff {diff}"
            );
            // Move the vehicle somewhat off the plan so the next linearisation matters.
            pose = propagate(&pose, &(0.7 * out.command), TS);
        }
        assert!(checked_nonzero_point);
        let expected = if equality_first { 6 } else { 0 };
        assert_eq!(mpc.stats().equality_solves, expected);
    }
}

#[test]
fn updated_solver_equals_rebuilt_solver() {
    let base = MpcSettings::default();
    let n = base.horizon_steps;
    let mut updated = Mpc::new(base.clone()).unwrap();
    let mut rebuilt = Mpc::new(MpcSettings {
        update_mode: UpdateMode::Rebuild,
        ..base
    })
    .unwrap();
    let mut pose = pose_from_error(&Vector3::new(0.6, -0.4, 0.8), &circle(0.0, n)[0].pose);
    let mut worst: f64 = 0.0;
    for step in 0..12 {
        // Changing references: the circle moves on, and a jump half-way.
        let t0 = if step < 6 {
            step as f64 * TS
        } else {
            20.0 + step as f64 * TS
        };
        let reference = circle(t0, n);
        let x0 = pose.error_to(&reference[0].pose);
        let a = updated.step(&x0, &reference).unwrap();
        let b = rebuilt.step(&x0, &reference).unwrap();
        assert_eq!(a.status, MpcStatus::Solved);
        assert_eq!(b.status, MpcStatus::Solved);
        for (pa, pb) in a.planned.v.iter().zip(&b.planned.v) {
            worst = worst.max((pa - pb).norm());
        }
        for (pa, pb) in a.planned.eta_e.iter().zip(&b.planned.eta_e) {
            worst = worst.max((pa - pb).norm());
        }
        pose = propagate(&pose, &a.command, TS);
    }
    assert!(worst < 1e-7, "largest plan difference {worst}");
}

/// `v` clamped component-wise into the input box of `s`.
fn clamp_into(v: &Vector3<f64>, s: &MpcSettings) -> Vector3<f64> {
    Vector3::from_fn(|i, _| v[i].clamp(s.v_min[i], s.v_max[i]))
}

#[test]
fn fallback_uses_previous_plan_then_stops_and_counts() {
    let s = MpcSettings::default();
    let n = s.horizon_steps;
    let reference = hold(Pose2::default(), n);
    let mut mpc = Mpc::new(s.clone()).unwrap();
    // A large offset keeps the plan non-trivial over the whole horizon.
    let x0 = Vector3::new(3.0, -2.0, 1.0);
    let good = mpc.step(&x0, &reference).unwrap();
    assert_eq!(good.status, MpcStatus::Solved);
    mpc.set_max_iter(1).unwrap();
    for age in 1..n {
        let out = mpc.step(&x0, &reference).unwrap();
        assert_eq!(
            out.status,
            MpcStatus::PreviousPlan {
                reason: FallbackReason::MaxIterations,
                age_steps: age
            }
        );
        assert_eq!(out.iterations, 1);
        // The plan is the QP solution, inside the box only up to the solver's feasibility
        // tolerance; the command is always clamped into the box.
        let planned = good.planned.v[age];
        assert_eq!(out.command, clamp_into(&planned, &s));
        assert!((planned - out.command).norm() < 1e-7, "{planned:?}");
        assert_eq!(out.planned.v.len(), n - age);
    }
    for _ in 0..2 {
        let out = mpc.step(&x0, &reference).unwrap();
        assert_eq!(
            out.status,
            MpcStatus::Stop {
                reason: FallbackReason::MaxIterations
            }
        );
        assert_eq!(out.command, Vector3::zeros());
        assert!(out.planned.v.is_empty());
    }
    mpc.set_max_iter(50).unwrap();
    assert!(mpc.step(&x0, &reference).unwrap().status.is_solved());
    let stats = *mpc.stats();
    assert_eq!(stats.solves, n as u64 + 3);
    assert_eq!(stats.solved, 2);
    assert_eq!(stats.fallbacks, n as u64 + 1);
    assert_eq!(stats.stops, 2);

    // A caller whose own budget ran out takes the plan's next input without solving.
    let fresh = mpc.step(&x0, &reference).unwrap();
    let out = mpc.fallback(FallbackReason::BudgetExceeded);
    let planned = fresh.planned.v[1];
    assert_eq!(out.command, clamp_into(&planned, &s));
    assert!((planned - out.command).norm() < 1e-7, "{planned:?}");
    assert_eq!(mpc.stats().solves, n as u64 + 4);
    assert_eq!(mpc.stats().fallbacks, n as u64 + 2);
}

#[test]
fn stop_mode_and_failed_qp_dump() {
    let dir = tempfile::tempdir().unwrap();
    let s = MpcSettings {
        horizon_steps: 8,
        fallback: FallbackMode::Stop,
        dump_failed_qp_dir: Some(dir.path().to_path_buf()),
        ..MpcSettings::default()
    };
    let reference = hold(Pose2::default(), 8);
    let x0 = Vector3::new(0.15, 0.125, 0.49);
    let mut mpc = Mpc::new(s).unwrap();
    assert!(mpc.step(&x0, &reference).unwrap().status.is_solved());
    mpc.set_max_iter(1).unwrap();
    let out = mpc.step(&x0, &reference).unwrap();
    assert!(
        matches!(out.status, MpcStatus::Stop { .. }),
        "{:?}",
        out.status
    );
    assert_eq!(out.command, Vector3::zeros());
    assert_eq!(mpc.stats().dumps, 1);
    // The dump is a fixture: loaded back and solved with a normal budget, it converges to
    // the same first input as a healthy controller.
    let path = std::fs::read_dir(dir.path())
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let mut file = std::fs::File::open(&path).unwrap();
    let settings = DefaultSettings {
        verbose: false,
        presolve_enable: false,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::<f64>::load_from_file(&mut file, Some(settings)).unwrap();
    solver.solve();
    assert_eq!(solver.solution.status, SolverStatus::Solved);
    let mut healthy = Mpc::new(MpcSettings {
        horizon_steps: 8,
        ..MpcSettings::default()
    })
    .unwrap();
    healthy.step(&x0, &reference).unwrap();
    let expect = healthy.step(&x0, &reference).unwrap().command;
    let u0 = 3 * 9;
    let got = Vector3::new(
        solver.solution.x[u0],
        solver.solution.x[u0 + 1],
        solver.solution.x[u0 + 2],
    );
    assert!((got - expect).norm() < 1e-6, "{got:?} vs {expect:?}");
}

#[test]
fn soft_state_bound_holds_exactly_when_feasible() {
    for grouping in [SlackGrouping::PerStage, SlackGrouping::PerComponent] {
        // No cost on x_e: without a bound the error would drift at -v_d (0.03 m per step).
        let n = 20;
        let mut s = MpcSettings {
            horizon_steps: n,
            q: [0.0, 4000.0, 1000.0],
            qn: [0.0, 4000.0, 1000.0],
            ..MpcSettings::default()
        };
        let reference: Vec<RefPoint> = (0..=n)
            .map(|k| {
                RefPoint::new(
                    Pose2::new(0.03 * k as f64, 0.0, 0.0),
                    Twist2::new(0.3, 0.0, 0.0),
                )
            })
            .collect();
        let mut free = Mpc::new(MpcSettings {
            state_bounds: None,
            ..s.clone()
        })
        .unwrap();
        let drift = free.step(&Vector3::zeros(), &reference).unwrap();
        assert!(
            drift.planned.eta_e[n].x < -0.5,
            "{:?}",
            drift.planned.eta_e[n]
        );

        let bounds = s.state_bounds.as_mut().unwrap();
        bounds.eta_e_min[0] = -0.05;
        bounds.slack_grouping = grouping;
        let mut bounded = Mpc::new(s).unwrap();
        let out = bounded.step(&Vector3::zeros(), &reference).unwrap();
        assert_eq!(out.status, MpcStatus::Solved);
        let lowest = out
            .planned
            .eta_e
            .iter()
            .map(|e| e.x)
            .fold(f64::INFINITY, f64::min);
        assert!(
            lowest >= -0.05 - 1e-6,
            "{grouping:?}: bound violated: {lowest}"
        );
        assert!(
            lowest < -0.05 + 1e-4,
            "{grouping:?}: bound not active: {lowest}"
        );
    }
}

#[test]
fn soft_state_bound_recovers_from_a_start_outside_the_box_as_fast_as_allowed() {
    // x_e starts 0.45 m beyond its bound of 0.05 m and carries no cost of its own: only the
    // exact (L1) penalty pulls it back, so the plan drives at the full 0.8 m/s until it is
    // inside: x_e[k] = 0.5 - 0.08 k for k <= 5, and x_e[6] reaches the box. Inside the box
    // only the input cost is left, so where x_e settles there is determined only to the
    // solver's gap tolerance: check that it stays in the box. Without the bound the error
    // would not move at all.
    for grouping in [SlackGrouping::PerStage, SlackGrouping::PerComponent] {
        let n = 10;
        let mut s = MpcSettings {
            horizon_steps: n,
            q: [0.0, 4000.0, 1000.0],
            qn: [0.0, 4000.0, 1000.0],
            ..MpcSettings::default()
        };
        let bounds = s.state_bounds.as_mut().unwrap();
        bounds.eta_e_max[0] = 0.05;
        bounds.slack_grouping = grouping;
        let mut mpc = Mpc::new(s).unwrap();
        let out = mpc
            .step(&Vector3::new(0.5, 0.0, 0.0), &hold(Pose2::default(), n))
            .unwrap();
        assert_eq!(out.status, MpcStatus::Solved, "{grouping:?}");
        for (k, e) in out.planned.eta_e.iter().enumerate() {
            if k <= 5 {
                let expect = 0.5 - 0.08 * k as f64;
                assert!(
                    (e.x - expect).abs() < 1e-6,
                    "{grouping:?}: x_e[{k}] = {} instead of {expect}",
                    e.x
                );
            } else {
                assert!(e.x <= 0.05 + 1e-6, "{grouping:?}: x_e[{k}] = {}", e.x);
            }
        }
        for v in &out.planned.v[..5] {
            assert!((v.x + 0.8).abs() < 1e-6, "{grouping:?}: {v:?}");
        }
    }
}

#[test]
fn settings_errors_name_the_field_at_build() {
    let bad = MpcSettings {
        ts_s: 0.0,
        ..MpcSettings::default()
    };
    match Mpc::new(bad) {
        Err(quadboat::control::mpc::MpcError::InvalidSettings(e)) => assert_eq!(e.field, "ts_s"),
        Err(other) => panic!("unexpected error {other}"),
        Ok(_) => panic!("accepted ts_s = 0"),
    }
    let yaml = "horizon_steps: 10\nv_max: [0.8, -0.8, 1.0]\n";
    let err = quadboat::config::parse_yaml::<MpcSettings>(yaml, std::path::Path::new("mpc.yml"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("mpc.yml:2:1") && err.contains("v_max[1]"),
        "{err}"
    );
}

#[test]
fn solver_options_and_slack_groupings_give_the_bound_free_optimum() {
    // On the circle the +-5 m, +-pi boxes never bind, so by exactness of the L1 penalty every
    // soft-bounded variant has the optimum of the QP without state bounds. The reference
    // solves that QP with Clarabel's own defaults: step fraction 0.99, equilibration and
    // iterative refinement on.
    let base = MpcSettings::default();
    let n = base.horizon_steps;
    let reference_settings = MpcSettings {
        state_bounds: None,
        max_step_fraction: 0.99,
        iterative_refinement: true,
        equilibrate_enable: true,
        ..base.clone()
    };
    let mut per_component = base.clone();
    per_component.state_bounds.as_mut().unwrap().slack_grouping = SlackGrouping::PerComponent;
    let variants = [
        base.clone(),
        per_component,
        MpcSettings {
            iterative_refinement: true,
            ..base.clone()
        },
        MpcSettings {
            max_step_fraction: 0.99,
            ..base.clone()
        },
        MpcSettings {
            equilibrate_enable: true,
            ..base.clone()
        },
    ];
    for (which, settings) in variants.into_iter().enumerate() {
        let mut truth = Mpc::new(reference_settings.clone()).unwrap();
        let mut mpc = Mpc::new(settings).unwrap();
        let mut pose = pose_from_error(&Vector3::new(0.15, 0.125, 0.49), &circle(0.0, n)[0].pose);
        let mut worst: f64 = 0.0;
        for step in 0..40 {
            let reference = circle(step as f64 * TS, n);
            let x0 = pose.error_to(&reference[0].pose);
            let a = mpc.step(&x0, &reference).unwrap();
            let b = truth.step(&x0, &reference).unwrap();
            assert_eq!(a.status, MpcStatus::Solved, "variant {which}");
            for (pa, pb) in a.planned.v.iter().zip(&b.planned.v) {
                worst = worst.max((pa - pb).norm());
            }
            for (pa, pb) in a.planned.eta_e.iter().zip(&b.planned.eta_e) {
                worst = worst.max((pa - pb).norm());
            }
            pose = propagate(&pose, &a.command, TS);
        }
        eprintln!("variant {which}: largest plan difference {worst:.2e}");
        assert!(
            worst < 1e-7,
            "variant {which}: largest plan difference {worst}"
        );
    }
}

/// SplitMix64: a seeded source of uniform numbers for the random problems below.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn vector(&mut self, half_width: [f64; 3]) -> Vector3<f64> {
        Vector3::from_fn(|i, _| self.uniform(-half_width[i], half_width[i]))
    }
}

/// How far a plan stays inside the QP's bounds: the smallest distance of an input to its box
/// and of a state `eta_e[1..=N]` to its soft box (negative when outside).
fn bound_margin(s: &MpcSettings, eta_e: &[Vector3<f64>], v: &[Vector3<f64>]) -> f64 {
    let box_margin = |x: &Vector3<f64>, lo: &[f64; 3], hi: &[f64; 3]| {
        (0..3)
            .map(|i| (x[i] - lo[i]).min(hi[i] - x[i]))
            .fold(f64::INFINITY, f64::min)
    };
    let inputs = v
        .iter()
        .map(|vk| box_margin(vk, &s.v_min, &s.v_max))
        .fold(f64::INFINITY, f64::min);
    let states = s.state_bounds.as_ref().map_or(f64::INFINITY, |b| {
        eta_e[1..]
            .iter()
            .map(|x| box_margin(x, &b.eta_e_min, &b.eta_e_max))
            .fold(f64::INFINITY, f64::min)
    });
    inputs.min(states)
}

#[test]
fn equality_first_equals_clarabel_on_random_problems() {
    // Random horizons, weights, bounds, references and start errors, each solved cold and
    // then once more from the shifted plan (a non-zero linearisation point), by the MPC with
    // the equality-constrained first solve and by Clarabel alone. Clarabel's plan is the
    // truth; where it stays clear of every bound the first solve must have answered alone,
    // where a bound is active Clarabel must have run.
    let mut rng = SplitMix(0x5eed_4d50_c0de);
    let (mut inactive, mut active) = (0, 0);
    let mut worst: f64 = 0.0;
    for case in 0..60 {
        let n = [3, 10, 20][case % 3];
        let q = rng.uniform(10.0, 4000.0);
        let qv = q * rng.uniform(1e-3, 1.0);
        let mut s = MpcSettings {
            horizon_steps: n,
            q: [q, q, q / 4.0],
            qn: [q, q, q / 4.0],
            qv: [qv, qv, qv / 4.0],
            v_min: [-0.8, -0.5, -1.0],
            v_max: [0.6, 0.5, 1.0],
            ..MpcSettings::default()
        };
        if case % 4 == 1 {
            s.state_bounds = None;
        } else if let Some(b) = s.state_bounds.as_mut() {
            b.eta_e_min = [-0.3, -0.2, -0.5];
            b.eta_e_max = [0.3, 0.2, 0.5];
            if case % 4 == 2 {
                b.slack_grouping = SlackGrouping::PerComponent;
            }
        }
        // Half the cases start near the reference (bounds usually inactive), half far.
        let scale = if case % 2 == 0 { 0.05 } else { 0.6 };
        let x0 = rng.vector([scale, scale, 3.0 * scale]);
        let reference: Vec<RefPoint> = (0..=n)
            .map(|k| {
                let t = rng.vector([0.2, 0.05, 0.3]);
                let pose = Pose2::new(0.1 * k as f64, 0.0, 0.02 * k as f64);
                RefPoint::new(pose, Twist2::new(t.x, t.y, t.z))
            })
            .collect();
        let mut fast = Mpc::new(s.clone()).unwrap();
        let mut truth = Mpc::new(MpcSettings {
            equality_first: false,
            ..s.clone()
        })
        .unwrap();
        for round in 0..2 {
            let before = fast.stats().equality_solves;
            let a = fast.step(&x0, &reference).unwrap();
            let b = truth.step(&x0, &reference).unwrap();
            assert!(a.status.is_solved() && b.status.is_solved(), "case {case}");
            let took_equality = fast.stats().equality_solves > before;
            assert_eq!(took_equality, a.iterations == 0, "case {case}");
            let margin = bound_margin(&s, &b.planned.eta_e, &b.planned.v);
            if margin > 1e-4 {
                assert!(took_equality, "case {case} round {round}: margin {margin}");
                inactive += 1;
            } else if margin < 1e-6 {
                assert!(!took_equality, "case {case} round {round}: margin {margin}");
                active += 1;
            }
            for (pa, pb) in a.planned.v.iter().zip(&b.planned.v) {
                worst = worst.max((pa - pb).norm());
            }
            for (pa, pb) in a.planned.eta_e.iter().zip(&b.planned.eta_e) {
                worst = worst.max((pa - pb).norm());
            }
            // The second round linearises each MPC along its own first plan: the two
            // points differ only by the first round's solver error.
            assert_eq!(a.planned.v.len(), n);
        }
    }
    assert!(
        inactive >= 20 && active >= 20,
        "{inactive} inactive, {active} active"
    );
    assert!(worst < 1e-7, "largest plan difference {worst}");
}
