//! `report.html` of a run and of a campaign: its numbers against `summary.json` and the other
//! data files, every plot inline, escaped text, the same bytes for the same run, and the page
//! in headless Chromium (every plot drawn with a size, no console error, no request made), with
//! a screenshot kept under the tests' target/tmp folder.

use crate::support::{quadboat, venv_python};
use quadboat::report::html::escape;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ok(out: &Output) {
    assert_eq!(
        out.status.code().map(|c| c <= 1),
        Some(true),
        "stdout: {}\nstderr: {}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&read(path)).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A fresh folder `name` under the tests' target/tmp: kept after the test for its outputs.
fn kept_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("report-html")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.parent().unwrap()).unwrap();
    dir
}

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Runs `mission` into `dir`; a failed mission (exit 1) still writes its report.
fn run(mission: &Path, dir: &Path) {
    ok(&quadboat(&[
        "run",
        mission.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
    ]));
}

/// The SVG files in `dir`, sorted.
fn svg_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
        .collect();
    v.sort();
    v
}

/// Every SVG file of `dir` is inline in `page`, one figure each.
fn assert_every_plot_inline(dir: &Path, page: &str) {
    let svgs = svg_files(dir);
    assert!(!svgs.is_empty(), "no plots in {}", dir.display());
    assert_eq!(page.matches("<figure class=\"plot\">").count(), svgs.len());
    for svg in &svgs {
        let text = read(svg);
        let element = &text[text.find("<svg").unwrap()..];
        assert!(
            page.contains(element.trim_end()),
            "{} is not inline",
            svg.display()
        );
    }
}

/// Loads `page` in headless Chromium: no console error, no request, `plots` figures each
/// drawn with a nonzero size. Keeps a screenshot at `shot` (of the whole page, or of the
/// window when not `whole`), whose path it prints. Returns what the page check reported.
fn load_in_chromium(page: &Path, shot: &Path, plots: usize, whole: bool) -> Value {
    let out = Command::new(venv_python())
        .arg(repo("tests/browser/check_page.py"))
        .arg(page)
        .arg(shot)
        .args((!whole).then_some("--viewport"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "the page check failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["errors"], Value::Array(vec![]), "console errors: {v}");
    assert_eq!(v["requests"], Value::Array(vec![]), "requests made: {v}");
    let figures = v["plots"].as_array().unwrap();
    assert_eq!(figures.len(), plots, "{v}");
    for f in figures {
        assert!(
            f["width"].as_f64().unwrap() > 0.0 && f["height"].as_f64().unwrap() > 0.0,
            "a plot without a size: {f}"
        );
    }
    assert!(std::fs::metadata(shot).unwrap().len() > 0);
    println!("screenshot of {}: {}", page.display(), shot.display());
    v
}

#[test]
fn a_run_report_shows_its_summary_plots_and_events_and_is_reproducible() {
    let mission = repo("missions/pickup-indoor.yaml");
    let (a, b) = (kept_dir("run-a"), kept_dir("run-b"));
    run(&mission, &a);
    run(&mission, &b);
    let page = read(&a.join("report.html"));
    assert!(
        page == read(&b.join("report.html")),
        "report.html differs between two runs of the same seed"
    );
    let summary = json(&a.join("summary.json"));
    assert!(page.contains("<h1>Run of mission pickup-indoor</h1>"));
    assert!(page.contains(&format!(
        "quadboat {}, seed {}",
        quadboat::VERSION_LINE,
        summary["seed"]
    )));
    assert!(page.contains(&format!(
        "<tr><td>outcome</td><td>{}</td></tr>",
        summary["outcome"].as_str().unwrap()
    )));
    let steps = summary["steps"].as_array().unwrap();
    let mut settled = 0;
    for s in steps {
        let row = format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.1}</td>\
             <td>{}</td>",
            s["name"].as_str().unwrap(),
            s["kind"].as_str().unwrap(),
            s["outcome"].as_str().unwrap(),
            s["duration_s"].as_f64().unwrap(),
            s["retries"]
        );
        assert!(page.contains(&row), "no row {row}");
        let settle = &s["metrics"]["settle"];
        if settle.is_null() {
            continue;
        }
        for (name, unit) in [("x", "m"), ("y", "m"), ("psi", "rad")] {
            let mae = settle["mae"][format!("{name}_{unit}")].as_f64().unwrap();
            let time = settle["settling_time_s"][name]
                .as_f64()
                .map_or("not settled".to_string(), |t| format!("{t:.2}"));
            let row = format!(
                "<tr><td>{}</td><td>{name}</td><td>{mae:.4} {unit}</td>\
                 <td>{time}</td></tr>",
                s["name"].as_str().unwrap()
            );
            assert!(page.contains(&row), "no row {row}");
            settled += 1;
        }
    }
    assert_eq!(settled, 3, "pickup-indoor has one settle step");
    let events = read(&a.join("events.jsonl"));
    assert!(events.lines().count() > 3);
    for line in events.lines() {
        let e: Value = serde_json::from_str(line).unwrap();
        let row = format!(
            "<tr><td>{:.3}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            e["time_s"].as_f64().unwrap(),
            e["kind"].as_str().unwrap(),
            escape(e["step"].as_str().unwrap_or_default()),
            escape(e["detail"].as_str().unwrap())
        );
        assert!(page.contains(&row), "no event row {row}");
    }
    assert_every_plot_inline(&a, &page);
    // Self-contained: nothing is fetched, no script runs.
    for outside in ["<script", "<link", "src=", "@import", "url("] {
        assert!(!page.contains(outside), "the page holds {outside}");
    }
}

