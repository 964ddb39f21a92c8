//! Allocation benchmarks (criterion): one call of each allocator on the fully-actuated
//! layout, with the plain pseudo-inverse as the baseline in the same group.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use quadboat::control::allocation::{
    Allocator, AllocatorSettings, QpAllocator, QpSettings, ThrustEnvelope, ThrusterLayout,
};
use quadboat::model::{Posture, PropulsionGeometry, ThrusterParams};

fn allocation(c: &mut Criterion) {
    let layout = ThrusterLayout::paper(&PropulsionGeometry::default(), &Posture::fully_actuated());
    let limits = ThrusterParams::default();
    let allocator = Allocator::new(&layout, &limits, &AllocatorSettings::default())
        .expect("default settings are valid");
    let mut qp = QpAllocator::new(&layout, &limits, &QpSettings::default())
        .expect("default settings are valid");
    // A saturating mixed demand, so that every method does its full work.
    let wrench = Vector3::new(30.0, 20.0, 15.0);
    let mut group = c.benchmark_group("allocation");
    group.bench_function("pseudo_inverse (baseline)", |b| {
        b.iter(|| allocator.pseudo_inverse(black_box(&wrench)))
    });
    group.bench_function("scaled_pseudo_inverse", |b| {
        b.iter(|| allocator.scaled_pseudo_inverse(black_box(&wrench)))
    });
    group.bench_function("min_peak", |b| {
        b.iter(|| allocator.min_peak(black_box(&wrench)))
    });
    group.bench_function("qp_clarabel", |b| {
        b.iter(|| qp.allocate(black_box(&wrench)))
    });
    group.bench_function("allocator_new (SVD)", |b| {
        b.iter(|| Allocator::new(black_box(&layout), &limits, &AllocatorSettings::default()))
    });
    group.bench_function("thrust_envelope", |b| {
        b.iter(|| ThrustEnvelope::of_layout(black_box(&layout), &limits))
    });
    group.finish();
}

criterion_group!(benches, allocation);
criterion_main!(benches);
