//! The cost of `run.mcap`: wall time of the indoor pickup in `rendered` perception with its
//! whole report as `quadboat run` writes it (telemetry, events, summary, plots), with and
//! without the MCAP log: every whole rendered frame as JPEG (`--mcap-frames-every 1`) and
//! every third (the default).
//! Target: the log adds at most 20 % (shared with the HTML report).
//!
//! Baseline in the same run: `report`, the run and its report without the log, as before
//! it existed. First the two are timed interleaved, run by run, so that load from other
//! processes hits both alike (the ratio of the medians is printed), then criterion times
//! each.

use criterion::{criterion_group, Criterion};
use quadboat::mission::report::{finish_report, Summary};
use quadboat::sim::scenario::{build, create_mcap_log, run_mission, run_with_frames, SimMission};
use quadboat::telemetry::{Both, McapSettings, RunRecorder};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Interleaved pairs timed before criterion's measurement.
const PAIRS: usize = 9;

fn missions_dir() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/missions"))
}

fn mission() -> SimMission {
    SimMission::load(&missions_dir().join("pickup-indoor.yaml")).expect("the shipped mission loads")
}

/// The run and its report, without the log, into `out_dir`.
fn report(file: &SimMission, out_dir: &Path) -> Summary {
    let mut recorder = RunRecorder::create(out_dir).expect("the output directory");
    let out = run_mission(file, missions_dir(), None, &mut recorder, |_| {}).expect("it starts");
    finish_report(recorder, &out)
        .expect("the report is written")
        .0
}

/// The run, its report and `run.mcap` into `out_dir`, as `quadboat run` writes them.
fn report_and_mcap(file: &SimMission, out_dir: &Path, settings: McapSettings) -> PathBuf {
    let spec = &file.mission;
    let (plant, start) = build(file, missions_dir(), spec.seed).expect("it starts");
    let recorder = RunRecorder::create(out_dir).expect("the output directory");
    let mcap = create_mcap_log(out_dir, spec, &start, settings).expect("run.mcap");
    let mut sinks = Both(recorder, mcap);
    let out = run_with_frames(spec, start, plant, &mut sinks, |_| {}).expect("it starts");
    let Both(recorder, mcap) = sinks;
    finish_report(recorder, &out).expect("the report is written");
    mcap.finish().expect("run.mcap is written")
}

/// CPU time of this thread so far, s (Linux `schedstat`; the run is single-threaded), so
/// that time lost to other processes on a shared machine can be told apart; `NaN` elsewhere.
fn cpu_s() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// Wall and CPU time of `f`, s.
fn timed<T>(f: impl FnOnce() -> T) -> (f64, f64, T) {
    let (t, c) = (Instant::now(), cpu_s());
    let out = f();
    (t.elapsed().as_secs_f64(), cpu_s() - c, out)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Both, interleaved run by run; prints the medians and their ratio.
fn interleaved(tmp: &Path) {
    let file = mission();
    for every in [1usize, 3] {
        let settings = McapSettings::new(every, McapSettings::default().jpeg_quality)
            .expect("a valid setting");
        let (mut without, mut with) = (Vec::new(), Vec::new());
        let (mut cpu_without, mut cpu_with) = (Vec::new(), Vec::new());
        let mut bytes = 0;
        for _ in 0..PAIRS {
            let (wall, cpu, _) = timed(|| report(&file, &tmp.join("report")));
            without.push(wall);
            cpu_without.push(cpu);
            let (wall, cpu, path) = timed(|| report_and_mcap(&file, &tmp.join("mcap"), settings));
            with.push(wall);
            cpu_with.push(cpu);
            bytes = std::fs::metadata(path).map_or(0, |m| m.len());
        }
        let (a, b) = (median(without), median(with));
        let (ca, cb) = (median(cpu_without), median(cpu_with));
        println!(
            "pickup_indoor rendered run, interleaved medians of {PAIRS}, --mcap-frames-every \
             {every} ({:.1} MB): wall: report {a:.3} s, report + run.mcap {b:.3} s, {:+.1} %; \
             CPU: {ca:.3} s, {cb:.3} s, {:+.1} %",
            bytes as f64 / 1e6,
            100.0 * (b / a - 1.0),
            100.0 * (cb / ca - 1.0)
        );
    }
}

fn bench(c: &mut Criterion) {
    let file = mission();
    let tmp = tempfile::tempdir().expect("a temporary directory");
    let mut g = c.benchmark_group("pickup_indoor_rendered_run");
    g.sample_size(10);
    g.bench_function("report", |b| {
        b.iter(|| report(&file, &tmp.path().join("r")))
    });
    g.bench_function("report_and_mcap", |b| {
        // The default: every third frame.
        b.iter(|| report_and_mcap(&file, &tmp.path().join("m"), McapSettings::default()))
    });
    g.finish();
}

criterion_group!(benches, bench);

fn main() {
    let tmp = tempfile::tempdir().expect("a temporary directory");
    interleaved(tmp.path());
    benches();
    Criterion::default().configure_from_args().final_summary();
}
