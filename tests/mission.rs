//! Missions end to end in the simulator: every paper experiment that runs on pose feedback,
//! the maneuverability pairs, determinism.

use crate::support::{on_ideal_twin, run_sim, Ran};
use quadboat::mission::runner::{FailureReason, Outcome};
use quadboat::mission::spec::{MissionSpec, StepAction};
use quadboat::sim::scenario::{run_mission, SimMission};
use std::path::Path;

fn missions_dir() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/missions"))
}

fn run(name: &str) -> Ran {
    let spec = SimMission::load(&missions_dir().join(format!("{name}.yaml"))).unwrap();
    run_sim(&spec, None)
}

fn scored_distance_errors(out: &Ran, step: &str) -> Vec<f64> {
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
    let spec = SimMission::load(&missions_dir().join("crossbar.yaml")).unwrap();
    let dirs = [tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap()];
    for d in &dirs {
        let out = run_sim(&spec, None);
        write_report(d.path(), &out, &out.rows).unwrap();
    }
    for f in [
        "summary.json",
        "telemetry.csv",
        "events.jsonl",
        "report.html",
    ] {
        let a = std::fs::read(dirs[0].path().join(f)).unwrap();
        let b = std::fs::read(dirs[1].path().join(f)).unwrap();
        assert!(!a.is_empty());
        assert!(a == b, "{f} differs between two runs of the same seed");
    }
    // Another seed draws other pose-fix noise: other telemetry.
    let out = run_sim(&spec, Some(99));
    write_report(dirs[1].path(), &out, &out.rows).unwrap();
    let a = std::fs::read(dirs[0].path().join("telemetry.csv")).unwrap();
    let b = std::fs::read(dirs[1].path().join("telemetry.csv")).unwrap();
    assert!(a != b);
}

#[test]
fn a_run_streams_each_row_and_event_as_it_happens() {
    use quadboat::mission::report::{finish_report, write_report, Summary};
    use quadboat::telemetry::{Discard, Event, RunRecorder, TelemetryRow, TelemetrySink};
    /// Notes how many rows had arrived when each event came.
    #[derive(Default)]
    struct Watch {
        rows: usize,
        events: Vec<(usize, Event)>,
    }
    impl TelemetrySink for Watch {
        fn row(&mut self, _row: TelemetryRow) {
            self.rows += 1;
        }
        fn event(&mut self, event: &Event) {
            self.events.push((self.rows, event.clone()));
        }
    }
    let dir = missions_dir();
    let file = SimMission::load(&dir.join("pickup-indoor-faults.yaml")).unwrap();
    let mut watch = Watch::default();
    let out = run_mission(&file, dir, None, &mut watch, |_| {}).unwrap();
    // Every event reached the sink when the rows up to its time had, not later: one row per
    // 20 ms control tick.
    assert_eq!(watch.events.len(), out.events.len());
    for ((rows_then, sent), listed) in watch.events.iter().zip(&out.events) {
        assert_eq!(sent, listed);
        assert_eq!(*rows_then as f64, (sent.time_s / 0.02).round(), "{sent:?}");
    }
    assert_eq!(watch.rows as f64, (out.duration_s / 0.02).round());
    // Dropping the rows changes no metric; the report streamed during the run is the report
    // written afterwards from kept rows, byte for byte.
    let dropped = run_mission(&file, dir, None, &mut Discard, |_| {}).unwrap();
    let kept = run_sim(&file, None);
    assert_eq!(Summary::of(&dropped), Summary::of(&kept));
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let mut recorder = RunRecorder::create(a.path()).unwrap();
    let streamed = run_mission(&file, dir, None, &mut recorder, |_| {}).unwrap();
    finish_report(recorder, &streamed).unwrap();
    write_report(b.path(), &kept, &kept.rows).unwrap();
    for f in [
        "summary.json",
        "telemetry.csv",
        "events.jsonl",
        "top_view.svg",
        "report.html",
    ] {
        let x = std::fs::read(a.path().join(f)).unwrap();
        assert!(!x.is_empty(), "{f}");
        assert!(x == std::fs::read(b.path().join(f)).unwrap(), "{f} differs");
    }
}