#[test]
fn a_run_report_loads_in_chromium_with_every_plot_drawn() {
    let dir = kept_dir("run-visual-step-x");
    run(&repo("missions/visual-step-x.yaml"), &dir);
    let plots = svg_files(&dir).len();
    let v = load_in_chromium(
        &dir.join("report.html"),
        &dir.with_extension("png"),
        plots,
        true,
    );
    assert_eq!(v["title"], "Run of mission visual-step-x");
}

#[test]
fn text_in_a_run_report_is_escaped() {
    let dir = kept_dir("run-escaped");
    let base = read(&repo("tests/data/campaigns/short-approach.yaml"));
    let mission = base
        .replace("name: short-approach", "name: 'boat <b> & \"q\"'")
        .replace("name: approach", "name: 'go <i>'");
    assert_ne!(mission, base);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("mission.yaml");
    std::fs::write(&file, mission).unwrap();
    run(&file, &dir.join("out"));
    let page = read(&dir.join("out/report.html"));
    assert!(page.contains("<title>Run of mission boat &lt;b&gt; &amp; &quot;q&quot;</title>"));
    assert!(page.contains("<td>go &lt;i&gt;</td>"));
    assert!(
        !page.contains("<b>") && !page.contains("<i>"),
        "unescaped text"
    );
}

/// The campaign `tests/data/campaigns/valid-short.yaml` renamed `name` into `dir`.
fn campaign_named(dir: &Path, name: &str) -> PathBuf {
    let text = read(&repo("tests/data/campaigns/valid-short.yaml"))
        .replace("name: short", &format!("name: '{name}'"))
        .replace(
            "mission: short-approach.yaml",
            &format!(
                "mission: {}",
                repo("tests/data/campaigns/short-approach.yaml").display()
            ),
        );
    std::fs::create_dir_all(dir).unwrap();
    let file = dir.join("campaign.yaml");
    std::fs::write(&file, text).unwrap();
    file
}

