//! Mission benchmarks: simulated time per wall-clock time of the indoor pickup, in `model`
//! and `rendered` perception (targets: at least 500x and 25x faster than real time on one
//! core). Criterion times whole missions; the real-time factor is the mission's simulated
//! duration over that time, printed once per mode before the measurement.
//!
//! Baseline in the same run: `rendered_full_frame`, the rendered camera with the tracking
//! window and the search cadence off (every frame drawn and searched whole), as before they
//! existed.

use criterion::{criterion_group, criterion_main, Criterion};
use quadboat::perception::pipeline::PerceptionMode;
use quadboat::sim::scenario::{run_mission, SimMission};
use std::path::Path;
use std::time::Instant;

fn bench(c: &mut Criterion) {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/missions"));
    let base =
        SimMission::load(&dir.join("pickup-indoor.yaml")).expect("the shipped mission loads");
    let mut g = c.benchmark_group("pickup_indoor");
    g.sample_size(10);
    for (name, mode, tracking) in [
        ("model", PerceptionMode::Model, true),
        ("rendered", PerceptionMode::Rendered, true),
        ("rendered_full_frame", PerceptionMode::Rendered, false),
    ] {
        let mut spec = base.clone();
        let perception = &mut spec.mission.perception;
        perception.mode = mode;
        if !tracking {
            perception.roi_tracking = false;
            perception.search_every_frames = 1;
        }
        let start = Instant::now();
        // The rows are kept, as `quadboat run` keeps them for its plots.
        let run = || {
            let mut rows = Vec::new();
            let out = run_mission(&spec, dir, None, &mut rows, |_| {}).expect("the mission starts");
            (out, rows)
        };
        let (out, _) = run();
        let wall = start.elapsed().as_secs_f64();
        println!(
            "pickup_indoor/{name}: {:?}, {:.1} s simulated in {:.3} s: {:.0}x real time",
            out.outcome,
            out.duration_s,
            wall,
            out.duration_s / wall
        );
        g.bench_function(name, |b| b.iter(run));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
