//! Integration tests of the allocation module: each allocator against independent truth
//! (the printed formula, brute-force enumeration and grid searches, closed forms).

use nalgebra::{DMatrix, Matrix3x4, Matrix4, Vector2, Vector3, Vector4};
use proptest::prelude::*;
use quadboat::control::allocation::{
    duty_from_thrust, paper_mapping_matrix, thrust_from_duty, Allocation, Allocator,
    AllocatorSettings, ModeEnvelopes, QpAllocator, QpSettings, SolveStatus, ThrustEnvelope,
    ThrusterLayout,
};
use quadboat::model::{LegJoints, Posture, PropulsionGeometry, ThrusterParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn geometry() -> PropulsionGeometry {
    PropulsionGeometry::default()
}

fn fully_layout() -> ThrusterLayout {
    ThrusterLayout::paper(&geometry(), &Posture::fully_actuated())
}

fn under_layout() -> ThrusterLayout {
    ThrusterLayout::paper(&geometry(), &Posture::underactuated(&geometry().zeta_rad))
}

fn limits(forward_n: f64, reverse_n: f64) -> ThrusterParams {
    ThrusterParams {
        max_forward_n: forward_n,
        max_reverse_n: reverse_n,
        ..ThrusterParams::default()
    }
}

fn allocator(layout: &ThrusterLayout, lim: &ThrusterParams) -> Allocator {
    Allocator::new(layout, lim, &AllocatorSettings::default()).unwrap()
}

fn random_layout(rng: &mut ChaCha8Rng) -> ThrusterLayout {
    let mut pos = [Vector2::zeros(); 4];
    let mut dir = [0.0; 4];
    for j in 0..4 {
        pos[j] = Vector2::new(rng.gen_range(-0.8..0.8), rng.gen_range(-0.8..0.8));
        dir[j] = rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI);
    }
    ThrusterLayout::from_hulls(pos, dir).unwrap()
}

/// A demand that is feasible by construction: the wrench of thrusts inside the box.
fn feasible_wrench(rng: &mut ChaCha8Rng, e: &Matrix3x4<f64>, lim: &ThrusterParams) -> Vector3<f64> {
    let u = Vector4::from_fn(|_, _| rng.gen_range(-lim.max_reverse_n..lim.max_forward_n));
    e * u
}

fn in_limits(a: &Allocation, lim: &ThrusterParams) -> bool {
    a.thrust_n
        .iter()
        .all(|&f| f <= lim.max_forward_n + 1e-7 && f >= -lim.max_reverse_n - 1e-7)
}

/// Largest limit-normalised thrust, recomputed here.
fn peak(u: &Vector4<f64>, lim: &ThrusterParams) -> f64 {
    u.iter()
        .map(|&f| {
            if f >= 0.0 {
                f / lim.max_forward_n
            } else {
                -f / lim.max_reverse_n
            }
        })
        .fold(0.0, f64::max)
}

#[test]
fn cross_product_rows_match_an_independent_3d_cross_product() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..20 {
        let layout = random_layout(&mut rng);
        let e = layout.mapping_matrix();
        for j in 0..4 {
            let r = Vector3::new(
                layout.position_body_m[j].x,
                layout.position_body_m[j].y,
                0.0,
            );
            let th = layout.direction_rad[j];
            let d = Vector3::new(th.cos(), th.sin(), 0.0);
            assert!((e[(2, j)] - r.cross(&d).z).abs() < 1e-12);
            assert!((e[(0, j)] - d.x).abs() < 1e-15 && (e[(1, j)] - d.y).abs() < 1e-15);
        }
    }
}

#[test]
fn from_hulls_reproduces_the_paper_layout() {
    let p = fully_layout();
    let h = ThrusterLayout::from_hulls(p.position_body_m, p.direction_rad).unwrap();
    let printed = paper_mapping_matrix(&geometry(), &Posture::fully_actuated());
    assert!((h.mapping_matrix() - printed).abs().max() < 1e-12);
}