/// A camera frame that arrives late is placed with the pose the boat had at its exposure: with
/// a 0.2 s camera latency (the ideal twin otherwise) the yaw step settles as without one;
/// placed with the pose at arrival, every frame seen while turning is off by the turn since
/// its exposure, and the servo circles the tag until its timeout.
#[test]
fn a_late_frame_is_placed_at_its_exposure() {
    use quadboat::perception::pipeline::PerceptionMode;
    for place in [true, false] {
        let mut file =
            on_ideal_twin(SimMission::load(&missions_dir().join("visual-step-yaw.yaml")).unwrap());
        file.scenario.sim.camera_latency_s = Some(0.2);
        file.mission.perception.mode = PerceptionMode::Model;
        file.mission.perception.place_at_exposure = place;
        let out = run_sim(&file, None);
        if place {
            assert_eq!(out.outcome, Outcome::Success, "{:?}", out.failure_detail);
            let m = &out.settle.iter().find(|(s, _)| s == "servo").unwrap().1;
            let t = m.settling_time_s.psi.expect("settled");
            assert!(t < 5.0, "settling {t}");
        } else {
            assert_eq!(out.outcome, Outcome::Failure);
            assert_eq!(
                out.failure_reason,
                Some(FailureReason::StepTimeout),
                "{:?}",
                out.failure_detail
            );
        }
    }
}

#[test]
fn visual_steps_settle_on_the_camera_alone() {
    // Paper: settling 10.8 s (x), 15.07 s (y), 15.70 s (yaw); MAE 16.1 mm, 17.9 mm, 0.0849 rad.
    // The ideal twin (RESULTS.md has the calibrated twin's slower settles).
    for (name, axis) in [
        ("visual-step-x", 0),
        ("visual-step-y", 1),
        ("visual-step-yaw", 2),
    ] {
        let spec = SimMission::load(&missions_dir().join(format!("{name}.yaml"))).unwrap();
        let out = run_sim(&on_ideal_twin(spec), None);
        assert_eq!(
            out.outcome,
            Outcome::Success,
            "{name}: {:?}",
            out.failure_detail
        );
        let (_, m) = out
            .settle
            .iter()
            .find(|(s, _)| s == "servo")
            .expect("settle metrics");
        let t = m.settling_time_s.to_array()[axis].expect("settled");
        assert!(t > 0.0 && t < 15.7, "{name}: settling {t}");
        let limit = [0.0161, 0.0179, 0.0849][axis];
        assert!(m.mae.to_array()[axis] < limit, "{name}: MAE {:?}", m.mae);
        // The tag was really seen through the rendered camera most of the time.
        let frames = out.rows.iter().filter(|r| r.tag_detected).count();
        assert!(frames > 200, "{name}: {frames} detections");
    }
}

#[test]
fn the_tracking_window_gives_the_full_frame_result() {
    // The rendered camera servo with the tag tracked in a window around its last position,
    // against every frame searched whole: the same settling, to the millimetre.
    let windowed = run("visual-step-x");
    let spec = spec_from("visual-step-x", |s| {
        s.perception.roi_tracking = false;
        s.perception.search_every_frames = 1;
    });
    let whole = run_sim(&spec, None);
    assert_eq!(windowed.outcome, Outcome::Success);
    assert_eq!(whole.outcome, Outcome::Success);
    assert!((windowed.duration_s - whole.duration_s).abs() < 0.2);
    let (a, b) = (
        windowed.settle[0].1.mae.to_array(),
        whole.settle[0].1.mae.to_array(),
    );
    for axis in 0..3 {
        assert!(
            (a[axis] - b[axis]).abs() < 1e-3,
            "axis {axis}: {a:?} vs {b:?}"
        );
    }
    let (vw, vf) = (windowed.vision, whole.vision);
    assert_eq!(vf.roi_hits, 0);
    assert_eq!(vf.drawn, vf.frames);
    // Nearly every detection came from the window (the first, and any after a miss, from a
    // whole frame).
    assert!(vw.detections > 200, "{vw:?}");
    assert!(vw.roi_hits as f64 >= 0.95 * vw.detections as f64, "{vw:?}");
}

