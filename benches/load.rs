//! Loading benchmarks: a mission of N approach steps parsed and checked (both readers, as
//! `quadboat check` does), for N = 2,000 and 20,000. Linear loading takes ten times as long
//! for ten times the steps; the checks that compared each step with the earlier ones took a
//! hundred times. Baseline in the same run: the 2,000-step mission.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use quadboat::sim::scenario::SimMission;
use std::path::Path;

/// A mission of `steps` approach steps, each with a name, a goal, a speed and a timeout.
fn mission_text(steps: usize) -> String {
    let mut text = String::from("name: long\nseed: 1\nstart:\n  position_m: [3.0, 3.0]\nsteps:\n");
    for i in 0..steps {
        text.push_str(&format!(
            "  - name: s{i}\n    approach:\n      point_m: [3.0, 3.1]\n      yaw_deg: 0\n      \
             speed_mps: 0.1\n    timeout_s: 90\n"
        ));
    }
    text
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("load_mission");
    g.sample_size(10);
    let origin = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/missions/long.yaml"));
    for steps in [2_000usize, 20_000] {
        let text = mission_text(steps);
        g.bench_with_input(BenchmarkId::from_parameter(steps), &text, |b, text| {
            b.iter(|| SimMission::parse(text, origin).expect("the mission is valid"));
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
