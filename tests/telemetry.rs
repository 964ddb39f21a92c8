//! Telemetry: the recorder's files, the error statistics against hand values and brute force,
//! and the plots (valid files, requested size, identical bytes, pixels where the path is).

use std::collections::HashMap;
use std::fs;
use std::path::Path;

use proptest::prelude::*;
use quadboat::telemetry::plot::{
    plot_effort_sized, plot_errors_sized, plot_joints_sized, plot_top_view_sized, PATH_COLOR,
    POOL_COLOR,
};
use quadboat::telemetry::stats::{mean_absolute, quantile};
use quadboat::telemetry::{
    control_effort, plot_effort, plot_errors, plot_joints, plot_top_view, settling_time_s,
    tracking_stats, write_json, ErrorStats, Event, EventKind, PlotSize, RunRecorder, Scene,
    StatsError, TelemetryRow, WriteError, TELEMETRY_COLUMNS,
};

fn row(time_s: f64, pose: [f64; 3], reference: Option<[f64; 3]>) -> TelemetryRow {
    TelemetryRow {
        time_s,
        step: "track".into(),
        pose,
        pose_estimate: pose,
        reference,
        error_body: None,
        velocity: [0.06, 0.0, 0.0],
        velocity_command: [0.06, 0.0, 0.0],
        thrust_n: [1.0, -2.0, 0.5, 0.25],
        duty_pct: [7.5, 7.0, 7.6, 7.55],
        joints_rad: [[0.1, 0.2, 0.3, 0.4]; 4],
        tag_detected: false,
        target_tracked: false,
        target_error_body: None,
        leg_end_m: None,
        leg_end_reference_m: None,
    }
}

/// A varied run: a circle of radius 1 m at 0.06 m/s with a reference ahead of it, legs
/// swinging, thrusts changing sign.
fn run_rows(n: usize) -> Vec<TelemetryRow> {
    (0..n)
        .map(|k| {
            let t = k as f64 * 0.02;
            let a = 0.06 * t;
            let mut r = row(
                t,
                [3.0 + a.cos(), 3.0 + a.sin(), a + 0.5 * std::f64::consts::PI],
                Some([
                    3.0 + 1.01 * a.cos(),
                    3.0 + 1.01 * a.sin(),
                    a + 0.5 * std::f64::consts::PI + 0.01 * (3.0 * t).sin(),
                ]),
            );
            r.thrust_n = [
                (0.7 * t).sin(),
                (0.5 * t).cos(),
                -0.3,
                0.2 * (0.1 * t).sin(),
            ];
            for (leg, joints) in r.joints_rad.iter_mut().enumerate() {
                for (j, q) in joints.iter_mut().enumerate() {
                    *q = 0.2 * (0.3 * t + leg as f64 + 0.5 * j as f64).sin();
                }
            }
            r.tag_detected = k % 3 == 0;
            r.target_tracked = k % 2 == 0;
            r.target_error_body = r.target_tracked.then_some([0.5, -0.25, 0.125]);
            r
        })
        .collect()
}

fn event(time_s: f64, kind: EventKind) -> Event {
    Event {
        time_s,
        kind,
        step: Some("track".into()),
        detail: format!("at {time_s} s"),
    }
}

// ---------------------------------------------------------------------------------------
// Recorder