#[test]
fn every_exact_method_meets_a_feasible_demand() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let lim = limits(10.0, 6.0);
    let qp_settings = QpSettings {
        effort_weight: 0.0,
        ..QpSettings::default()
    };
    let mut layouts = vec![fully_layout()];
    for _ in 0..5 {
        layouts.push(random_layout(&mut rng));
    }
    for layout in &layouts {
        let a = allocator(layout, &lim);
        assert_eq!(a.rank(), 3);
        let mut qp = QpAllocator::new(layout, &lim, &qp_settings).unwrap();
        for _ in 0..40 {
            let f = feasible_wrench(&mut rng, &layout.mapping_matrix(), &lim);
            let pinv = a.pseudo_inverse(&f).unwrap();
            assert!(
                pinv.unmet.norm() < 1e-9 * (1.0 + f.norm()),
                "{}",
                pinv.unmet
            );
            let mp = a.min_peak(&f).unwrap();
            assert!(!mp.saturated, "feasible demand flagged saturated: {f}");
            assert!(mp.unmet.norm() < 1e-9 * (1.0 + f.norm()));
            assert!(in_limits(&mp, &lim));
            let sp = a.scaled_pseudo_inverse(&f).unwrap();
            if !sp.saturated {
                assert!(sp.unmet.norm() < 1e-9 * (1.0 + f.norm()));
            }
            let q = qp.allocate(&f).unwrap();
            assert_eq!(q.status, SolveStatus::Solved);
            assert!(
                q.unmet.norm() < 1e-5 * (1.0 + f.norm()),
                "qp unmet {}",
                q.unmet
            );
            assert!(in_limits(&q, &lim));
        }
    }
}

#[test]
fn saturating_methods_respect_asymmetric_limits_and_keep_the_direction() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let lim = limits(10.0, 4.0);
    let settings = QpSettings::default();
    for layout in [fully_layout(), under_layout(), random_layout(&mut rng)] {
        let a = allocator(&layout, &lim);
        let mut qp = QpAllocator::new(&layout, &lim, &settings).unwrap();
        for _ in 0..50 {
            let f = Vector3::new(
                rng.gen_range(-200.0..200.0),
                rng.gen_range(-200.0..200.0),
                rng.gen_range(-100.0..100.0),
            );
            for alloc in [
                a.scaled_pseudo_inverse(&f).unwrap(),
                a.min_peak(&f).unwrap(),
            ] {
                assert!(in_limits(&alloc, &lim), "{:?}", alloc.thrust_n);
                assert!(alloc.peak_ratio <= 1.0 + 1e-12);
                // Direction kept: the achieved wrench is a non-negative multiple of the
                // achievable (least-squares) part of the demand.
                let best = a.pseudo_inverse(&f).unwrap().achieved;
                let cross = alloc.achieved.cross(&best).norm();
                assert!(cross < 1e-9 * (1.0 + best.norm_squared()), "{cross}");
                assert!(alloc.achieved.dot(&best) >= -1e-9);
            }
            let q = qp.allocate(&f).unwrap();
            assert!(in_limits(&q, &lim), "{:?}", q.thrust_n);
        }
    }
}

#[test]
fn pseudo_inverse_matches_the_printed_formula() {
    let lim = ThrusterParams::default();
    let a = allocator(&fully_layout(), &lim);
    let e = paper_mapping_matrix(&geometry(), &Posture::fully_actuated());
    let f = Vector3::new(3.0, -2.0, 1.5);
    let printed = e.transpose() * (e * e.transpose()).try_inverse().unwrap() * f;
    let u = Vector4::from(a.pseudo_inverse(&f).unwrap().thrust_n);
    assert!((u - printed).norm() < 1e-12);
}

/// Exact minimum-peak value by an independent route: a fine grid over the null-space line.
fn grid_min_peak(e: &Matrix3x4<f64>, f: &Vector3<f64>, lim: &ThrusterParams) -> f64 {
    let u0 = e.transpose() * (e * e.transpose()).try_inverse().unwrap() * f;
    // Null vector from the 4x4 SVD with a zero row, computed here independently.
    let mut m = Matrix4::zeros();
    m.fixed_view_mut::<3, 4>(0, 0).copy_from(e);
    let svd = m.svd(false, true);
    let v_t = svd.v_t.unwrap();
    let i = svd.singular_values.imin();
    let n: Vector4<f64> = v_t.row(i).transpose();
    let mut best = f64::INFINITY;
    let steps = 400_000;
    let span = 200.0;
    for k in 0..=steps {
        let t = -span + 2.0 * span * k as f64 / steps as f64;
        best = best.min(peak(&(u0 + t * n), lim));
    }
    best
}