#[test]
fn indoor_pickup_rescues_the_target() {
    let out = run("pickup-indoor");
    assert_eq!(out.outcome, Outcome::Success, "{:?}", out.failure_detail);
    let kinds: Vec<&str> = out.events.iter().map(|e| e.kind.as_str()).collect();
    assert!(kinds.contains(&"captured"), "{kinds:?}");
    assert!(out.duration_s < 116.0 * 2.0, "{}", out.duration_s);
    // Carried from the capture on: the last rows have the vehicle in the shore zone.
    let last = out.rows.last().unwrap();
    assert!((last.pose[0] - 4.9).abs() < 0.4, "{:?}", last.pose);
}

fn spec_from(name: &str, edit: impl FnOnce(&mut MissionSpec)) -> SimMission {
    let mut file = SimMission::load(&missions_dir().join(format!("{name}.yaml"))).unwrap();
    edit(&mut file.mission);
    file
}

#[test]
fn a_lost_tag_triggers_a_search_then_recovery() {
    // Start with the camera 0.6 m off the tag: nothing in view, so the settle step searches.
    let spec = spec_from("visual-step-x", |s| {
        s.start.position_m = [2.58, 3.6];
        s.steps[0].timeout_s = Some(200.0);
        if let StepAction::Settle(st) = &mut s.steps[0].action {
            st.search_when_lost = Some(quadboat::mission::spec::SearchSpec {
                target: "tag".into(),
                pattern: Default::default(),
                spacing_m: 0.25,
                extent_m: 1.0,
                speed_mps: 0.1,
                drift_mps: [0.0, 0.0],
            });
        }
    });
    let out = run_sim(&spec, None);
    let kinds: Vec<&str> = out.events.iter().map(|e| e.kind.as_str()).collect();
    let lost = kinds.iter().position(|k| *k == "tag_lost").expect("lost");
    let found = kinds
        .iter()
        .position(|k| *k == "tag_reacquired")
        .expect("reacquired");
    assert!(lost < found);
    assert_eq!(out.outcome, Outcome::Success, "{:?}", out.failure_detail);
    // While searching, only every third frame is drawn and searched; once found, the tag is
    // tracked in its window.
    let v = out.vision;
    assert!(v.drawn < v.frames, "{v:?}");
    assert!(v.roi_hits > 0 && v.roi_hits < v.detections, "{v:?}");
    // Without a search the same start fails with the named reason.
    let spec = spec_from("visual-step-x", |s| s.start.position_m = [2.58, 3.6]);
    let out = run_sim(&spec, None);
    assert_eq!(out.failure_reason, Some(FailureReason::StepFailed));
    assert!(out.failure_detail.as_ref().unwrap().contains("tag_lost"));
}

#[test]
fn a_pickup_miss_resettles_and_retries() {
    // A capture radius of 2 mm cannot be met: the pickup fails, re-settles, fails again.
    let spec = spec_from("pickup-indoor", |s| {
        if let StepAction::Pickup(p) = &mut s.steps[3].action {
            p.capture_radius_m = 0.002;
        }
        s.steps[3].on_failure = quadboat::mission::spec::OnFailure::Retry {
            times: 1,
            from: Some("settle".into()),
        };
    });
    let out = run_sim(&spec, None);
    assert_eq!(out.outcome, Outcome::Failure);
    assert_eq!(out.failure_reason, Some(FailureReason::StepFailed));
    assert!(out
        .failure_detail
        .as_ref()
        .unwrap()
        .contains("capture_missed"));
    let pickup = out.steps.iter().find(|s| s.name == "pickup").unwrap();
    assert_eq!(pickup.retries, 1);
    // The settle ran twice: once before each pickup attempt.
    let settles = out
        .events
        .iter()
        .filter(|e| e.kind == "step_started" && e.step.as_deref() == Some("settle"))
        .count();
    assert_eq!(settles, 2);
}