#[test]
fn a_campaign_report_shows_its_parameters_points_and_causes_and_loads_in_chromium() {
    let dir = kept_dir("campaign");
    let file = campaign_named(&dir, "short <c> & d");
    let out = dir.join("out");
    ok(&quadboat(&[
        "eval",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--trials",
        "3",
        "--quiet",
    ]));
    let page = read(&out.join("report.html"));
    let md = read(&out.join("report.md"));
    let summary = json(&out.join("summary.json"));
    let meta = json(&out.join("meta.json"));
    assert!(page.contains("<h1>Campaign short &lt;c&gt; &amp; d</h1>"));
    for text in [&page, &md] {
        assert!(text.contains(&format!(
            "campaign hash {}; quadboat {}",
            meta["campaign_hash"].as_str().unwrap(),
            quadboat::VERSION_LINE
        )));
    }
    // The varied parameters, drawn and swept.
    for (path, by) in [
        ("start_x_m", "uniform on [1.8, 2.7]"),
        (
            "start_yaw_deg",
            "normal, mean 0, sd 5, truncated to [-10, 10]",
        ),
        ("current_speed_mps", "choice of 0.0, 0.02 weighted 3, 1"),
        ("steps[0].approach.speed_mps", "sweep over 0.1, 0.25"),
    ] {
        assert!(page.contains(&format!("<tr><td>{path}</td>")), "{path}");
        assert!(
            page.contains(&format!("<td>{}</td></tr>", escape(by))),
            "{by}"
        );
        assert!(md.contains(&format!(" | {by} |")), "{by}");
    }
    // Each sweep point's numbers as summary.json has them, and its failures by cause.
    let points = summary["sweep"]["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    let pct = |v: &Value| format!("{:.1} %", 100.0 * v.as_f64().unwrap());
    for p in points {
        let cells = [
            p["values"]["steps[0].approach.speed_mps"].to_string(),
            p["trials"].to_string(),
            p["successes"].to_string(),
            pct(&p["success_rate"]),
            format!(
                "{:.1}-{:.1} %",
                100.0 * p["ci95"][0].as_f64().unwrap(),
                100.0 * p["ci95"][1].as_f64().unwrap()
            ),
        ];
        let html: String = cells.iter().map(|c| format!("<td>{c}</td>")).collect();
        assert!(page.contains(&format!("<tr>{html}")), "no point row {html}");
        assert!(md.contains(&format!("| {} |", cells.join(" | "))));
        let timeouts = p["failures"]["step_timeout"].as_u64().unwrap_or(0);
        if timeouts > 0 {
            let cause = format!("step_timeout (approach) {timeouts}</td></tr>");
            assert!(page.contains(&cause), "no cause {cause}");
        }
    }
    let pooled = format!(
        "<tr><td>all, pooled over the 2 sweep points</td><td>{}</td>",
        summary["trials"]
    );
    assert!(page.contains(&pooled), "{pooled}");
    assert!(md.contains("| all, pooled over the 2 sweep points |"));
    assert_every_plot_inline(&out, &page);
    // The trials behind each point are on the success plot.
    let curve = read(&out.join("success_rate.svg"));
    assert!(curve.contains("n = 3 per point"), "{curve}");
    let v = load_in_chromium(
        &out.join("report.html"),
        &dir.join("campaign.png"),
        svg_files(&out).len(),
        true,
    );
    assert_eq!(v["title"], "Campaign short <c> & d");
}

/// `trials` synthetic records at each of `points` sweep points: about one in four fails by
/// a timeout of its one step, the others succeed in 3 to 6 s (a fixed linear congruential
/// sequence, so every run writes the same reports).
fn synthetic_records(points: usize, trials: u64) -> Vec<quadboat::eval::record::TrialRecord> {
    use quadboat::eval::record::{StepOutcome, TrialMetrics, TrialRecord, TrialStep};
    use quadboat::mission::runner::{FailureReason, Outcome};
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut records = Vec::new();
    for point in 0..points {
        for index in 0..trials {
            let failed = next() < 0.25;
            let duration_s = if failed { 6.0 } else { 3.0 + 3.0 * next() };
            records.push(TrialRecord {
                point,
                index,
                seed: index,
                parameters: Default::default(),
                outcome: if failed {
                    Outcome::Failure
                } else {
                    Outcome::Success
                },
                failure_reason: failed.then_some(FailureReason::StepTimeout),
                failure_detail: failed.then(|| "step approach: timed out after 6 s".to_string()),
                duration_s,
                steps: vec![TrialStep {
                    name: "approach".into(),
                    outcome: if failed {
                        StepOutcome::Failure
                    } else {
                        StepOutcome::Success
                    },
                    duration_s,
                    retries: 0,
                }],
                metrics: TrialMetrics {
                    mpc_solves: 0,
                    mpc_fallbacks: 0,
                    collisions: 0,
                },
            });
        }
    }
    records
}

/// The short campaign with its sweep replaced by `sweep` (YAML list items).
fn campaign_with_sweep(dir: &Path, sweep: &str) -> quadboat::eval::spec::Campaign {
    let file = campaign_named(dir, "large");
    let text = read(&file);
    let head = &text[..text.find("sweep:").unwrap()];
    let text = format!("{head}sweep:\n{sweep}").replace(
        "  - path: start_x_m\n    uniform: {low: 1.8, high: 2.7}\n",
        "",
    );
    std::fs::write(&file, text).unwrap();
    quadboat::eval::spec::Campaign::load(&file).unwrap()
}

/// A campaign report of 10,000 trials aggregates: under 5 MB, and loaded in Chromium in
/// under 2 s, both as 2 sweep points of 5,000 trials and as a 100 by 100 grid of one trial
/// each (the largest tables). Prints the sizes and times.
#[test]
fn a_campaign_report_of_10000_trials_stays_small_and_loads_fast() {
    let values = |lo: f64, step: f64| -> String {
        let v: Vec<String> = (0..100)
            .map(|k| format!("{:.3}", lo + step * k as f64))
            .collect();
        v.join(", ")
    };
    let cases = [
        (
            "points-2",
            "  - path: steps[0].approach.speed_mps\n    values: [0.1, 0.25]\n".to_string(),
            2,
            5_000,
        ),
        (
            "grid-100x100",
            format!(
                "  - path: start_x_m\n    values: [{}]\n  - path: steps[0].approach.speed_mps\n    \
                 values: [{}]\n",
                values(1.8, 0.009),
                values(0.1, 0.002)
            ),
            10_000,
            1,
        ),
    ];
    for (name, sweep, points, trials) in cases {
        let dir = kept_dir(&format!("campaign-10000-{name}"));
        let campaign = campaign_with_sweep(&dir, &sweep);
        assert_eq!(campaign.sweep_points().len(), points);
        let records = synthetic_records(points, trials);
        assert_eq!(records.len(), 10_000);
        let out = dir.join("out");
        let started = std::time::Instant::now();
        quadboat::eval::report::write_reports(&out, &campaign, &records).unwrap();
        let written = started.elapsed();
        let page = out.join("report.html");
        let bytes = std::fs::metadata(&page).unwrap().len();
        let v = load_in_chromium(&page, &dir.join("page.png"), svg_files(&out).len(), false);
        let load_ms = v["load_ms"].as_f64().unwrap();
        println!(
            "{name}: report.html {bytes} bytes, reports written in {:.3} s, loaded in {load_ms:.0} ms",
            written.as_secs_f64()
        );
        assert!(bytes < 5_000_000, "{name}: {bytes} bytes");
        assert!(load_ms < 2_000.0, "{name}: loaded in {load_ms} ms");
    }
}