#[test]
fn min_peak_is_the_exact_minimum_over_the_null_line() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let lim = limits(10.0, 7.0);
    for layout in [
        fully_layout(),
        random_layout(&mut rng),
        random_layout(&mut rng),
    ] {
        let a = allocator(&layout, &lim);
        let e = layout.mapping_matrix();
        for _ in 0..5 {
            let f = Vector3::new(
                rng.gen_range(-60.0..60.0),
                rng.gen_range(-60.0..60.0),
                rng.gen_range(-30.0..30.0),
            );
            let mp = a.min_peak(&f).unwrap();
            let exact_peak = mp.peak_ratio / mp.scale;
            let grid = grid_min_peak(&e, &f, &lim);
            // The grid can only be worse, and by at most its step times the slope.
            assert!(
                grid >= exact_peak - 1e-9,
                "grid {grid} < exact {exact_peak}"
            );
            assert!(
                grid - exact_peak < 2e-3,
                "grid {grid} vs exact {exact_peak}"
            );
        }
    }
}

#[test]
fn min_peak_reaches_one_and_a_half_times_the_scaled_pseudo_inverse() {
    let lim = ThrusterParams::default();
    let a = allocator(&fully_layout(), &lim);
    // Surge, sway and yaw with equal pseudo-inverse shares a = b = m (see the derivation in
    // the report): F_x c / 2 = F_y c / 2 = N / (4 L), c = sqrt(2)/2, L = 0.637 m.
    let c = 2f64.sqrt() / 2.0;
    let share = 10.0;
    let f = Vector3::new(2.0 * share / c, 2.0 * share / c, 4.0 * 0.637 * share);
    let sp = a.scaled_pseudo_inverse(&f).unwrap();
    let mp = a.min_peak(&f).unwrap();
    let ratio = mp.achieved.norm() / sp.achieved.norm();
    assert!((ratio - 1.5).abs() < 1e-9, "ratio {ratio}");
    // Pure surge gains nothing: the pseudo-inverse pattern is already flat.
    let f = Vector3::new(100.0, 0.0, 0.0);
    let ratio = a.min_peak(&f).unwrap().scale / a.scaled_pseudo_inverse(&f).unwrap().scale;
    assert!((ratio - 1.0).abs() < 1e-9);
}

#[test]
fn min_peak_gain_over_a_sweep_of_directions_stays_within_one_to_one_and_a_half() {
    let lim = ThrusterParams::default();
    let a = allocator(&fully_layout(), &lim);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut max_ratio: f64 = 0.0;
    for _ in 0..20_000 {
        let d = Vector3::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        );
        let f = 1000.0 * d;
        let ratio = a.min_peak(&f).unwrap().scale / a.scaled_pseudo_inverse(&f).unwrap().scale;
        assert!(ratio >= 1.0 - 1e-9, "min-peak delivered less: {ratio}");
        assert!(
            ratio <= 1.5 + 1e-9,
            "ratio above the analytic bound: {ratio}"
        );
        max_ratio = max_ratio.max(ratio);
    }
    assert!(max_ratio > 1.45, "max ratio {max_ratio}");
}

proptest! {
    // A fixed seed keeps runs reproducible; failures are recorded in a regression file next
    // to this one, to be committed.
    #![proptest_config(ProptestConfig {
        cases: 256,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20_240_601),
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::Direct(
                "tests/allocation.proptest-regressions",
            ),
        )),
        ..ProptestConfig::default()
    })]
    #[test]
    fn min_peak_never_delivers_less_than_the_scaled_pseudo_inverse(
        fx in -1.0f64..1.0, fy in -1.0f64..1.0, n in -1.0f64..1.0,
        magnitude in 1.0f64..500.0, fwd in 2.0f64..20.0, rev in 2.0f64..20.0,
    ) {
        prop_assume!(fx.abs() + fy.abs() + n.abs() > 1e-3);
        let lim = limits(fwd, rev);
        let a = allocator(&fully_layout(), &lim);
        let f = magnitude * Vector3::new(fx, fy, n);
        let sp = a.scaled_pseudo_inverse(&f).unwrap();
        let mp = a.min_peak(&f).unwrap();
        prop_assert!(mp.achieved.norm() >= sp.achieved.norm() * (1.0 - 1e-9));
        prop_assert!(mp.peak_ratio <= 1.0 + 1e-12);
    }
}

