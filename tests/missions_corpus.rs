//! Bad mission files and the messages `quadboat check` and `quadboat run` give for them.
//!
//! Every `tests/data/missions/invalid-*.yaml` holds one mistake and starts with a header
//! `# expect: <fragment> @ <line>`: the message must name the file, point at that 1-based
//! line (`file:line:`) and contain the fragment. Every `valid-*.yaml` must pass `check`.

use crate::support::quadboat;
use std::path::{Path, PathBuf};
use std::process::Output;

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/missions")
}

fn missions_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("missions")
}

/// The corpus files whose names start with `prefix`, sorted.
fn corpus(prefix: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(corpus_dir())
        .expect("tests/data/missions exists")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy();
            name.starts_with(prefix) && name.ends_with(".yaml")
        })
        .collect();
    files.sort();
    files
}

fn file_name(path: &Path) -> String {
    path.file_name().unwrap().to_string_lossy().into_owned()
}

/// What an invalid file's header expects of the message.
#[derive(Debug)]
struct Expect {
    fragment: String,
    line: usize,
}

/// Reads `# expect: <fragment> @ <line>` from the first line of `path`.
fn expect_header(path: &Path) -> Expect {
    let text = std::fs::read_to_string(path).unwrap();
    let name = file_name(path);
    let first = text.lines().next().unwrap_or_default();
    let body = first
        .strip_prefix("# expect: ")
        .unwrap_or_else(|| panic!("{name}: first line is not `# expect: ...`: {first:?}"));
    let (fragment, line) = body
        .rsplit_once(" @ ")
        .unwrap_or_else(|| panic!("{name}: no ` @ <line>` in {first:?}"));
    let line: usize = line
        .trim()
        .parse()
        .unwrap_or_else(|_| panic!("{name}: line {line:?} is not a number"));
    let lines = text.lines().count();
    assert!(
        (2..=lines).contains(&line),
        "{name}: expected line {line} is not a line of the mission (2..={lines})"
    );
    let fragment = fragment.trim().to_string();
    assert!(!fragment.is_empty(), "{name}: empty fragment");
    Expect { fragment, line }
}

#[test]
fn the_corpus_is_complete() {
    let invalid = corpus("invalid-");
    assert!(invalid.len() >= 18, "{} invalid files", invalid.len());
    assert!(corpus("valid-").len() >= 2);
    for path in &invalid {
        expect_header(path);
    }
}

#[test]
fn check_rejects_every_invalid_file_at_its_line() {
    let mut failures = Vec::new();
    for path in corpus("invalid-") {
        let name = file_name(&path);
        let expect = expect_header(&path);
        let out = quadboat(&["check", path.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        let location = format!("{name}:{}:", expect.line);
        let mut problems = Vec::new();
        if out.status.code() != Some(2) {
            problems.push(format!("exit status {:?}, not 2", out.status.code()));
        }
        if !err.contains(&location) {
            problems.push(format!("no {location:?}"));
        }
        if !err.contains(&expect.fragment) {
            problems.push(format!("no {:?}", expect.fragment));
        }
        if !problems.is_empty() {
            failures.push(format!("{name}: {}\n  stderr: {err}", problems.join(", ")));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn check_accepts_every_valid_file() {
    for path in corpus("valid-") {
        let name = file_name(&path);
        let out = quadboat(&["check", path.to_str().unwrap()]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains(&format!("{name}: ok")), "{name}: {text}");
    }
}

#[test]
fn run_on_an_invalid_file_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    for path in corpus("invalid-") {
        let name = file_name(&path);
        let out_dir = dir.path().join(name.trim_end_matches(".yaml"));
        let out = quadboat(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
            "--quiet",
        ]);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(&name), "{name}: {err}");
        assert!(
            !out_dir.exists(),
            "{name}: {} was created",
            out_dir.display()
        );
    }
}

fn run_mission(mission: &str, out_dir: &Path) -> Output {
    let path = missions_dir().join(mission);
    quadboat(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--quiet",
    ])
}

fn read_summary(out_dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out_dir.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

#[test]
fn a_failing_mission_exits_1_with_its_reason() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("crossbar-fail");
    let out = run_mission("crossbar-fail.yaml", &out_dir);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = read_summary(&out_dir);
    assert_eq!(summary["outcome"], "failure", "{summary}");
    assert_eq!(summary["failure_reason"], "collision", "{summary}");
}

#[test]
fn a_successful_mission_exits_0_and_writes_its_report() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("crossbar");
    let out = run_mission("crossbar.yaml", &out_dir);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for file in [
        "summary.json",
        "telemetry.csv",
        "events.jsonl",
        "top_view.png",
        "top_view.svg",
        "errors.png",
        "errors.svg",
        "effort.png",
        "effort.svg",
    ] {
        let meta = std::fs::metadata(out_dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(meta.len() > 0, "{file} is empty");
    }
    let summary = read_summary(&out_dir);
    for key in [
        "mission",
        "outcome",
        "failure_reason",
        "duration_s",
        "steps",
        "metrics",
    ] {
        assert!(summary.get(key).is_some(), "no {key:?} in {summary}");
    }
    assert_eq!(summary["mission"], "crossbar");
    assert_eq!(summary["outcome"], "success");
    assert!(summary["failure_reason"].is_null(), "{summary}");
    assert!(summary["duration_s"].as_f64().is_some_and(|d| d > 0.0));
    let steps = summary["steps"].as_array().expect("steps is a list");
    let names: Vec<&str> = steps.iter().filter_map(|s| s["name"].as_str()).collect();
    assert_eq!(names, ["reshape", "through"], "{summary}");
    for step in steps {
        for key in ["name", "kind", "outcome", "duration_s", "retries"] {
            assert!(step.get(key).is_some(), "no {key:?} in step {step}");
        }
        assert_eq!(step["outcome"], "success", "{step}");
    }
    assert_eq!(steps[0]["kind"], "posture");
    assert_eq!(steps[1]["kind"], "approach");
}
