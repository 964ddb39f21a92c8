//! `quadboat eval rerun`: a failed trial of the outdoor campaign rerun alone reproduces its
//! record byte for byte and its kept run report; the resolved mission it writes runs alone to
//! the same report; a record that differs, a changed campaign and a trial outside the
//! campaign are reported.

use crate::support::quadboat;
use quadboat::eval::runner::{read_trials, TRIALS_FILE};
use std::path::{Path, PathBuf};
use std::process::Output;

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn text(out: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn status(out: &Output, code: i32) {
    let (stdout, stderr) = text(out);
    assert_eq!(
        out.status.code(),
        Some(code),
        "stdout: {stdout}\nstderr: {stderr}"
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn bytes(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Six trials of the outdoor campaign with their runs kept, into `dir`.
fn outdoor_campaign(dir: &Path) {
    let campaign = repo("campaigns/outdoor-pickup.yaml");
    let out = quadboat(&[
        "eval",
        s(&campaign),
        "--trials",
        "6",
        "--keep-runs",
        "--out",
        s(dir),
        "--quiet",
    ]);
    status(&out, 0);
}

#[test]
fn a_failed_outdoor_trial_rerun_alone_reproduces_its_record_and_its_report() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("outdoor");
    outdoor_campaign(&dir);
    let records = read_trials(&dir.join(TRIALS_FILE), false).unwrap();
    let failed = records
        .iter()
        .find(|r| !r.success())
        .expect("the outdoor campaign's first six trials hold a failure to rerun");
    let name = format!("p{}-t{}", failed.point, failed.index);
    let out = quadboat(&[
        "eval",
        "rerun",
        s(&dir),
        "--trial",
        &failed.index.to_string(),
    ]);
    status(&out, 0);
    let (stdout, _) = text(&out);
    assert!(stdout.contains("byte for byte"), "{stdout}");
    assert!(stdout.contains("Failure after"), "{stdout}");

    // The recorded line itself, read here independently of the rerun's own comparison.
    let line = std::fs::read_to_string(dir.join(TRIALS_FILE))
        .unwrap()
        .lines()
        .find(|l| l.contains(&format!("\"index\":{},", failed.index)))
        .unwrap()
        .to_string();
    assert!(stdout.contains(&format!(
        "trials.jsonl:{} ",
        std::fs::read_to_string(dir.join(TRIALS_FILE))
            .unwrap()
            .lines()
            .position(|l| l == line)
            .unwrap()
            + 1
    )));

    let rerun = dir.join("reruns").join(&name);
    let kept = dir.join("runs").join(&name);
    for f in [
        "summary.json",
        "telemetry.csv",
        "events.jsonl",
        "mission.yaml",
    ] {
        assert_eq!(bytes(&rerun.join(f)), bytes(&kept.join(f)), "{f}");
    }

    // The resolved mission is a mission of its own: `run` gives the trial's report again.
    let alone = tmp.path().join("alone");
    let out = quadboat(&[
        "run",
        s(&rerun.join("mission.yaml")),
        "--out",
        s(&alone),
        "--quiet",
    ]);
    status(&out, 1);
    for f in ["summary.json", "telemetry.csv", "events.jsonl"] {
        assert_eq!(bytes(&alone.join(f)), bytes(&kept.join(f)), "{f}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&String::from_utf8(bytes(&alone.join("summary.json"))).unwrap())
            .unwrap();
    assert_eq!(summary["seed"].as_u64(), Some(failed.seed));
    assert_eq!(summary["duration_s"].as_f64(), Some(failed.duration_s));

    // An edited record no longer matches: the rerun says where, and exits 1.
    let original = std::fs::read_to_string(dir.join(TRIALS_FILE)).unwrap();
    let edited_line = line.replacen(
        &format!("\"duration_s\":{}", failed.duration_s),
        &format!("\"duration_s\":{}", failed.duration_s + 1.0),
        1,
    );
    assert_ne!(edited_line, line, "the record names its duration");
    std::fs::write(
        dir.join(TRIALS_FILE),
        original.replacen(&line, &edited_line, 1),
    )
    .unwrap();
    let again = tmp.path().join("again");
    let out = quadboat(&[
        "eval",
        "rerun",
        s(&dir),
        "--trial",
        &name,
        "--out",
        s(&again),
    ]);
    status(&out, 1);
    let (stdout, _) = text(&out);
    assert!(stdout.contains("DIFFERS from"), "{stdout}");
    assert!(stdout.contains("duration_s"), "{stdout}");
}

#[test]
fn a_changed_campaign_or_a_trial_outside_it_is_refused_before_running() {
    let tmp = tempfile::tempdir().unwrap();
    let campaign = tmp.path().join("campaign.yaml");
    let original = std::fs::read_to_string(repo("tests/data/campaigns/valid-short.yaml"))
        .unwrap()
        .replace(
            "mission: ",
            &format!(
                "mission: {}/tests/data/campaigns/",
                env!("CARGO_MANIFEST_DIR")
            ),
        );
    std::fs::write(&campaign, &original).unwrap();
    let dir = tmp.path().join("out");
    let out = quadboat(&[
        "eval",
        s(&campaign),
        "--trials",
        "2",
        "--out",
        s(&dir),
        "--quiet",
    ]);
    status(&out, 0);

    let rerun = |trial: &str| {
        quadboat(&[
            "eval",
            "rerun",
            s(&dir),
            "--trial",
            trial,
            "--out",
            s(&tmp.path().join(format!("r-{trial}"))),
        ])
    };
    let refused = |out: &Output, fragment: &str| {
        status(out, 2);
        let (_, stderr) = text(out);
        assert!(stderr.contains(fragment), "`{fragment}` not in: {stderr}");
    };
    refused(&rerun("1"), "name the trial as p<point>-t<index>");
    refused(&rerun("p9-t0"), "not point 9");
    refused(
        &rerun("p0-t2"),
        "runs 2 trials per point (0 to 1), not trial 2",
    );
    refused(&rerun("x"), "is not a trial");
    status(&rerun("p1-t1"), 0);

    std::fs::write(&campaign, original.replace("seed: ", "seed: 1")).unwrap();
    let changed = quadboat(&[
        "eval",
        "rerun",
        s(&dir),
        "--trial",
        "p1-t1",
        "--out",
        s(&tmp.path().join("changed")),
    ]);
    refused(&changed, "now has hash");
    assert!(!tmp.path().join("changed").exists());
    assert!(!tmp.path().join("r-p9-t0").exists());
}