#[test]
fn outdoor_pickup_rescues_the_target_in_wind_waves_and_glare() {
    // The mission succeeds on 16 of the seeds 1-20 in the calibrated twin (RESULTS.md); these
    // three succeed at the first capture attempt.
    let spec = SimMission::load(&missions_dir().join("pickup-outdoor.yaml")).unwrap();
    for seed in [1, 4, 6] {
        let out = run_sim(&spec, Some(seed));
        assert_eq!(
            out.outcome,
            Outcome::Success,
            "seed {seed}: {:?}",
            out.failure_detail
        );
        let captured = out.events.iter().filter(|e| e.kind == "captured").count();
        assert_eq!(captured, 1, "seed {seed}");
        // The settle step really ended on the dwell, not earlier: at least 16 s.
        let settle = out.steps.iter().find(|s| s.name == "settle").unwrap();
        assert!(
            settle.duration_s >= 16.0,
            "seed {seed}: {}",
            settle.duration_s
        );
        assert!(
            out.duration_s < 132.0 * 2.0,
            "seed {seed}: {}",
            out.duration_s
        );
        // Delivered: the run ends with the vehicle at the shore zone (x = 6 m +- 0.5 m).
        let last = out.rows.last().unwrap();
        assert!((last.pose[0] - 6.0).abs() < 0.6, "{:?}", last.pose);
    }
    // The same mission judged on the raw errors never settles: the wave swing keeps them
    // crossing the tolerance (checked on the fast model perception, seed 1).
    let raw = spec_from("pickup-outdoor", |s| {
        s.perception.mode = quadboat::perception::pipeline::PerceptionMode::Model;
        if let StepAction::Settle(st) = &mut s.steps[2].action {
            st.smoothing_s = 0.0;
            st.exit_ratio = 1.0;
        }
    });
    let out = run_sim(&raw, Some(1));
    assert_eq!(out.outcome, Outcome::Failure);
    let settle = out.steps.iter().find(|s| s.name == "settle").unwrap();
    assert_eq!(settle.outcome, Outcome::Failure, "{:?}", out.failure_detail);
}