#[test]
fn csv_has_unit_header_and_round_trips_the_rows() {
    let dir = tempfile::tempdir().unwrap();
    let rows = run_rows(50);
    let mut rec = RunRecorder::create(dir.path()).unwrap();
    for r in &rows {
        rec.record(r.clone()).unwrap();
    }
    let mut no_ref = row(1.0, [1.0, 2.0, 3.0], None);
    no_ref.step = "step, with \"quotes\"".into();
    rec.record(no_ref.clone()).unwrap();
    rec.finish().unwrap();
    assert_eq!(rec.rows().len(), 51);
    assert_eq!(rec.rows()[50], no_ref);

    let mut reader = csv::Reader::from_path(dir.path().join("telemetry.csv")).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header, TELEMETRY_COLUMNS);
    let expected_start = ["time_s", "step", "x_m", "y_m", "psi_rad", "est_x_m"];
    assert_eq!(&header[..6], expected_start);
    for name in [
        "ref_x_m",
        "u_mps",
        "r_radps",
        "cmd_u_mps",
        "thrust4_n",
        "duty1_pct",
    ] {
        assert!(header.iter().any(|h| h == name), "{name} missing");
    }
    assert_eq!(header[28], "leg1_hee_rad");
    assert_eq!(header[43], "leg4_aee_rad");
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();

    let records: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(records.len(), 51);
    for (r, rec) in rows.iter().zip(&records) {
        let num = |name: &str| rec[col(name)].parse::<f64>().unwrap();
        // Six decimals: every number comes back within half a unit of the last place.
        let close = |a: f64, b: f64| (a - b).abs() <= 5.0e-7;
        assert!(close(num("time_s"), r.time_s));
        assert!(close(num("y_m"), r.pose[1]));
        assert!(close(num("ref_psi_rad"), r.reference.unwrap()[2]));
        assert!(close(num("thrust2_n"), r.thrust_n[1]));
        assert!(close(num("duty4_pct"), r.duty_pct[3]));
        assert!(close(num("leg3_kfe_rad"), r.joints_rad[2][2]));
        assert_eq!(
            &rec[col("tag_detected")],
            if r.tag_detected { "1" } else { "0" }
        );
        assert_eq!(rec[col("err_x_m")].is_empty(), r.error_body.is_none());
        assert_eq!(
            rec[col("target_ey_m")].is_empty(),
            r.target_error_body.is_none()
        );
        // Fixed format, not shortest round-trip: 0.5 is written "0.500000".
        assert_eq!(
            rec[col("target_ex_m")].len(),
            if r.target_tracked { 8 } else { 0 }
        );
    }
    let last = &records[50];
    assert_eq!(&last[col("step")], "step, with \"quotes\"");
    assert!(last[col("ref_x_m")].is_empty() && last[col("ref_psi_rad")].is_empty());
    assert_eq!(&last[col("x_m")], "1.000000");
}

#[test]
fn events_are_on_disk_as_soon_as_written() {
    let dir = tempfile::tempdir().unwrap();
    let mut rec = RunRecorder::create(dir.path()).unwrap();
    rec.event(event(0.0, EventKind::StepStarted)).unwrap();
    rec.event(event(2.5, EventKind::Collision)).unwrap();
    // No finish: the lines must already be in the file.
    let text = fs::read_to_string(dir.path().join("events.jsonl")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2);
    assert!(text.ends_with('\n'));
    let second: serde_json::Value = serde_json::from_str(lines[1]).unwrap();
    assert_eq!(second["kind"], "collision");
    assert_eq!(second["time_s"], 2.5);
    assert_eq!(second["step"], "track");
    assert_eq!(rec.events().len(), 2);
}

#[test]
fn dropping_the_recorder_flushes_the_rows() {
    let dir = tempfile::tempdir().unwrap();
    {
        let mut rec = RunRecorder::create(dir.path().join("nested/run")).unwrap();
        for r in run_rows(10) {
            rec.record(r).unwrap();
        }
    }
    let text = fs::read_to_string(dir.path().join("nested/run/telemetry.csv")).unwrap();
    assert_eq!(text.lines().count(), 11);
    assert!(text.ends_with('\n') && !text.contains('\r'));
}

fn record_run(dir: &Path) -> (Vec<u8>, Vec<u8>) {
    let mut rec = RunRecorder::create(dir).unwrap();
    for (k, r) in run_rows(200).into_iter().enumerate() {
        if k % 50 == 0 {
            rec.event(event(r.time_s, EventKind::StepDone)).unwrap();
        }
        rec.record(r).unwrap();
    }
    rec.finish().unwrap();
    (
        fs::read(dir.join("telemetry.csv")).unwrap(),
        fs::read(dir.join("events.jsonl")).unwrap(),
    )
}

#[test]
fn identical_input_gives_identical_bytes() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let (csv_a, ev_a) = record_run(a.path());
    let (csv_b, ev_b) = record_run(b.path());
    assert_eq!(csv_a, csv_b);
    assert_eq!(ev_a, ev_b);
    assert_eq!(ev_a.iter().filter(|&&c| c == b'\n').count(), 4);
}

#[test]
fn errors_name_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("not-a-dir");
    fs::write(&blocker, "x").unwrap();
    let err = RunRecorder::create(&blocker).unwrap_err();
    assert!(matches!(err, WriteError::CreateDir { .. }));
    assert!(err.to_string().contains("not-a-dir"), "{err}");
    let err = write_json(&blocker, "summary.json", &1).unwrap_err();
    assert!(err.to_string().contains("not-a-dir"), "{err}");
}