/// Independent QP solution: enumerate every active set (each thruster at its lower bound,
/// upper bound, or free), solve the reduced unconstrained problem, and keep the best feasible
/// candidate. Exact for a strictly convex objective.
fn brute_force_qp(
    e: &Matrix3x4<f64>,
    w: &Vector3<f64>,
    lambda: f64,
    f: &Vector3<f64>,
    lim: &ThrusterParams,
) -> Vector4<f64> {
    let wm = nalgebra::Matrix3::from_diagonal(w);
    let h = e.transpose() * wm * e + lambda * Matrix4::identity();
    let g = -(e.transpose() * wm * f);
    let cost = |u: &Vector4<f64>| (u.transpose() * h * u)[0] + 2.0 * g.dot(u);
    let mut best = (f64::INFINITY, Vector4::zeros());
    for code in 0..81 {
        let mut state = [0; 4];
        let mut c = code;
        for s in state.iter_mut() {
            *s = c % 3;
            c /= 3;
        }
        let mut u = Vector4::zeros();
        let free: Vec<usize> = (0..4).filter(|&j| state[j] == 2).collect();
        for j in 0..4 {
            u[j] = match state[j] {
                0 => -lim.max_reverse_n,
                1 => lim.max_forward_n,
                _ => 0.0,
            };
        }
        if !free.is_empty() {
            let hf = DMatrix::from_fn(free.len(), free.len(), |r, c| h[(free[r], free[c])]);
            let rhs = nalgebra::DVector::from_fn(free.len(), |r, _| {
                let j = free[r];
                -g[j]
                    - (0..4)
                        .filter(|k| state[*k] != 2)
                        .map(|k| h[(j, k)] * u[k])
                        .sum::<f64>()
            });
            let Some(x) = hf.lu().solve(&rhs) else {
                continue;
            };
            for (k, &j) in free.iter().enumerate() {
                u[j] = x[k];
            }
        }
        if u.iter()
            .all(|&v| v >= -lim.max_reverse_n - 1e-12 && v <= lim.max_forward_n + 1e-12)
        {
            let c = cost(&u);
            if c < best.0 {
                best = (c, u);
            }
        }
    }
    best.1
}

#[test]
fn qp_matches_brute_force_active_set_enumeration() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let lim = limits(10.0, 5.0);
    let settings = QpSettings {
        wrench_weights: [1.0, 2.0, 4.0],
        effort_weight: 0.01,
        ..QpSettings::default()
    };
    let w = Vector3::from(settings.wrench_weights);
    for layout in [fully_layout(), under_layout(), random_layout(&mut rng)] {
        let e = layout.mapping_matrix();
        let mut qp = QpAllocator::new(&layout, &lim, &settings).unwrap();
        for _ in 0..30 {
            let f = Vector3::new(
                rng.gen_range(-50.0..50.0),
                rng.gen_range(-50.0..50.0),
                rng.gen_range(-25.0..25.0),
            );
            let q = qp.allocate(&f).unwrap();
            assert_eq!(q.status, SolveStatus::Solved);
            let truth = brute_force_qp(&e, &w, settings.effort_weight, &f, &lim);
            let u = Vector4::from(q.thrust_n);
            assert!((u - truth).norm() < 1e-5, "qp {u} vs brute force {truth}");
        }
    }
}

