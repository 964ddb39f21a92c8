//! The plant boundary end to end: a mission decides from the sensors alone (a plant with no
//! truth runs it to the same decisions), and the failsafes hold the vehicle safe when a
//! stream goes stale, freezes or drops, and end the step when it does not come back.

use crate::support::{on_ideal_twin, run_sim, Ran};
use quadboat::mission::runner::{run, FailureReason, Outcome, RunOutput};
use quadboat::model::SimTime;
use quadboat::perception::pipeline::PerceptionMode;
use quadboat::plant::faults::{FaultKind, FaultSpec, Stream};
use quadboat::plant::{Commands, Plant, PlantError, Sensors, Truth, TruthEvent};
use quadboat::sim::scenario::{build, SimMission};
use std::path::Path;

fn missions_dir() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/missions"))
}

fn load(name: &str) -> SimMission {
    let mut file = SimMission::load(&missions_dir().join(format!("{name}.yaml"))).unwrap();
    file.mission.perception.mode = PerceptionMode::Model;
    file
}

/// A plant that offers no ground truth: what a real boat is to the engine.
struct NoTruth<P>(P);

impl<P: Plant> Plant for NoTruth<P> {
    fn time(&self) -> SimTime {
        self.0.time()
    }
    fn sense(&mut self) -> Sensors {
        self.0.sense()
    }
    fn actuate(&mut self, commands: &Commands) {
        self.0.actuate(commands);
    }
    fn advance_to(&mut self, t: SimTime) -> Result<(), PlantError> {
        self.0.advance_to(t)
    }
    fn stream_camera(&mut self, on: bool) {
        self.0.stream_camera(on);
    }
    fn truth(&self) -> Option<Truth> {
        None
    }
    fn truth_events_since(&self, _seen: usize) -> Vec<TruthEvent> {
        Vec::new()
    }
}

#[test]
fn a_mission_runs_to_the_same_decisions_on_a_plant_without_truth() {
    let spec = on_ideal_twin(load("pickup-indoor"));
    let with_truth = run_sim(&spec, None);
    let (plant, start) = build(&spec, missions_dir(), spec.mission.seed).unwrap();
    let mut rows = Vec::new();
    let out = run(
        &spec.mission,
        start,
        NoTruth(plant),
        &mut rows,
        |_| {},
        |_, _| {},
    )
    .unwrap();
    let blind = Ran { out, rows };
    assert_eq!(
        blind.outcome,
        Outcome::Success,
        "{:?}",
        blind.failure_detail
    );
    assert_eq!(with_truth.outcome, Outcome::Success);
    // The same commands at every tick, from the same estimates: truth never steered.
    assert_eq!(blind.rows.len(), with_truth.rows.len());
    for (a, b) in blind.rows.iter().zip(&with_truth.rows) {
        assert_eq!(a.duty_pct, b.duty_pct, "at {} s", a.time_s);
        assert_eq!(a.pose_estimate, b.pose_estimate, "at {} s", a.time_s);
        assert_eq!(
            a.target_error_body, b.target_error_body,
            "at {} s",
            a.time_s
        );
        // Without truth the pose column falls back to the estimate.
        assert_eq!(a.pose, a.pose_estimate);
    }
    // The same decisions' events; the truth run adds what only the simulator knows.
    let truth_only = ["collision", "target_bumped", "capture_judged"];
    let kinds = |o: &RunOutput| -> Vec<(String, String)> {
        o.events
            .iter()
            .filter(|e| !truth_only.contains(&e.kind.as_str()))
            .map(|e| (e.kind.as_str().to_string(), format!("{:.2}", e.time_s)))
            .collect()
    };
    assert_eq!(kinds(&blind), kinds(&with_truth));
    assert!(with_truth.events.iter().any(|e| e.kind == "capture_judged"));
    assert!(blind
        .events
        .iter()
        .all(|e| !truth_only.contains(&e.kind.as_str())));
    assert!(blind.events.iter().any(|e| e.kind == "captured"));
    // The truth run's telemetry does differ from its estimates (it is truth).
    assert!(with_truth.rows.iter().any(|r| r.pose != r.pose_estimate));
}

/// Mission `name` with `fault`, on the ideal twin: the failsafes' timing is tested against
/// streams with no latency of their own (the calibrated twin's are tested in
/// `tests/realism.rs`).
fn with_fault(name: &str, fault: FaultSpec) -> Ran {
    let mut spec = on_ideal_twin(load(name));
    spec.mission.faults = vec![fault];
    run_sim(&spec, None)
}

