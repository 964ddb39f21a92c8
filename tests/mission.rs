//! Missions end to end in the simulator: every paper experiment that runs on pose feedback,
//! the maneuverability pairs, determinism.

use quadboat::mission::runner::{run_mission, FailureReason, Outcome, RunOutput};
use quadboat::mission::spec::MissionSpec;
use std::path::Path;

fn missions_dir() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/missions"))
}

fn run(name: &str) -> RunOutput {
    let spec = MissionSpec::load(&missions_dir().join(format!("{name}.yaml"))).unwrap();
    run_mission(&spec, missions_dir(), None, |_| {}).unwrap()
}

fn scored_distance_errors(out: &RunOutput, step: &str) -> Vec<f64> {
    out.rows
        .iter()
        .filter(|r| r.step == step)
        .filter_map(|r| {
            let (p, q) = (r.pose, r.reference?);
            Some(((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt())
        })
        .collect()
}

#[test]
fn pool_trajectories_track_at_the_papers_scale() {
    // The paper's distance MAE is 12.5-16.5 mm; the simulated cascade does better (no
    // sensing delay or unmodelled hydrodynamics), and must at least match the paper.
    for (name, step) in [("pool-circle", "circle"), ("pool-figure-eight", "eight")] {
        let out = run(name);
        assert_eq!(
            out.outcome,
            Outcome::Success,
            "{name}: {:?}",
            out.failure_detail
        );
        let e = scored_distance_errors(&out, step);
        // Six minutes of scored tracking at 50 Hz.
        assert!(e.len() > 17_000, "{name}: {}", e.len());
        let mae = e.iter().sum::<f64>() / e.len() as f64;
        let max = e.iter().cloned().fold(0.0, f64::max);
        assert!(mae < 0.0125, "{name}: MAE {mae}");
        assert!(max < 0.054, "{name}: max {max}");
        assert_eq!(out.mpc.fallbacks, 0);
    }
}

#[test]
fn leg_circles_track_to_the_millimetre() {
    // Paper MAE: 1.20 (x0z0), 2.96 (x0y0), 2.27 mm (y0z0).
    for name in ["leg-circle-x0z0", "leg-circle-x0y0", "leg-circle-y0z0"] {
        let out = run(name);
        assert_eq!(
            out.outcome,
            Outcome::Success,
            "{name}: {:?}",
            out.failure_detail
        );
        let e: Vec<f64> = out.leg_errors.iter().map(|x| x.2).collect();
        // Two minutes at 50 Hz, scored from the circle's first point on.
        assert!(e.len() >= 5_990, "{name}: {}", e.len());
        let mae = e.iter().sum::<f64>() / e.len() as f64;
        assert!(mae < 0.0012, "{name}: MAE {mae}");
    }
}

#[test]
fn maneuverability_fails_unchanged_and_passes_reshaped() {
    for obstacle in ["narrow-passage", "crossbar", "low-obstacle"] {
        let bad = run(&format!("{obstacle}-fail"));
        assert_eq!(bad.outcome, Outcome::Failure, "{obstacle}-fail");
        assert_eq!(
            bad.failure_reason,
            Some(FailureReason::Collision),
            "{obstacle}-fail"
        );
        let good = run(obstacle);
        assert_eq!(
            good.outcome,
            Outcome::Success,
            "{obstacle}: {:?}",
            good.failure_detail
        );
        assert!(good.events.iter().all(|e| e.kind != "collision"));
        // It really went through: the vehicle ends past the obstacle.
        assert!(good.rows.last().unwrap().pose[0] > 4.5, "{obstacle}");
    }
}

#[test]
fn same_seed_gives_the_same_report_bytes() {
    use quadboat::mission::report::write_report;
    let spec = MissionSpec::load(&missions_dir().join("crossbar.yaml")).unwrap();
    let dirs = [tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap()];
    for d in &dirs {
        let out = run_mission(&spec, missions_dir(), None, |_| {}).unwrap();
        write_report(d.path(), &out).unwrap();
    }
    for f in ["summary.json", "telemetry.csv", "events.jsonl"] {
        let a = std::fs::read(dirs[0].path().join(f)).unwrap();
        let b = std::fs::read(dirs[1].path().join(f)).unwrap();
        assert!(!a.is_empty());
        assert!(a == b, "{f} differs between two runs of the same seed");
    }
    // Another seed draws other pose-fix noise: other telemetry.
    let out = run_mission(&spec, missions_dir(), Some(99), |_| {}).unwrap();
    write_report(dirs[1].path(), &out).unwrap();
    let a = std::fs::read(dirs[0].path().join("telemetry.csv")).unwrap();
    let b = std::fs::read(dirs[1].path().join("telemetry.csv")).unwrap();
    assert!(a != b);
}
