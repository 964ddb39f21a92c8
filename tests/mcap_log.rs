//! `run.mcap`, read back with the Python `mcap` reader (`tests/read_mcap.py`, an
//! implementation independent of the Rust writer): its channels and Foxglove schema names,
//! one message per telemetry row and per rendered frame, time order, the decoded poses
//! against `telemetry.csv`, identical bytes for identical runs, and the frame-rate setting.

use crate::support::{quadboat, venv_python};
use quadboat::sim::scenario::{run_mission_recording, SimMission};
use quadboat::telemetry::Discard;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

const MISSION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/missions/pickup-indoor.yaml");

/// `quadboat run` of the indoor pickup (rendered perception) into `out`, with `extra` args.
fn run_into(out: &Path, extra: &[&str]) {
    let mut args = vec!["run", MISSION, "--quiet", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = quadboat(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// What `tests/read_mcap.py` makes of `file`.
fn read_back(file: &Path) -> Value {
    let o = Command::new(venv_python())
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/read_mcap.py"))
        .arg(file)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// `telemetry.csv` as rows of named cells.
fn csv_rows(dir: &Path) -> Vec<csv::StringRecord> {
    let mut r = csv::Reader::from_path(dir.join("telemetry.csv")).unwrap();
    r.records().map(Result::unwrap).collect()
}

fn cell(row: &csv::StringRecord, header: &csv::StringRecord, name: &str) -> f64 {
    let i = header.iter().position(|h| h == name).unwrap();
    row[i].parse().unwrap()
}

fn header(dir: &Path) -> csv::StringRecord {
    csv::Reader::from_path(dir.join("telemetry.csv"))
        .unwrap()
        .headers()
        .unwrap()
        .clone()
}

/// The exposure times (ns) of the whole frames the same run renders, counted in process.
fn rendered_frame_times_ns() -> Vec<u64> {
    let file = SimMission::load(Path::new(MISSION)).unwrap();
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/missions"));
    let mut times = Vec::new();
    run_mission_recording(
        &file,
        &dir,
        None,
        &mut Discard,
        |_| {},
        |f| times.push(f.time.0),
    )
    .unwrap();
    times
}

fn as_u64s(v: &Value, column: usize) -> Vec<u64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|m| m[column].as_u64().unwrap())
        .collect()
}

/// The CSV writes six decimals: a value read back from it is within half a unit of the
/// sixth decimal of the exact one (plus the rounding of parsing the decimal, far below).
const CSV_TOLERANCE: f64 = 0.5e-6 + 1e-12;

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

#[test]
fn run_mcap_has_the_foxglove_topics_one_message_per_row_and_the_csv_poses() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    run_into(&out, &[]);
    let m = read_back(&out.join("run.mcap"));
    let rows = csv_rows(&out);
    let head = header(&out);
    let n = rows.len() as u64;
    assert!(n > 1000, "a whole mission: {n} rows");
    let detections = rows
        .iter()
        .filter(|r| cell(r, &head, "tag_detected") == 1.0)
        .count() as u64;
    let frames = rendered_frame_times_ns();
    assert!(!frames.is_empty() && detections > 0);
    let events = std::fs::read_to_string(out.join("events.jsonl"))
        .unwrap()
        .lines()
        .count() as u64;
    let want: [(&str, &str, u64); 10] = [
        ("/tf", "foxglove.FrameTransforms", n),
        ("/body/pose", "foxglove.PoseInFrame", n),
        ("/body/pose_estimate", "foxglove.PoseInFrame", n),
        ("/commands", "quadboat.Commands", n),
        ("/errors", "quadboat.Errors", n),
        ("/scene", "foxglove.SceneUpdate", 1),
        ("/camera/calibration", "foxglove.CameraCalibration", 1),
        (
            "/camera/image/compressed",
            "foxglove.CompressedImage",
            frames
                .len()
                .div_ceil(quadboat::telemetry::mcap_log::DEFAULT_FRAMES_EVERY) as u64,
        ),
        (
            "/camera/annotations",
            "foxglove.ImageAnnotations",
            detections,
        ),
        ("/events", "foxglove.Log", events),
    ];
    let channels = m["channels"].as_object().unwrap();
    assert_eq!(channels.len(), want.len(), "{channels:?}");
    for (topic, schema, count) in want {
        let c = &channels[topic];
        assert_eq!(c["schema"], schema, "{topic}");
        assert_eq!(c["schema_encoding"], "jsonschema", "{topic}");
        assert_eq!(c["message_encoding"], "json", "{topic}");
        assert_eq!(c["count"], count, "{topic}");
    }
    assert_eq!(
        m["in_order"], true,
        "log times non-decreasing, publish = log"
    );
    // Every row's pose, in /body/pose and in /tf, equals its telemetry.csv row, at its time.
    for key in ["poses", "tf_body"] {
        let poses = m[key].as_array().unwrap();
        for (row, p) in rows.iter().zip(poses) {
            let time_ns = (cell(row, &head, "time_s") * 1e9).round() as u64;
            assert_eq!(p[0].as_u64().unwrap(), time_ns, "{key}");
            let got = [0, 1, 2].map(|i| p[i + 1].as_f64().unwrap());
            assert!(
                (got[0] - cell(row, &head, "x_m")).abs() <= CSV_TOLERANCE,
                "{key} {p}"
            );
            assert!(
                (got[1] - cell(row, &head, "y_m")).abs() <= CSV_TOLERANCE,
                "{key} {p}"
            );
            let psi = cell(row, &head, "psi_rad");
            assert!(angle_diff(got[2], psi) <= CSV_TOLERANCE, "{key} {p}");
        }
    }
    // The plottable commands and errors are the rows' values.
    let u = m["commands_u_mps"].as_array().unwrap();
    let ex = m["errors_x_m"].as_array().unwrap();
    for (i, row) in rows.iter().enumerate() {
        let cmd = cell(row, &head, "cmd_u_mps");
        assert!((u[i].as_f64().unwrap() - cmd).abs() <= CSV_TOLERANCE);
        let i_err = head.iter().position(|h| h == "err_x_m").unwrap();
        match ex[i].as_f64() {
            Some(x) => assert!((x - row[i_err].parse::<f64>().unwrap()).abs() <= CSV_TOLERANCE),
            None => assert!(row[i_err].is_empty(), "row {i}"),
        }
    }
    // Frames: stamped with their exposure, JPEG, every third one the run renders (the
    // default of --mcap-frames-every).
    let images = &m["images"];
    let every = quadboat::telemetry::mcap_log::DEFAULT_FRAMES_EVERY;
    let written: Vec<u64> = frames.iter().copied().step_by(every).collect();
    assert_eq!(as_u64s(images, 1), written);
    assert!(images.as_array().unwrap().iter().all(|i| i[2] == true));
    let logged = as_u64s(images, 0);
    assert!(logged
        .iter()
        .zip(&frames)
        .all(|(log, exposure)| log >= exposure));
    // Sightings: a four-corner outline, exposed before the tick that processed it.
    let annotations = m["annotations"].as_array().unwrap();
    assert!(annotations.iter().all(|a| a[2] == 4));
    assert!(annotations
        .iter()
        .all(|a| a[1].as_u64().unwrap() <= a[0].as_u64().unwrap()));
    assert_eq!(
        m["tf_children"],
        serde_json::json!(["base_link", "camera", "target/buoy"])
    );
    assert_eq!(m["scene_ids"], serde_json::json!(["pool", "shore", "buoy"]));
}

#[test]
fn the_same_run_writes_the_same_mcap_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_into(&a, &[]);
    run_into(&b, &[]);
    let (a, b) = (
        std::fs::read(a.join("run.mcap")).unwrap(),
        std::fs::read(b.join("run.mcap")).unwrap(),
    );
    assert!(a.len() > 1_000_000, "frames in it: {} bytes", a.len());
    assert!(
        a == b,
        "run.mcap differs between two runs of one mission and seed"
    );
}

#[test]
fn mcap_frames_every_keeps_every_nth_frame_and_rejects_zero() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("every1");
    run_into(&out, &["--mcap-frames-every", "1"]);
    let m = read_back(&out.join("run.mcap"));
    assert_eq!(as_u64s(&m["images"], 1), rendered_frame_times_ns());
    let zero = tmp.path().join("zero");
    let o = quadboat(&[
        "run",
        MISSION,
        "--quiet",
        "--mcap-frames-every",
        "0",
        "--out",
        zero.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--mcap-frames-every") && err.contains(">= 1"),
        "{err}"
    );
    assert!(!zero.exists(), "nothing written for a bad setting");
}
