//! Kinematics benchmarks (criterion): closed-form FK and IK per call, against the
//! link-by-link D-H product as a baseline in the same run.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use quadboat::control::kinematics::{fk_leg, fk_leg_dh_chain, ik_leg, lep_leg0};
use quadboat::model::{JointLimits, LegGeometry, LegJoints};

fn kinematics(c: &mut Criterion) {
    let geom = LegGeometry::default();
    let limits = JointLimits::default();
    let q = LegJoints::new(0.3, 0.4, -0.5, 0.2);
    let target = lep_leg0(&geom, &q);
    let mut group = c.benchmark_group("leg");
    group.bench_function("fk_closed_form", |b| {
        b.iter(|| fk_leg(black_box(&geom), black_box(&q)))
    });
    group.bench_function("lep_closed_form", |b| {
        b.iter(|| lep_leg0(black_box(&geom), black_box(&q)))
    });
    group.bench_function("fk_dh_chain_baseline", |b| {
        b.iter(|| fk_leg_dh_chain(black_box(&geom), black_box(&q)))
    });
    group.bench_function("ik_closed_form", |b| {
        b.iter(|| {
            ik_leg(
                black_box(&geom),
                black_box(&limits),
                black_box(&target),
                0.2,
                black_box(&q),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
