//! Replay throughput: the 90 frames (640x480 JPEG) of the shipped `outdoor-waves` dataset
//! through decoding, detection, pose, error and estimator, at decimate 1 and 2, with one
//! worker per core against a single worker (the baseline, same run). Target: >= 150 frames/s
//! at decimate 2 on 2 cores.
//!
//! Run: `cargo bench --bench replay -- --warm-up-time 1 --measurement-time 5`.

use criterion::{criterion_group, BenchmarkId, Criterion, Throughput};
use quadboat::dataset::replay::{replay, ReplaySettings};
use quadboat::dataset::{open, OpenOptions};
use std::hint::black_box;
use std::path::PathBuf;

fn dataset() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/datasets/outdoor-waves"
    ))
}

fn run(decimate: f32, threads: usize) -> usize {
    let d = open(&dataset(), &OpenOptions::default()).expect("the shipped dataset opens");
    let settings = ReplaySettings {
        decimate,
        threads,
        ..ReplaySettings::default()
    };
    let s = replay(d, &settings, |_, _| Ok(()), |_| {}).expect("replay runs");
    s.frames_read
}

fn bench(c: &mut Criterion) {
    let frames = run(2.0, 1);
    assert_eq!(frames, 90);
    let mut g = c.benchmark_group("replay_outdoor_waves_90_frames");
    g.sample_size(10);
    g.throughput(Throughput::Elements(frames as u64));
    for decimate in [1.0f32, 2.0] {
        for (label, threads) in [("all_cores", 0usize), ("one_worker_baseline", 1)] {
            g.bench_with_input(
                BenchmarkId::new(label, format!("decimate_{decimate}")),
                &(decimate, threads),
                |b, &(d, t)| b.iter(|| black_box(run(d, t))),
            );
        }
    }
    g.finish();
}

criterion_group!(benches, bench);

fn main() {
    println!(
        "cores: {}",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    benches();
    Criterion::default().configure_from_args().final_summary();
}