#[test]
fn qp_updated_in_place_equals_a_rebuilt_one() {
    let lim = ThrusterParams::default();
    // A well-conditioned objective, so that the solution is pinned down to the solver
    // tolerance and two solvers with different equilibration agree closely.
    let settings = QpSettings {
        effort_weight: 0.01,
        ..QpSettings::default()
    };
    let mut qp = QpAllocator::new(&fully_layout(), &lim, &settings).unwrap();
    let turned = Posture {
        legs: [LegJoints::new(0.3, 0.0, 0.0, -0.2); 4],
    };
    let layout = ThrusterLayout::paper(&geometry(), &turned);
    qp.set_layout(&layout).unwrap();
    let mut fresh = QpAllocator::new(&layout, &lim, &settings).unwrap();
    for f in [
        Vector3::new(5.0, 3.0, 1.0),
        Vector3::new(-40.0, 10.0, 8.0),
        Vector3::new(0.0, 0.0, -30.0),
    ] {
        let a = qp.allocate(&f).unwrap();
        let b = fresh.allocate(&f).unwrap();
        let diff = (Vector4::from(a.thrust_n) - Vector4::from(b.thrust_n)).norm();
        assert!(diff < 1e-6, "{diff}");
    }
}

#[test]
fn underactuated_mode_reports_sway_as_unmet() {
    let lim = ThrusterParams::default();
    let layout = under_layout();
    let a = allocator(&layout, &lim);
    assert_eq!(a.rank(), 2);
    let f = Vector3::new(8.0, 5.0, 2.0);
    let mut qp = QpAllocator::new(&layout, &lim, &QpSettings::default()).unwrap();
    let q = qp.allocate(&f).unwrap();
    for alloc in [a.pseudo_inverse(&f).unwrap(), a.min_peak(&f).unwrap(), q] {
        assert!((alloc.unmet.y - 5.0).abs() < 1e-6, "{}", alloc.unmet);
        assert!(
            alloc.unmet.x.abs() < 1e-4 && alloc.unmet.z.abs() < 1e-4,
            "{}",
            alloc.unmet
        );
    }
    // The minimum-peak thrusts spread the load: F_x = 8 N over four forward thrusters with
    // a yaw of 2 N m over the arms 0.637 cos 45 = 0.450 m, so the peak is 2 + 2 / (4 * 0.450).
    let mp = a.min_peak(&f).unwrap();
    let expected = (2.0 + 2.0 / (4.0 * 0.637 * 2f64.sqrt() / 2.0)) / 10.0;
    assert!((mp.peak_ratio - expected).abs() < 1e-9, "{}", mp.peak_ratio);
}

/// Brute-force maximum of `E[row] u` with the other rows zero: a grid over the coefficients
/// of a basis of the equality subspace, keeping points inside the box.
fn grid_envelope(e: &Matrix3x4<f64>, row: usize, lim: &ThrusterParams, step: f64) -> f64 {
    let others: Vec<usize> = (0..3).filter(|&r| r != row).collect();
    let a = DMatrix::from_fn(2, 4, |r, c| e[(others[r], c)]);
    let mut padded = DMatrix::zeros(4, 4);
    padded.view_mut((0, 0), (2, 4)).copy_from(&a);
    let svd = padded.svd(false, true);
    let v_t = svd.v_t.unwrap();
    let smax = svd.singular_values.max();
    let basis: Vec<Vector4<f64>> = (0..4)
        .filter(|&i| svd.singular_values[i] <= 1e-9 * smax)
        .map(|i| Vector4::from_iterator(v_t.row(i).iter().copied()))
        .collect();
    let radius = 2.0 * lim.max_forward_n.max(lim.max_reverse_n);
    let n = (2.0 * radius / step) as i64;
    let mut best: f64 = 0.0;
    let mut visit = |u: Vector4<f64>| {
        if u.iter()
            .all(|&v| v <= lim.max_forward_n && v >= -lim.max_reverse_n)
        {
            let value: f64 = (0..4).map(|j| e[(row, j)] * u[j]).sum();
            best = best.max(value);
        }
    };
    let coord = |k: i64| -radius + k as f64 * step;
    match basis.len() {
        2 => {
            for i in 0..=n {
                for j in 0..=n {
                    visit(coord(i) * basis[0] + coord(j) * basis[1]);
                }
            }
        }
        3 => {
            for i in 0..=n {
                for j in 0..=n {
                    for k in 0..=n {
                        visit(coord(i) * basis[0] + coord(j) * basis[1] + coord(k) * basis[2]);
                    }
                }
            }
        }
        other => panic!("unexpected subspace dimension {other}"),
    }
    best
}

