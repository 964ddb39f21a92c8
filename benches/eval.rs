//! Campaign benchmarks: trials per second of `campaigns/indoor-pickup.yaml` on the 2-core
//! machine, in `model` perception with `--jobs 2` (target: 1,000 trials in under 5 minutes,
//! i.e. at least 3.33 trials/s) and `--jobs 1` (the baseline: the parallel speed-up), and in
//! `rendered` perception with `--jobs 2`. Each iteration runs a fresh batch of trials through
//! [`run_campaign`] into a temporary directory, trial records and reports included; criterion's
//! throughput line gives trials per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use quadboat::eval::runner::{run_campaign, RunOptions};
use quadboat::eval::spec::{set_path, Campaign};
use std::path::Path;

fn bench(c: &mut Criterion) {
    let file = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/campaigns/indoor-pickup.yaml"
    ));
    let model = Campaign::load(file).expect("the shipped campaign loads");
    let mut rendered = model.clone();
    set_path(&mut rendered.base, "perception.mode", "rendered".into()).expect("a mission path");
    let mut g = c.benchmark_group("indoor_pickup_campaign");
    g.sample_size(10);
    for (name, campaign, trials, jobs) in [
        ("model_jobs2", &model, 8u64, 2usize),
        ("model_jobs1", &model, 8, 1),
        ("rendered_jobs2", &rendered, 2, 2),
    ] {
        g.throughput(Throughput::Elements(trials));
        g.bench_function(name, |b| {
            b.iter(|| {
                let dir = tempfile::tempdir().expect("a temporary directory");
                let options = RunOptions {
                    trials: Some(trials),
                    jobs,
                    ..RunOptions::default()
                };
                run_campaign(campaign, dir.path(), &options, &|_| {}).expect("the campaign runs")
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