fn event_time(out: &RunOutput, kind: &str) -> Option<f64> {
    out.events.iter().find(|e| e.kind == kind).map(|e| e.time_s)
}

/// A fault of `stream` from 5 s for `duration_s`.
fn fault(stream: Stream, fault: FaultKind, duration_s: f64) -> FaultSpec {
    FaultSpec {
        stream,
        start_s: 5.0,
        duration_s,
        fault,
    }
}

/// The vehicle was in its safe state between the failsafe's events: the neutral duty cycle
/// commanded, and no thrust produced by the end.
fn held_safe_between(out: &Ran, from_s: f64, to_s: f64) {
    let neutral = quadboat::model::VehicleParams::default()
        .thruster
        .pwm
        .duty_neutral_pct;
    let held: Vec<_> = out
        .rows
        .iter()
        .filter(|r| r.time_s >= from_s && r.time_s < to_s)
        .collect();
    assert!(!held.is_empty());
    for r in &held {
        assert_eq!(r.duty_pct, [neutral; 4], "at {} s", r.time_s);
    }
    // What the thrusters really produce (the simulator's truth) has died away by the end of
    // the hold, past their 0.15 s lag.
    for r in held.iter().filter(|r| r.time_s >= to_s - 0.5) {
        assert!(
            r.thrust_n.iter().all(|f| f.abs() < 0.05),
            "at {} s: {:?}",
            r.time_s,
            r.thrust_n
        );
    }
}

#[test]
fn every_stream_stale_frozen_or_dropped_holds_the_vehicle_and_recovers() {
    let timeouts = [
        (Stream::PoseFix, 1.0),
        (Stream::Joints, 0.5),
        (Stream::Camera, 1.0),
    ];
    for (stream, timeout_s) in timeouts {
        for kind in [FaultKind::Delay(1.5), FaultKind::Freeze, FaultKind::Drop] {
            let out = with_fault("visual-step-y", fault(stream, kind, 3.0));
            let what = format!("{stream} {kind:?}");
            let entered = event_time(&out, "failsafe_entered").expect(&what);
            let cleared = event_time(&out, "failsafe_cleared").expect(&what);
            let detail = &out
                .events
                .iter()
                .find(|e| e.kind == "failsafe_entered")
                .unwrap()
                .detail;
            assert!(
                detail.starts_with(&format!("{stream} stale")),
                "{what}: {detail}"
            );
            // It trips one timeout after the last fresh message (within a tick or a
            // message period) and clears once fresh messages arrive after the window; a
            // delayed link first delivers its backlog of old messages.
            assert!(
                (entered - (5.0 + timeout_s)).abs() <= 0.1,
                "{what}: entered at {entered}"
            );
            let back = match kind {
                // The last message of the window is released `d` after it was measured,
                // up to one message period (camera: 67 ms) before the window's end.
                FaultKind::Delay(d) => 8.0 + d - 0.07,
                _ => 8.0,
            };
            assert!(
                (back - 1e-6..back + 0.5).contains(&cleared),
                "{what}: cleared at {cleared}"
            );
            held_safe_between(&out, entered, cleared);
            assert_eq!(
                out.outcome,
                Outcome::Success,
                "{what}: {:?}",
                out.failure_detail
            );
        }
    }
}

#[test]
fn the_payload_switch_is_watched_while_the_step_reads_it() {
    // The transport of the indoor pickup starts at about 44 s and reads the switch.
    let out = with_fault(
        "pickup-indoor",
        FaultSpec {
            stream: Stream::Payload,
            start_s: 46.0,
            duration_s: 2.0,
            fault: FaultKind::Drop,
        },
    );
    let entered = out
        .events
        .iter()
        .find(|e| e.kind == "failsafe_entered")
        .expect("the switch's silence trips the failsafe");
    assert!(
        entered.detail.starts_with("payload stale"),
        "{}",
        entered.detail
    );
    assert!((entered.time_s - 46.5).abs() <= 0.05, "{}", entered.time_s);
    assert!(event_time(&out, "failsafe_cleared").is_some());
    assert_eq!(out.outcome, Outcome::Success, "{:?}", out.failure_detail);
    // Before the pickup reads the switch, its silence is not a failure.
    let early = with_fault(
        "pickup-indoor",
        FaultSpec {
            stream: Stream::Payload,
            start_s: 2.0,
            duration_s: 5.0,
            fault: FaultKind::Drop,
        },
    );
    assert!(event_time(&early, "failsafe_entered").is_none());
}