/// `max E[row] u` s.t. the other rows of `E u` are zero and the box, solved by Clarabel.
fn clarabel_envelope(e: &Matrix3x4<f64>, row: usize, lim: &ThrusterParams) -> f64 {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    };
    let others: Vec<usize> = (0..3).filter(|&r| r != row).collect();
    let mut dense = vec![[0.0; 4]; 10];
    for (k, &r) in others.iter().enumerate() {
        for j in 0..4 {
            dense[k][j] = e[(r, j)];
        }
    }
    for j in 0..4 {
        dense[2 + j][j] = 1.0;
        dense[6 + j][j] = -1.0;
    }
    let a = CscMatrix::from(&dense);
    let mut b = vec![0.0, 0.0];
    b.extend([lim.max_forward_n; 4]);
    b.extend([lim.max_reverse_n; 4]);
    let q: Vec<f64> = (0..4).map(|j| -e[(row, j)]).collect();
    let p = CscMatrix::zeros((4, 4));
    let cones = [
        SupportedConeT::ZeroConeT(2),
        SupportedConeT::NonnegativeConeT(8),
    ];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).unwrap();
    solver.solve();
    assert_eq!(solver.solution.status, SolverStatus::Solved);
    -solver.solution.obj_val
}

#[test]
fn envelope_matches_closed_forms_and_brute_force() {
    let lim = ThrusterParams::default();
    let modes = ModeEnvelopes::paper(&geometry(), &lim).unwrap();
    let c = 2f64.sqrt() / 2.0;
    let fa = modes.fully_actuated;
    assert!((fa.max_fx_n - 4.0 * 10.0 * c).abs() < 1e-9, "{fa:?}");
    assert!((fa.max_fy_n - 4.0 * 10.0 * c).abs() < 1e-9);
    assert!((fa.max_yaw_nm - 4.0 * 10.0 * 0.637).abs() < 1e-9);
    let ua = modes.underactuated;
    assert!((ua.max_fx_n - 40.0).abs() < 1e-9, "{ua:?}");
    assert!(ua.max_fy_n.abs() < 1e-9);
    assert!((ua.max_yaw_nm - 4.0 * 10.0 * 0.637 * c).abs() < 1e-9);

    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let asym = limits(10.0, 6.0);
    for layout in [fully_layout(), under_layout(), random_layout(&mut rng)] {
        let e = layout.mapping_matrix();
        let env = ThrustEnvelope::of_layout(&layout, &asym).unwrap();
        for (row, exact) in [env.max_fx_n, env.max_fy_n, env.max_yaw_nm]
            .into_iter()
            .enumerate()
        {
            let dims_3 = under_layout() == layout && row == 2;
            let step = if dims_3 { 0.4 } else { 0.05 };
            let grid = grid_envelope(&e, row, &asym, step);
            // Every grid point is feasible, so none may beat the exact maximum.
            assert!(
                grid <= exact + 1e-9,
                "row {row}: grid {grid} > exact {exact}"
            );
            // An interior-point LP (Clarabel) as the independent exact route.
            let lp = clarabel_envelope(&e, row, &asym);
            assert!(
                (lp - exact).abs() < 1e-6,
                "row {row}: LP {lp} vs exact {exact}"
            );
        }
        // A third route for rank-3 layouts: the minimum-peak scale along each axis.
        let a = allocator(&layout, &asym);
        if a.rank() == 3 {
            for (row, exact) in [env.max_fx_n, env.max_fy_n, env.max_yaw_nm]
                .into_iter()
                .enumerate()
            {
                let mut f = Vector3::zeros();
                f[row] = 1e4;
                let reach = a.min_peak(&f).unwrap().achieved[row];
                assert!(
                    (reach - exact).abs() < 1e-8 * exact.max(1.0),
                    "{reach} vs {exact}"
                );
            }
        }
    }
}