#[test]
fn json_is_pretty_sorted_and_newline_terminated() {
    #[derive(serde::Serialize)]
    struct Summary {
        zeta: f64,
        alpha: HashMap<String, u32>,
    }
    let alpha: HashMap<String, u32> = (0..20).map(|k| (format!("k{k:02}"), k)).collect();
    let s = Summary { zeta: 0.25, alpha };
    let dir = tempfile::tempdir().unwrap();
    let path = write_json(dir.path(), "summary.json", &s).unwrap();
    let text = fs::read_to_string(&path).unwrap();
    assert!(text.ends_with("}\n"));
    assert!(text.contains("\n  \"alpha\": {\n    \"k00\": 0,"));
    // Keys sorted: alpha before zeta, and the HashMap's keys in order.
    assert!(text.find("\"alpha\"").unwrap() < text.find("\"zeta\"").unwrap());
    let keys: Vec<usize> = (0..20)
        .map(|k| text.find(&format!("\"k{k:02}\"")).unwrap())
        .collect();
    assert!(keys.windows(2).all(|w| w[0] < w[1]));
    let back: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(back["zeta"], 0.25);
    assert_eq!(back["alpha"]["k17"], 17);
}

// ---------------------------------------------------------------------------------------
// Statistics

#[test]
fn error_stats_match_hand_computed_values() {
    // Sorted [1, 2, 3, 4, 10]: mean 4; squared deviations 9 + 4 + 1 + 0 + 36 = 50, so the
    // sample SD is sqrt(50 / 4); type-7 quartiles at h = 1 and h = 3 are 2 and 4.
    let s = ErrorStats::from_samples("e", &[10.0, 3.0, 1.0, 4.0, 2.0]).unwrap();
    assert_eq!(s.mean, 4.0);
    assert!((s.sd - 12.5f64.sqrt()).abs() < 1e-15);
    assert_eq!(
        (s.min, s.median, s.max, s.iqr, s.count),
        (1.0, 3.0, 10.0, 2.0, 5)
    );
    // Even count, interpolated: [0, 1, 5, 6, 8, 9]: h = 1.25 -> 1 + 0.25 * 4 = 2;
    // median at h = 2.5 -> 5.5; h = 3.75 -> 6 + 0.75 * 2 = 7.5; IQR 5.5.
    let s = ErrorStats::from_samples("e", &[9.0, 0.0, 8.0, 1.0, 6.0, 5.0]).unwrap();
    assert_eq!((s.median, s.iqr), (5.5, 5.5));
}

/// The k-th smallest sample (0-based) by counting, without sorting.
fn order_statistic(v: &[f64], k: usize) -> f64 {
    *v.iter()
        .find(|&&x| {
            let below = v.iter().filter(|&&y| y < x).count();
            let at_most = v.iter().filter(|&&y| y <= x).count();
            below <= k && k < at_most
        })
        .unwrap()
}