#[test]
fn a_stream_that_does_not_come_back_fails_the_step_by_name() {
    let out = with_fault(
        "visual-step-y",
        fault(Stream::PoseFix, FaultKind::Drop, 30.0),
    );
    assert_eq!(out.outcome, Outcome::Failure);
    assert_eq!(out.failure_reason, Some(FailureReason::StepFailed));
    let detail = out.failure_detail.clone().unwrap();
    assert!(
        detail.contains("failsafe: the pose_fix stream was stale"),
        "{detail}"
    );
    // It waited `recover_within_s` (5 s) in the safe state after tripping at 6 s.
    let failed = event_time(&out, "step_failed").unwrap();
    assert!((failed - 11.0).abs() <= 0.05, "{failed}");
}

#[test]
fn a_noise_burst_on_the_fix_is_not_a_failsafe_but_moves_the_vehicle() {
    let clean = with_fault(
        "visual-step-y",
        fault(Stream::PoseFix, FaultKind::Noise(0.0), 3.0),
    );
    let noisy = with_fault(
        "visual-step-y",
        fault(Stream::PoseFix, FaultKind::Noise(0.05), 3.0),
    );
    assert!(event_time(&noisy, "failsafe_entered").is_none());
    let spread = |o: &Ran| {
        o.rows
            .iter()
            .filter(|r| (5.0..8.0).contains(&r.time_s))
            .map(|r| (r.pose_estimate[1] - r.pose[1]).abs())
            .fold(0.0, f64::max)
    };
    assert!(
        spread(&noisy) > 3.0 * spread(&clean),
        "{} vs {}",
        spread(&noisy),
        spread(&clean)
    );
}

#[test]
fn the_fault_mission_recovers_from_its_faults() {
    // On the ideal twin: in the calibrated one the retried settle meets a limit cycle
    // (RESULTS.md), which is not what this test is about.
    let spec =
        on_ideal_twin(SimMission::load(&missions_dir().join("pickup-indoor-faults.yaml")).unwrap());
    let out = run_sim(&spec, None);
    assert_eq!(out.outcome, Outcome::Success, "{:?}", out.failure_detail);
    let count = |kind: &str| out.events.iter().filter(|e| e.kind == kind).count();
    // The pose-fix dropout is ridden out; the camera outage outlasts the recovery time, fails
    // the settle step once, and its retry, still held, settles once the camera is back.
    assert_eq!(count("failsafe_entered"), 2, "{:#?}", out.events);
    assert_eq!(count("failsafe_cleared"), 2, "{:#?}", out.events);
    let failed = out.events.iter().find(|e| e.kind == "step_failed").unwrap();
    assert!(
        failed.detail.contains("the camera stream"),
        "{}",
        failed.detail
    );
    assert_eq!(count("retry"), 1);
    let settle = out.steps.iter().find(|s| s.name == "settle").unwrap();
    assert_eq!(settle.retries, 1);
    // The settle is scored on its retry, the run that settled: its settling times fall
    // inside that run (not before it, from the failed run's samples), and its errors are the
    // retry's rows' errors.
    let retry_start = out
        .events
        .iter()
        .filter(|e| e.kind == "step_started" && e.step.as_deref() == Some("settle"))
        .nth(1)
        .unwrap()
        .time_s;
    let retry_end = out
        .events
        .iter()
        .find(|e| e.kind == "step_done" && e.step.as_deref() == Some("settle"))
        .unwrap()
        .time_s;
    let m = settle.metrics.settle.expect("settle metrics");
    for t in m.settling_time_s.to_array() {
        let t = t.expect("settled on every axis");
        assert!(t >= 0.0 && t <= retry_end - retry_start, "{m:?}");
    }
    let errors: Vec<[f64; 3]> = out
        .rows
        .iter()
        .filter(|r| r.step == "settle" && r.time_s > retry_start + 1e-9)
        .filter_map(|r| r.target_error_body)
        .collect();
    // y: the wanted offset across is zero.
    let mae_y = errors.iter().map(|e| e[1].abs()).sum::<f64>() / errors.len() as f64;
    assert!(
        (m.mae.y_m - mae_y).abs() < 1e-12,
        "{} vs {mae_y}",
        m.mae.y_m
    );
}