#[test]
fn pwm_end_points_neutral_and_dead_band() {
    let t = ThrusterParams::default();
    assert!((duty_from_thrust(&t, 10.0) - 8.8).abs() < 1e-12);
    assert!((duty_from_thrust(&t, -10.0) - 6.1).abs() < 1e-12);
    assert!((duty_from_thrust(&t, 0.0) - 7.45).abs() < 1e-12);
    assert!((duty_from_thrust(&t, 50.0) - 8.8).abs() < 1e-12, "clamped");
    assert!((duty_from_thrust(&t, -50.0) - 6.1).abs() < 1e-12, "clamped");
    assert!((duty_from_thrust(&t, f64::NAN) - 7.45).abs() < 1e-12);
    assert!((thrust_from_duty(&t, 8.8) - 10.0).abs() < 1e-12);
    assert!((thrust_from_duty(&t, 6.1) + 10.0).abs() < 1e-12);
    assert!((thrust_from_duty(&t, 9.5) - 10.0).abs() < 1e-12, "clamped");
    assert!((thrust_from_duty(&t, 5.0) + 10.0).abs() < 1e-12, "clamped");
    assert_eq!(thrust_from_duty(&t, 7.45), 0.0);
    // Inside the dead band (7.40 .. 7.50 %) nothing happens.
    for d in [7.401, 7.43, 7.47, 7.499] {
        assert_eq!(thrust_from_duty(&t, d), 0.0, "{d}");
    }
    // Linear curve (exponent 1): half thrust at half of the span beyond the dead band.
    let half_fwd = 7.5 + 0.5 * (8.8 - 7.5);
    assert!((thrust_from_duty(&t, half_fwd) - 5.0).abs() < 1e-12);
    assert!((duty_from_thrust(&t, 5.0) - half_fwd).abs() < 1e-12);
    // A tiny thrust lands just outside the dead band, not inside it.
    assert!(duty_from_thrust(&t, 1e-9) > 7.5 - 1e-9);
    assert!(duty_from_thrust(&t, -1e-9) < 7.4 + 1e-9);
}

#[test]
fn pwm_maps_are_monotonic_inverses_for_any_curve() {
    for exponent in [1.0, 1.7, 0.5] {
        let mut t = limits(10.0, 6.0);
        t.pwm.curve_exponent = exponent;
        let mut prev_duty = f64::NEG_INFINITY;
        for k in -600..=1000 {
            let f = k as f64 / 100.0;
            let d = duty_from_thrust(&t, f);
            assert!(d >= prev_duty, "duty not monotonic at {f}");
            prev_duty = d;
            let back = thrust_from_duty(&t, d);
            assert!(
                (back - f).abs() < 1e-9,
                "exponent {exponent}: {f} -> {d} -> {back}"
            );
        }
        let mut prev_thrust = f64::NEG_INFINITY;
        for k in 0..=2000 {
            let d = 5.5 + 4.0 * k as f64 / 2000.0;
            let f = thrust_from_duty(&t, d);
            assert!(f >= prev_thrust, "thrust not monotonic at {d}");
            prev_thrust = f;
            let outside_band = (d - 7.45).abs() > 0.05 + 1e-12 && (6.1..=8.8).contains(&d);
            if outside_band {
                assert!((duty_from_thrust(&t, f) - d).abs() < 1e-9, "{d}");
            }
        }
    }
}

#[test]
fn bad_settings_and_demands_are_errors_not_panics() {
    let lim = limits(-1.0, 5.0);
    assert!(Allocator::new(&fully_layout(), &lim, &AllocatorSettings::default()).is_err());
    assert!(QpAllocator::new(&fully_layout(), &lim, &QpSettings::default()).is_err());
    let mut qp = QpAllocator::new(
        &fully_layout(),
        &ThrusterParams::default(),
        &QpSettings::default(),
    )
    .unwrap();
    assert!(qp.allocate(&Vector3::new(f64::INFINITY, 0.0, 0.0)).is_err());
    let bad = QpSettings {
        effort_weight: -1.0,
        ..QpSettings::default()
    };
    let err = QpAllocator::new(&fully_layout(), &ThrusterParams::default(), &bad).unwrap_err();
    assert!(err.to_string().contains("effort_weight"), "{err}");
}