#[test]
fn indoor_pickup_needs_no_clarabel_solve_and_matches_clarabel_alone() {
    // With the equality-constrained first solve, every MPC step of the indoor pickup is
    // answered without Clarabel (no bound is active in this mission); the run must be the
    // run of Clarabel alone up to the solver's tolerance.
    // The ideal twin: the calibrated one's thruster dead band makes this settle time out.
    let fast = on_ideal_twin(spec_from("pickup-indoor", |s| {
        s.perception.mode = quadboat::perception::pipeline::PerceptionMode::Model;
    }));
    let mut clarabel = fast.clone();
    clarabel.mission.control.mpc.equality_first = false;
    let a = run_sim(&fast, Some(1));
    let b = run_sim(&clarabel, Some(1));
    assert_eq!(a.outcome, Outcome::Success, "{:?}", a.failure_detail);
    assert_eq!(b.outcome, Outcome::Success, "{:?}", b.failure_detail);
    assert!(a.mpc.solves > 500, "{:?}", a.mpc);
    assert_eq!(a.mpc.equality_solves, a.mpc.solves);
    assert_eq!(a.mpc.max_iterations, 0);
    assert_eq!(b.mpc.equality_solves, 0);
    assert_eq!(b.mpc.solves, a.mpc.solves);
    assert!(b.mpc.mean_iterations >= 1.0, "{:?}", b.mpc);
    assert_eq!(a.rows.len(), b.rows.len());
    let worst = a
        .rows
        .iter()
        .zip(&b.rows)
        .map(|(ra, rb)| {
            (0..3)
                .map(|i| (ra.pose[i] - rb.pose[i]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "largest pose difference {worst}");
}

/// The yaw rate (rad/s) at the end of a teleop mission in open water, in `posture`, after
/// the segments `history` (YAML flow mappings) and then a yaw command of `r_radps` for 20 s;
/// and the surge speed when the history ended.
fn teleop_yaw_rate(posture: &str, history: &[&str], r_radps: f64) -> (f64, f64) {
    let last = format!("{{duration_s: 20, r_radps: {r_radps}}}");
    let (end, then) = teleop_end_velocity(posture, history, &last);
    (end[2], then[0])
}

/// The body velocity `[u, v, r]` at the end of a teleop mission in open water, in `posture`,
/// running the segments `history` then `last` (YAML flow mappings); and the velocity when
/// the history ended.
fn teleop_end_velocity(posture: &str, history: &[&str], last: &str) -> ([f64; 3], [f64; 3]) {
    teleop_end_velocity_in("ideal", 1, posture, history, last)
}

/// [`teleop_end_velocity`] in the simulator profile `profile`, with run seed `seed`.
fn teleop_end_velocity_in(
    profile: &str,
    seed: u64,
    posture: &str,
    history: &[&str],
    last: &str,
) -> ([f64; 3], [f64; 3]) {
    let mut script: Vec<String> = history.iter().map(|s| s.to_string()).collect();
    script.push(last.to_string());
    let text = format!(
        "name: teleop\nseed: {seed}\nsim: {{profile: {profile}}}\n\
         world: {{boundary: {{kind: open_water}}}}\n\
         start: {{position_m: [0, 0], posture: {posture}}}\n\
         steps:\n  - name: drive\n    teleop:\n      script: [{}]\n",
        script.join(", ")
    );
    let file = SimMission::from_value(&serde_yaml::from_str(&text).unwrap()).unwrap();
    let out = run_sim(&file, None);
    assert_eq!(out.outcome, Outcome::Success, "{:?}", out.failure_detail);
    let last_s: f64 = serde_yaml::from_str::<serde_yaml::Value>(last).unwrap()["duration_s"]
        .as_f64()
        .unwrap();
    let history_s = out.duration_s - last_s;
    let at = |t: f64| {
        out.rows
            .iter()
            .min_by(|a, b| (a.time_s - t).abs().total_cmp(&(b.time_s - t).abs()))
            .unwrap()
            .velocity
    };
    (at(out.duration_s), at(history_s))
}

#[test]
fn a_saturating_teleop_yaw_gives_the_envelope_whatever_came_before() {
    // Thirty seconds of a surge command beyond the top speed, then fifteen of stop: the
    // velocity loops must not have wound up, so the vehicle stops and then turns as fast as
    // it does from rest (before the fix: 0.79 of 1.047 rad/s after this history). 2 rad/s is
    // beyond both postures' top yaw rates.
    let history = ["{duration_s: 30, u_mps: 2.0}", "{duration_s: 15}"];
    for posture in ["fully_actuated", "underactuated"] {
        let (fresh, _) = teleop_yaw_rate(posture, &[], 2.0);
        let (after, stopped_u) = teleop_yaw_rate(posture, &history, 2.0);
        let (harder, _) = teleop_yaw_rate(posture, &history, 3.0);
        assert!(
            stopped_u.abs() < 0.02,
            "{posture}: still at {stopped_u} m/s"
        );
        assert!(
            (after - fresh).abs() < 0.01 * fresh,
            "{posture}: {after} vs {fresh}"
        );
        assert!(
            (harder - fresh).abs() < 0.01 * fresh,
            "{posture}: {harder} vs {fresh}"
        );
        // Each posture turns as fast as its own envelope allows (next test).
        let top = if posture == "underactuated" {
            std::f64::consts::FRAC_PI_3
        } else {
            FULLY_ACTUATED_TOP_YAW_RADPS
        };
        assert!(
            (fresh - top).abs() < 0.02 * top,
            "{posture}: {fresh} vs {top}"
        );
    }
}

/// The fully-actuated envelope's steady states with the calibrated damping (d_u = 10,
/// d_uu = 50, d_r = 3.431, d_rr = 13.105): 28.28 N gives 0.659 m/s and 25.40 N m gives
/// 1.268 rad/s (the positive roots of `lin v + quad v^2 = force`, by hand).
const FULLY_ACTUATED_TOP_SPEED_MPS: f64 = 0.6588;
const FULLY_ACTUATED_TOP_YAW_RADPS: f64 = 1.268;

/// In the calibrated twin each run draws its own hydrodynamic coefficients (+-20 %) and its
/// thrusters are noisy: one run's top speed is off the nominal, but over 20 seeds the
/// underactuated mean stays within 5 % of the paper's 0.8 m/s and pi/3 rad/s, with a spread
/// that the drawn damping explains (speed ~ 1 / sqrt(d): +-20 % gives about +-10 %).
#[test]
fn the_calibrated_twin_tops_out_at_the_papers_speeds_on_average() {
    let (mut u, mut r) = (Vec::new(), Vec::new());
    for seed in 1..=20 {
        let run = |cmd| teleop_end_velocity_in("calibrated", seed, "underactuated", &[], cmd);
        u.push(run("{duration_s: 40, u_mps: 2.0}").0[0]);
        r.push(run("{duration_s: 40, r_radps: 3.0}").0[2]);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let spread = |v: &[f64]| {
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    let third = std::f64::consts::FRAC_PI_3;
    assert!((mean(&u) - 0.8).abs() < 0.05 * 0.8, "{u:?}");
    assert!((mean(&r) - third).abs() < 0.05 * third, "{r:?}");
    // Not the ideal twin: the runs differ, by no more than the drawn damping allows.
    assert!(spread(&u) > 0.01 && spread(&u) < 0.25 * 0.8, "{u:?}");
    assert!(spread(&r) > 0.01 && spread(&r) < 0.25 * third, "{r:?}");
}

/// Teleop commands beyond the envelope for 40 s from rest (ideal twin): the underactuated
/// (high-speed) posture tops out at the paper's 0.8 m/s and pi/3 rad/s, the fully-actuated one
/// where its own envelope meets the damping.
#[test]
fn teleop_tops_out_at_the_papers_speeds_in_the_high_speed_mode() {
    for (posture, speed, yaw) in [
        ("underactuated", 0.8, std::f64::consts::FRAC_PI_3),
        (
            "fully_actuated",
            FULLY_ACTUATED_TOP_SPEED_MPS,
            FULLY_ACTUATED_TOP_YAW_RADPS,
        ),
    ] {
        let (u, _) = teleop_end_velocity(posture, &[], "{duration_s: 40, u_mps: 2.0}");
        assert!((u[0] - speed).abs() < 0.05 * speed, "{posture}: u {u:?}");
        let (r, _) = teleop_end_velocity(posture, &[], "{duration_s: 40, r_radps: 3.0}");
        assert!((r[2] - yaw).abs() < 0.05 * yaw, "{posture}: r {r:?}");
    }
}

/// A mission of 100,000 steps is checked whole (name checks by lookup, not by scanning the
/// earlier steps), and a bad reference in its last step is located with a short message:
/// the list of valid names is cut to its first few and a count.
#[test]
fn a_mission_of_a_hundred_thousand_steps_loads_and_its_errors_stay_short() {
    let steps = 100_000;
    let mut text = String::from("name: long\nstart: {position_m: [3.0, 3.0]}\nsteps:\n");
    for i in 0..steps {
        text.push_str(&format!("  - name: s{i}\n    wait: {{duration_s: 1}}\n"));
    }
    let good = MissionSpec::parse(&text, Path::new("long.yaml")).unwrap();
    assert_eq!(good.steps.len(), steps);
    text.push_str("  - name: last\n    wait: {duration_s: 1}\n    on_failure: {goto: nowhere}\n");
    let err = MissionSpec::parse(&text, Path::new("long.yaml"))
        .unwrap_err()
        .to_string();
    let line = 4 + 2 * steps + 2;
    assert!(
        err.starts_with(&format!("long.yaml:{line}:")) && err.contains("and 99989 more]"),
        "{}",
        &err[..err.len().min(400)]
    );
    assert!(err.len() < 400, "{} characters", err.len());
}