/// Type-7 quantile from its definition over order statistics found by counting.
fn brute_quantile(v: &[f64], p: f64) -> f64 {
    let h = (v.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(v.len() - 1);
    let (a, b) = (order_statistic(v, lo), order_statistic(v, hi));
    a + (h - lo as f64) * (b - a)
}

proptest! {
    #[test]
    fn error_stats_agree_with_brute_force(
        v in prop::collection::vec(-100.0f64..100.0, 1..60),
        p in 0.0f64..=1.0,
    ) {
        let s = ErrorStats::from_samples("e", &v).unwrap();
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        prop_assert!((s.mean - mean).abs() <= 1e-9);
        // SD from the one-pass formula (sum x^2 - n mean^2) / (n - 1).
        if v.len() > 1 {
            let var = (v.iter().map(|x| x * x).sum::<f64>() - n * mean * mean) / (n - 1.0);
            prop_assert!((s.sd * s.sd - var).abs() <= 1e-7 * (1.0 + var));
        }
        prop_assert_eq!(s.min, v.iter().copied().fold(f64::INFINITY, f64::min));
        prop_assert_eq!(s.max, v.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        prop_assert!((s.median - brute_quantile(&v, 0.5)).abs() <= 1e-9);
        let iqr = brute_quantile(&v, 0.75) - brute_quantile(&v, 0.25);
        prop_assert!((s.iqr - iqr).abs() <= 1e-9);
        prop_assert!((quantile(&v, p).unwrap() - brute_quantile(&v, p)).abs() <= 1e-9);
    }
}

#[test]
fn tracking_stats_measure_distance_and_signed_wrapped_heading() {
    // Reference 0.02 m radially outside the pose; heading error alternating +0.03 / -0.01,
    // and one pair straddling +-pi: psi = pi - 0.01, psi_d = -pi + 0.01 gives -0.02.
    let mut rows = Vec::new();
    for k in 0..100 {
        let a = 0.1 * f64::from(k);
        let dpsi = if k % 2 == 0 { 0.03 } else { -0.01 };
        rows.push(row(
            f64::from(k),
            [a.cos(), a.sin(), a],
            Some([1.02 * a.cos(), 1.02 * a.sin(), a - dpsi]),
        ));
        rows.push(row(f64::from(k) + 0.5, [0.0, 0.0, 0.0], None));
    }
    let pi = std::f64::consts::PI;
    rows.push(row(
        200.0,
        [0.0, 0.0, pi - 0.01],
        Some([0.0, 0.02, -pi + 0.01]),
    ));
    let s = tracking_stats(&rows).unwrap();
    let d = s.distance_error_m;
    assert_eq!(d.count, 101);
    assert!((d.mean - 0.02).abs() < 1e-12 && d.sd < 1e-12 && (d.max - 0.02).abs() < 1e-12);
    let h = s.heading_error_rad;
    assert_eq!(h.count, 101);
    assert!((h.min + 0.02).abs() < 1e-9, "wrapped min {}", h.min);
    assert!((h.max - 0.03).abs() < 1e-12);
    let mean = (50.0 * 0.03 - 50.0 * 0.01 - 0.02) / 101.0;
    assert!((h.mean - mean).abs() < 1e-12);
    let mae = (50.0 * 0.03 + 50.0 * 0.01 + 0.02) / 101.0;
    assert!((s.heading_mae_rad - mae).abs() < 1e-12);
    assert!((s.distance_mae_m - d.mean).abs() < 1e-15);
    // 50 at -0.01 plus one at -0.02 below the median, 50 at +0.03 above.
    assert!((h.median + 0.01).abs() < 1e-12);

    let no_reference = [row(0.0, [0.0; 3], None)];
    assert!(matches!(
        tracking_stats(&no_reference),
        Err(StatsError::Empty { .. })
    ));
    assert_eq!(mean_absolute(&[-1.0, 3.0]), Ok(2.0));
}

#[test]
fn control_effort_is_the_sum_of_squared_thrusts() {
    let mut r = row(0.0, [0.0; 3], None);
    r.thrust_n = [1.0, -2.0, 3.0, -4.0];
    assert_eq!(
        control_effort(&[r.clone(), row(0.1, [0.0; 3], None)]),
        [30.0, 5.3125]
    );
}

#[test]
fn settling_time_of_an_exponential_decay() {
    // e(t) = exp(-t) enters |e| <= 0.05 at t = ln 20 = 2.9957 s; sampled every 10 ms the
    // first sample inside is t = 3.00 s.
    let t: Vec<f64> = (0..1000).map(|k| f64::from(k) * 0.01).collect();
    let e: Vec<f64> = t.iter().map(|t| (-t).exp()).collect();
    let ts = settling_time_s(&t, &e, 0.05, 1.0).unwrap().unwrap();
    assert!((ts - 3.0).abs() < 1e-9, "{ts}");
    assert!(ts >= 20f64.ln() && ts - 20f64.ln() < 0.01);
    // Tolerance never met.
    assert_eq!(settling_time_s(&t, &e, 1e-6, 0.0), Ok(None));
}

#[test]
fn settling_needs_the_dwell_or_the_end() {
    let t: Vec<f64> = (0..10).map(f64::from).collect();
    // In band at 2..3 (2 s stretch, leaves at 4), 5..7 (3 s, leaves at 8), and 9 to the end.
    let e = [1.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    assert_eq!(settling_time_s(&t, &e, 0.5, 1.0), Ok(Some(2.0)));
    assert_eq!(settling_time_s(&t, &e, 0.5, 2.0), Ok(Some(5.0)));
    // A 3 s dwell is longer than any stretch that ends inside the run: the last one counts.
    assert_eq!(settling_time_s(&t, &e, 0.5, 3.0), Ok(Some(9.0)));
    assert_eq!(settling_time_s(&t, &e, 0.5, f64::INFINITY), Ok(Some(9.0)));
    let negative = [1.0, -0.2, 0.3, -0.4];
    assert_eq!(
        settling_time_s(&t[..4], &negative, 0.5, f64::INFINITY),
        Ok(Some(1.0))
    );
}

/// Settling time from its definition: the first `i` such that every later sample within
/// `dwell` of `t_i` is in the band and either the band holds to the end or a sample at least
/// `dwell` after `t_i` is reached while still in band.
fn brute_settling(t: &[f64], e: &[f64], tol: f64, dwell: f64) -> Option<f64> {
    (0..t.len()).find_map(|i| {
        if e[i].abs() > tol {
            return None;
        }
        let run_end = (i..t.len()).find(|&j| e[j].abs() > tol).unwrap_or(t.len());
        let to_end = run_end == t.len();
        let long_enough = (i..run_end).any(|j| t[j] - t[i] >= dwell);
        (to_end || long_enough).then_some(t[i])
    })
}

proptest! {
    #[test]
    fn settling_time_agrees_with_its_definition(
        e in prop::collection::vec(-2.0f64..2.0, 1..80),
        tol in 0.0f64..1.5,
        dwell in 0.0f64..0.5,
    ) {
        let t: Vec<f64> = (0..e.len()).map(|k| k as f64 * 0.02).collect();
        prop_assert_eq!(settling_time_s(&t, &e, tol, dwell).unwrap(), brute_settling(&t, &e, tol, dwell));
    }
}

// ---------------------------------------------------------------------------------------
// Plots

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];

fn check_files(dir: &Path, stem: &str, size: PlotSize) -> (Vec<u8>, Vec<u8>) {
    let png = fs::read(dir.join(format!("{stem}.png"))).unwrap();
    assert_eq!(png[..8], PNG_SIGNATURE, "{stem}.png signature");
    let img = image::load_from_memory_with_format(&png, image::ImageFormat::Png).unwrap();
    assert_eq!((img.width(), img.height()), (size.width_px, size.height_px));
    let svg = fs::read(dir.join(format!("{stem}.svg"))).unwrap();
    let text = std::str::from_utf8(&svg).unwrap();
    let root = text.find("<svg").expect("an <svg root");
    assert!(text[..root].trim().is_empty() || text[..root].trim_start().starts_with("<?xml"));
    let open_tag = &text[root..root + text[root..].find('>').unwrap()];
    assert!(
        open_tag.contains(&format!("width=\"{}\"", size.width_px)),
        "{open_tag}"
    );
    assert!(
        open_tag.contains(&format!("height=\"{}\"", size.height_px)),
        "{open_tag}"
    );
    assert!(text.trim_end().ends_with("</svg>"));
    assert!(text.contains("<text"), "{stem}.svg has labels");
    (png, svg)
}

fn pool_scene() -> Scene {
    Scene {
        pool: Some([0.0, 0.0, 6.0, 6.0]),
        polygons: vec![(
            "crossbar".into(),
            vec![[4.0, 0.5], [4.5, 0.5], [4.5, 1.0], [4.0, 1.0]],
        )],
        discs: vec![("target".into(), [1.0, 5.0], 0.2)],
        footprint: Vec::new(),
    }
}

fn all_plots(dir: &Path, rows: &[TelemetryRow], size: PlotSize) {
    plot_top_view_sized(dir, &pool_scene(), rows, &[], size).unwrap();
    plot_errors_sized(dir, rows, size).unwrap();
    plot_effort_sized(dir, rows, size).unwrap();
    plot_joints_sized(dir, rows, size).unwrap();
}

#[test]
fn plots_are_valid_sized_and_reproducible() {
    let rows = run_rows(600);
    let size = PlotSize {
        width_px: 640,
        height_px: 480,
    };
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    all_plots(a.path(), &rows, size);
    all_plots(b.path(), &rows, size);
    for stem in ["top_view", "errors", "effort", "joints"] {
        let first = check_files(a.path(), stem, size);
        let second = check_files(b.path(), stem, size);
        assert!(first == second, "{stem} differs between two runs");
    }
}

#[test]
fn default_size_plots_of_a_long_run() {
    // 120 s at 50 Hz, the longest run a mission writes.
    let rows = run_rows(6000);
    let dir = tempfile::tempdir().unwrap();
    let start = std::time::Instant::now();
    let files = [
        plot_top_view(dir.path(), &pool_scene(), &rows, &[]).unwrap(),
        plot_errors(dir.path(), &rows).unwrap(),
        plot_effort(dir.path(), &rows).unwrap(),
        plot_joints(dir.path(), &rows).unwrap(),
    ];
    eprintln!("four plots of 6000 rows: {:?}", start.elapsed());
    for f in &files {
        let stem = f.png.file_stem().unwrap().to_str().unwrap();
        check_files(dir.path(), stem, PlotSize::default());
        assert_eq!(f.svg, dir.path().join(format!("{stem}.svg")));
    }
}

/// Bounding box `(x0, y0, x1, y1)` of the long straight lines of exactly this colour: the
/// columns and rows holding at least `min_run` such pixels (the legend's short sample of the
/// same colour stays below it).
fn wall_bbox(img: &image::RgbImage, c: [u8; 3], min_run: u32) -> (u32, u32, u32, u32) {
    let mut cols = vec![0u32; img.width() as usize];
    let mut rows = vec![0u32; img.height() as usize];
    for (x, y, p) in img.enumerate_pixels() {
        if p.0 == c {
            cols[x as usize] += 1;
            rows[y as usize] += 1;
        }
    }
    let long = |v: &[u32]| -> Vec<u32> {
        (0..v.len() as u32)
            .filter(|&i| v[i as usize] >= min_run)
            .collect()
    };
    let (xs, ys) = (long(&cols), long(&rows));
    assert!(!xs.is_empty() && !ys.is_empty(), "no walls of colour {c:?}");
    (xs[0], ys[0], *xs.last().unwrap(), *ys.last().unwrap())
}

/// Rows of column `x` strictly between rows `top` and `bottom` whose pixel is the path
/// colour (outside the pool, the black axis line and ticks share it).
fn path_rows_at(img: &image::RgbImage, x: u32, top: u32, bottom: u32) -> Vec<u32> {
    (top + 1..bottom)
        .filter(|&y| img.get_pixel(x, y).0 == PATH_COLOR)
        .collect()
}

fn straight_path(y_m: f64) -> Vec<TelemetryRow> {
    (0..=100)
        .map(|k| row(f64::from(k), [0.5 + 0.05 * f64::from(k), y_m, 0.0], None))
        .collect()
}

#[test]
fn top_view_puts_the_path_where_it_is() {
    // A wide image: equal axis scales must still draw the 6 m x 6 m pool as a square.
    let size = PlotSize {
        width_px: 900,
        height_px: 600,
    };
    let scene = Scene {
        pool: Some([0.0, 0.0, 6.0, 6.0]),
        ..Scene::default()
    };
    for (y_m, frac_from_top) in [(3.0, 0.5), (1.5, 0.75), (5.0, 1.0 / 6.0)] {
        let dir = tempfile::tempdir().unwrap();
        plot_top_view_sized(dir.path(), &scene, &straight_path(y_m), &[], size).unwrap();
        let img = image::open(dir.path().join("top_view.png"))
            .unwrap()
            .to_rgb8();
        let (x0, y0, x1, y1) = wall_bbox(&img, POOL_COLOR, 100);
        let (w, h) = (f64::from(x1 - x0), f64::from(y1 - y0));
        assert!((w - h).abs() <= 2.0, "pool drawn {w} x {h} px");
        assert!(
            h > 0.7 * f64::from(size.height_px),
            "pool fills the plot: {h} px"
        );
        // Column at x = 1.5 m, a quarter of the way in from the west wall (clear of legend).
        let x = x0 + ((x1 - x0) as f64 * 0.25).round() as u32;
        let hits = path_rows_at(&img, x, y0, y1);
        assert!(!hits.is_empty(), "no path pixels at column {x}");
        let expected = f64::from(y0) + frac_from_top * h;
        for y in &hits {
            assert!(
                (f64::from(*y) - expected).abs() <= 3.0,
                "path at row {y}, expected near {expected} for y = {y_m} m"
            );
        }
        // Path pixels only where the path runs: none west of it (x < 0.5 m).
        let west = x0 + ((x1 - x0) as f64 * 0.5 / 6.0 * 0.5).round() as u32;
        assert!(path_rows_at(&img, west, y0, y1).is_empty());
    }
}

#[test]
fn bad_sizes_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let tiny = PlotSize {
        width_px: 20,
        height_px: 20,
    };
    assert!(plot_errors_sized(dir.path(), &run_rows(5), tiny).is_err());
    assert!(!dir.path().join("errors.png").exists());
}

#[test]
fn empty_runs_still_plot() {
    let dir = tempfile::tempdir().unwrap();
    let size = PlotSize {
        width_px: 400,
        height_px: 300,
    };
    all_plots(dir.path(), &[], size);
    plot_top_view_sized(dir.path(), &Scene::default(), &[], &[], size).unwrap();
    check_files(dir.path(), "top_view", size);
    check_files(dir.path(), "joints", size);
}

/// Runs a shipped mission into a temporary folder and returns it.
fn run_shipped(name: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let mission = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("missions/{name}.yaml"));
    let out = crate::support::quadboat(&[
        "run",
        mission.to_str().unwrap(),
        "--out",
        dir.path().join("run").to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

/// The `<text>` contents of an SVG file.
fn svg_texts(path: &Path) -> Vec<String> {
    let svg = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            t.split_once('>')
                .and_then(|(_, rest)| rest.split_once("</text>"))
        })
        .map(|(inner, _)| inner.trim().to_string())
        .collect()
}

/// The per-experiment figures: a visual step has its camera errors (tolerance band, settling
/// mark) and detection trace, each time plot labels the steps, the top view of a small step
/// zooms with the arena inset and labels start and target; a crossbar crash marks its
/// collision; a leg circle plots its leg end, whose telemetry columns give the summary's
/// leg-end error.
#[test]
fn each_experiment_draws_its_own_figures() {
    let step = run_shipped("visual-step-x");
    let run = step.path().join("run");
    for stem in ["camera_errors", "detection", "top_view", "errors", "effort"] {
        assert!(run.join(format!("{stem}.svg")).is_file(), "{stem}");
        assert!(run.join(format!("{stem}.png")).is_file(), "{stem}");
    }
    let camera = svg_texts(&run.join("camera_errors.svg"));
    assert!(camera.iter().any(|t| t == "tolerance"), "{camera:?}");
    assert!(
        camera.iter().any(|t| t.starts_with("settled ")),
        "{camera:?}"
    );
    assert!(
        camera.iter().any(|t| t == "servo"),
        "step label: {camera:?}"
    );
    let top = svg_texts(&run.join("top_view.svg"));
    assert!(top.iter().any(|t| t.contains("zoomed")), "{top:?}");
    assert!(top.iter().any(|t| t == "start"), "{top:?}");
    assert!(top.iter().any(|t| t.starts_with("target ")), "{top:?}");

    let pickup = run_shipped("pickup-indoor");
    let errors = svg_texts(&pickup.path().join("run/effort.svg"));
    for name in ["approach", "settle", "pickup", "transport"] {
        assert!(
            errors.iter().any(|t| t == name),
            "{name} not labelled: {errors:?}"
        );
    }

    let crash = run_shipped("crossbar-fail");
    let top = svg_texts(&crash.path().join("run/top_view.svg"));
    assert!(top.iter().any(|t| t == "collision"), "{top:?}");

    let leg = run_shipped("leg-circle-x0z0");
    let run = leg.path().join("run");
    assert!(run.join("leg_end.svg").is_file());
    let csv = std::fs::read_to_string(run.join("telemetry.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| {
        header
            .iter()
            .position(|h| *h == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let (end, reference) = (col("leg_end_x_m"), col("leg_ref_x_m"));
    let errors: Vec<f64> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| !f[end].is_empty())
        .map(|f| {
            (0..3)
                .map(|k| {
                    f[end + k].parse::<f64>().unwrap() - f[reference + k].parse::<f64>().unwrap()
                })
                .map(|d| d * d)
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    let step = summary["steps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["metrics"]["leg_tracking_error_m"].is_object())
        .expect("a leg_track step");
    let mean = step["metrics"]["leg_tracking_error_m"]["mean"]
        .as_f64()
        .unwrap();
    let from_csv = errors.iter().sum::<f64>() / errors.len() as f64;
    // Six decimals per coordinate: each distance within sqrt(3) * 5e-7 m of the true one.
    assert!(
        (mean - from_csv).abs() <= 1e-6,
        "{mean} vs {from_csv} over {} rows",
        errors.len()
    );
}
