//! Campaigns (`quadboat eval`): the Wilson interval against published values, determinism
//! across job counts, shards and resumption, parameters reaching the mission, and the errors
//! bad campaign files give.

use crate::support::quadboat;
use quadboat::eval::runner::{read_trials, trial_mission, TRIALS_FILE};
use quadboat::eval::sample::trial_seed;
use quadboat::eval::spec::{mission_from_value, Campaign};
use quadboat::eval::stats::{wilson_interval, Z95};
use std::path::{Path, PathBuf};
use std::process::Output;

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/campaigns")
}

fn short_campaign() -> PathBuf {
    corpus_dir().join("valid-short.yaml")
}

fn ok(out: &Output) {
    assert_eq!(
        out.status.code(),
        Some(0),
        "stdout: {}\nstderr: {}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Runs `quadboat eval` on the short campaign into `dir` with extra arguments.
fn eval(dir: &Path, extra: &[&str]) -> Output {
    eval_campaign(&short_campaign(), dir, extra)
}

/// Runs `quadboat eval` on `campaign` into `dir` with extra arguments.
fn eval_campaign(campaign: &Path, dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "eval",
        campaign.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    quadboat(&args)
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Newcombe (1998), "Two-sided confidence intervals for the single proportion: comparison of
/// seven methods", Statistics in Medicine 17:857-872, Table I, method 3 (Wilson score without
/// continuity correction), to the four decimals printed there.
#[test]
fn wilson_matches_newcombe_1998_table_1() {
    let cases = [
        (81, 263, [0.2553, 0.3662]),
        (15, 148, [0.0624, 0.1605]),
        (0, 20, [0.0, 0.1611]),
        (1, 29, [0.0061, 0.1718]),
    ];
    for (k, n, [lo, hi]) in cases {
        let [a, b] = wilson_interval(k, n, Z95);
        assert!(
            (a - lo).abs() < 5e-5 && (b - hi).abs() < 5e-5,
            "{k}/{n}: [{a}, {b}], published [{lo}, {hi}]"
        );
    }
}

/// The interval's bounds are the roots in p of `(k/n - p)^2 = z^2 p (1 - p) / n` (the score
/// test inverted); check them against that quadratic, solved independently.
#[test]
fn wilson_bounds_solve_the_score_equation() {
    for (k, n) in [(7u64, 10u64), (5, 10), (1, 3), (999, 1000), (37, 80)] {
        let (kf, nf) = (k as f64, n as f64);
        let ph = kf / nf;
        let z2 = Z95 * Z95;
        // (1 + z2/n) p^2 - (2 ph + z2/n) p + ph^2 = 0
        let (a, b, c) = (1.0 + z2 / nf, -(2.0 * ph + z2 / nf), ph * ph);
        let disc = (b * b - 4.0 * a * c).sqrt();
        let roots = [(-b - disc) / (2.0 * a), (-b + disc) / (2.0 * a)];
        let got = wilson_interval(k, n, Z95);
        for (g, r) in got.iter().zip(roots) {
            assert!((g - r).abs() < 1e-12, "{k}/{n}: {got:?} vs {roots:?}");
        }
    }
}

#[test]
fn drawn_parameters_reach_the_mission_with_degrees_converted() {
    let campaign = Campaign::load(&short_campaign()).expect("the test campaign loads");
    let points = campaign.sweep_points();
    assert_eq!(points.len(), 2);
    for index in 0..20 {
        let seed = trial_seed(campaign.spec.seed, index);
        let (tree, values) = trial_mission(&campaign, &points[1], seed).unwrap();
        let spec = mission_from_value(&tree).unwrap();
        let x = values["start_x_m"].as_f64().unwrap();
        assert!((1.8..=2.7).contains(&x), "{x}");
        assert_eq!(spec.mission.start.position_m[0], x);
        let yaw_deg = values["start_yaw_deg"].as_f64().unwrap();
        assert!((-10.0..=10.0).contains(&yaw_deg), "{yaw_deg}");
        assert!((spec.mission.start.yaw_rad - yaw_deg.to_radians()).abs() < 1e-15);
        let current = values["current_speed_mps"].as_f64().unwrap();
        assert!(current == 0.0 || current == 0.02, "{current}");
        assert_eq!(spec.scenario.world.environment.current.speed_mps, current);
        let quadboat::mission::spec::StepAction::Approach(a) = &spec.mission.steps[0].action else {
            panic!("step 0 is an approach")
        };
        assert_eq!(a.speed_mps, 0.25);
        // The same trial at the other point draws the same values (common random numbers).
        let (_, other) = trial_mission(&campaign, &points[0], seed).unwrap();
        assert_eq!(other["start_x_m"], values["start_x_m"]);
        assert_eq!(other["steps[0].approach.speed_mps"].as_f64(), Some(0.1));
    }
}

/// Summary and sorted trial records of an output directory.
fn results(dir: &Path) -> (String, Vec<String>) {
    let mut lines: Vec<String> = read(&dir.join(TRIALS_FILE))
        .lines()
        .map(str::to_string)
        .collect();
    lines.sort();
    (read(&dir.join("summary.json")), lines)
}

#[test]
fn jobs_and_shards_give_identical_summaries() {
    let tmp = tempfile::tempdir().unwrap();
    let one = tmp.path().join("one");
    let two = tmp.path().join("two");
    ok(&eval(&one, &["--jobs", "1"]));
    ok(&eval(&two, &["--jobs", "2"]));
    let (s1, t1) = results(&one);
    let (s2, t2) = results(&two);
    assert_eq!(s1, s2, "--jobs 1 and --jobs 2 differ");
    assert_eq!(t1, t2);
    let summary: serde_json::Value = serde_json::from_str(&s1).unwrap();
    assert_eq!(summary["trials"], 8);
    let successes = summary["successes"].as_u64().unwrap();
    let from_lines = t1
        .iter()
        .filter(|l| l.contains("\"outcome\":\"success\""))
        .count();
    assert_eq!(successes as usize, from_lines);
    let expected = wilson_interval(successes, 8, Z95);
    assert_eq!(summary["ci95"][0].as_f64(), Some(expected[0]));
    assert_eq!(summary["sweep"]["points"].as_array().unwrap().len(), 2);

    let a = tmp.path().join("shard0");
    let b = tmp.path().join("shard1");
    ok(&eval(&a, &["--shard", "0/2", "--jobs", "1"]));
    ok(&eval(&b, &["--shard", "1/2", "--jobs", "1"]));
    let na = read_trials(&a.join(TRIALS_FILE), false).unwrap().len();
    let nb = read_trials(&b.join(TRIALS_FILE), false).unwrap().len();
    assert_eq!((na, nb), (4, 4));
    let merged = tmp.path().join("merged");
    ok(&quadboat(&[
        "eval",
        "merge",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]));
    let (sm, tm) = results(&merged);
    assert_eq!(s1, sm, "two shards merged differ from one run");
    assert_eq!(t1, tm);
}

#[test]
fn an_interrupted_campaign_resumed_equals_an_uninterrupted_one() {
    let tmp = tempfile::tempdir().unwrap();
    let full = tmp.path().join("full");
    ok(&eval(&full, &["--jobs", "2"]));
    let (s_full, t_full) = results(&full);

    // Stopped after 2 of 4 trials per point, then resumed.
    let part = tmp.path().join("part");
    ok(&eval(&part, &["--trials", "2"]));
    assert_eq!(
        read_trials(&part.join(TRIALS_FILE), false).unwrap().len(),
        4
    );
    let out = eval(&part, &["--resume"]);
    ok(&out);
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("4 trials run now"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(results(&part), (s_full.clone(), t_full.clone()));

    // Killed while writing: the last line cut in half and three trials missing.
    let killed = tmp.path().join("killed");
    std::fs::create_dir_all(&killed).unwrap();
    for f in ["meta.json", TRIALS_FILE] {
        std::fs::copy(full.join(f), killed.join(f)).unwrap();
    }
    let text = read(&full.join(TRIALS_FILE));
    let lines: Vec<&str> = text.lines().collect();
    let cut = format!(
        "{}\n{}",
        lines[..4].join("\n"),
        &lines[4][..lines[4].len() / 2]
    );
    std::fs::write(killed.join(TRIALS_FILE), cut).unwrap();
    let out = eval(&killed, &["--resume"]);
    ok(&out);
    assert!(String::from_utf8_lossy(&out.stdout).contains("4 trials run now"));
    assert_eq!(results(&killed), (s_full, t_full));
}

#[test]
fn an_output_is_not_overwritten_or_mixed_with_another_campaign() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    ok(&eval(&dir, &["--trials", "1"]));
    let before = read(&dir.join(TRIALS_FILE));
    let out = eval(&dir, &[]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("pass --resume"), "{err}");
    assert_eq!(read(&dir.join(TRIALS_FILE)), before, "results were touched");

    // The same directory resumed under a changed campaign is refused.
    let changed = tmp.path().join("changed.yaml");
    let text = read(&short_campaign()).replace("seed: 3", "seed: 4");
    std::fs::write(&changed, text).unwrap();
    std::fs::copy(
        corpus_dir().join("short-approach.yaml"),
        tmp.path().join("short-approach.yaml"),
    )
    .unwrap();
    let out = quadboat(&[
        "eval",
        changed.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--resume",
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("run into a fresh --out"), "{err}");

    // Nor do outputs of two campaigns merge.
    let other = tmp.path().join("other");
    ok(&quadboat(&[
        "eval",
        changed.to_str().unwrap(),
        "--out",
        other.to_str().unwrap(),
        "--trials",
        "1",
        "--quiet",
    ]));
    let out = quadboat(&[
        "eval",
        "merge",
        dir.to_str().unwrap(),
        other.to_str().unwrap(),
        "--out",
        tmp.path().join("m").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("only outputs of the same campaign merge"),
        "{err}"
    );
}

/// One writer per output folder: while another process holds the folder's lock, `eval` and
/// `eval merge` into it exit 2 naming the holder and write nothing; a merge refuses a shard
/// still being written; once the holder is gone (as when a run is killed) the next run takes
/// the folder over and says whose lock it was.
#[test]
fn an_output_folder_has_one_writer_and_a_dead_writers_lock_is_taken_over() {
    use quadboat::eval::lock::{OutputLock, LOCK_FILE};
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    let held = OutputLock::acquire(&dir).unwrap();
    let out = eval(&dir, &["--trials", "1"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    let pid = format!("pid {}", std::process::id());
    assert!(
        err.contains("being written by another") && err.contains(&pid),
        "{err}"
    );
    assert!(
        !dir.join(TRIALS_FILE).exists(),
        "the refused run wrote trials"
    );

    let shard = tmp.path().join("shard");
    ok(&eval(&shard, &["--trials", "1"]));
    let shard_lock = OutputLock::acquire(&shard).unwrap();
    let merged = tmp.path().join("merged");
    let out = quadboat(&[
        "eval",
        "merge",
        shard.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("being written by another"), "{err}");
    drop(shard_lock);

    // A killed holder leaves its name in the file and no lock (its exit released it).
    drop(held);
    let dead = "pid 4194303 on elsewhere, since 1 s after the Unix epoch";
    std::fs::write(dir.join(LOCK_FILE), format!("{dead}\n")).unwrap();
    let out = eval(&dir, &["--trials", "1"]);
    ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("taken over") && err.contains(dead), "{err}");
    // Released in order at the end: the file is empty and the folder free.
    assert_eq!(read(&dir.join(LOCK_FILE)), "");
    OutputLock::check_free(&dir).unwrap();
}

fn merge(dirs: &[&Path], out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["eval".to_string(), "merge".to_string()];
    args.extend(dirs.iter().map(|d| d.to_str().unwrap().to_string()));
    args.extend(["--out".to_string(), out.to_str().unwrap().to_string()]);
    args.extend(extra.iter().map(|s| s.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    quadboat(&args)
}

fn fails_with(out: &Output, fragments: &[&str]) {
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    for f in fragments {
        assert!(err.contains(f), "`{f}` not in: {err}");
    }
}

/// A merge checks what it is given: two of three shards is refused naming the missing one
/// unless `--partial`, whose summary then counts the missing trials; a shard given twice, or
/// shards of two shardings, are refused; so is a record outside the campaign's trials.
#[test]
fn a_merge_refuses_missing_duplicated_or_foreign_trials() {
    let tmp = tempfile::tempdir().unwrap();
    let shard = |k: &str| {
        let d = tmp.path().join(format!("s{}", k.replace('/', "of")));
        ok(&eval(&d, &["--shard", k, "--jobs", "1"]));
        d
    };
    let (a, b, c) = (shard("0/3"), shard("1/3"), shard("2/3"));
    let out = tmp.path().join("m");
    fails_with(
        &merge(&[&a, &b], &out, &[]),
        &["of the campaign's 8 trials", "2/3", "--partial"],
    );
    assert!(!out.join("summary.json").exists());
    ok(&merge(&[&a, &b], &out, &["--partial"]));
    let summary: serde_json::Value =
        serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    let in_c = read_trials(&c.join(TRIALS_FILE), false).unwrap().len() as u64;
    assert_eq!(summary["partial"]["missing_trials"], in_c);
    assert_eq!(summary["partial"]["missing_shards"][0], "2/3");
    assert_eq!(summary["trials"].as_u64(), Some(8 - in_c));
    assert!(read(&out.join("report.md")).contains("**Partial:**"));
    // All three: complete, and no partial mark.
    let whole = tmp.path().join("whole");
    ok(&merge(&[&a, &b, &c], &whole, &[]));
    let summary: serde_json::Value =
        serde_json::from_str(&read(&whole.join("summary.json"))).unwrap();
    assert_eq!(summary["trials"], 8);
    assert!(summary.get("partial").is_none());

    fails_with(
        &merge(&[&a, &b, &b], &tmp.path().join("d"), &[]),
        &["give each shard once"],
    );
    let half = tmp.path().join("half");
    ok(&eval(&half, &["--shard", "1/2", "--jobs", "1"]));
    fails_with(
        &merge(&[&a, &half], &tmp.path().join("e"), &[]),
        &["one sharding"],
    );

    // A record edited to a trial the campaign does not have.
    let lines = read(&c.join(TRIALS_FILE));
    let first = lines.lines().next().unwrap();
    let forged: serde_json::Value = serde_json::from_str(first).unwrap();
    let mut forged = forged;
    forged["index"] = serde_json::json!(999);
    std::fs::write(c.join(TRIALS_FILE), format!("{lines}{forged}\n")).unwrap();
    fails_with(
        &merge(&[&a, &b, &c], &tmp.path().join("f"), &[]),
        &["trial 999", "outside"],
    );
}

/// Resuming with fewer trials per point than the output holds is refused (it would leave
/// finished trials out of the summary); with more it extends the output, and its meta says so.
#[test]
fn a_resume_with_another_trial_count_extends_or_refuses() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    ok(&eval(&dir, &["--trials", "2"]));
    fails_with(
        &eval(&dir, &["--resume", "--trials", "1"]),
        &["holds 2 trials per point", "--trials 2 or more"],
    );
    ok(&eval(&dir, &["--resume", "--trials", "3"]));
    let meta: serde_json::Value = serde_json::from_str(&read(&dir.join("meta.json"))).unwrap();
    assert_eq!(meta["trials"], 3);
    assert_eq!(read_trials(&dir.join(TRIALS_FILE), false).unwrap().len(), 6);
}

/// `# expect: <fragment> @ <line>` of an invalid campaign file.
fn expectation(path: &Path) -> (String, usize) {
    let text = read(path);
    let first = text.lines().next().unwrap_or_default();
    let rest = first
        .strip_prefix("# expect:")
        .unwrap_or_else(|| panic!("{}: no `# expect:` header", path.display()));
    let (fragment, line) = rest.rsplit_once(" @ ").expect("` @ <line>` in the header");
    (
        fragment.trim().to_string(),
        line.trim().parse().expect("a line number"),
    )
}

#[test]
fn bad_campaign_files_exit_2_naming_file_line_and_fix() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(corpus_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("invalid-")
        })
        .collect();
    files.sort();
    assert!(files.len() >= 15, "{} invalid campaign files", files.len());
    let tmp = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    for path in files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let (fragment, line) = expectation(&path);
        let out_dir = tmp.path().join(&name);
        let out = quadboat(&[
            "eval",
            path.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        let location = format!("{name}:{line}:");
        let mut problems = Vec::new();
        if out.status.code() != Some(2) {
            problems.push(format!("exit {:?}", out.status.code()));
        }
        if !err.contains(&location) {
            problems.push(format!("no {location:?}"));
        }
        if !err.contains(&fragment) {
            problems.push(format!("no {fragment:?}"));
        }
        if out_dir.exists() {
            problems.push("wrote an output directory".into());
        }
        if !problems.is_empty() {
            failures.push(format!("{name}: {}\n  {err}", problems.join(", ")));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn bad_shard_and_resume_arguments_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let out = eval(&tmp.path().join("x"), &["--shard", "2/2"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("counts from 0"));
    let out = quadboat(&["eval", short_campaign().to_str().unwrap(), "--resume"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--resume needs the --out"));
}

#[test]
fn a_draw_the_mission_rejects_stops_the_campaign_keeping_finished_trials() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::copy(
        corpus_dir().join("short-approach.yaml"),
        tmp.path().join("short-approach.yaml"),
    )
    .unwrap();
    // The mean is a valid speed, so the file loads; about half the draws are negative.
    let file = tmp.path().join("negative.yaml");
    std::fs::write(
        &file,
        "name: negative\nmission: short-approach.yaml\ntrials: 6\nseed: 1\nparameters:\n  \
         - path: current_speed_mps\n    normal: {mean: 0.001, sd: 0.05}\n",
    )
    .unwrap();
    let dir = tmp.path().join("out");
    let out = quadboat(&[
        "eval",
        file.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--jobs",
        "1",
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    for needle in [
        "negative.yaml",
        "trial ",
        "current_speed_mps",
        "`min`/`max`",
    ] {
        assert!(err.contains(needle), "no {needle:?} in {err}");
    }
    // Trials before the rejected one are in the file, each with a valid (>= 0) draw.
    let kept = read_trials(&dir.join(TRIALS_FILE), false).unwrap();
    for r in &kept {
        assert!(r.parameters["current_speed_mps"].as_f64().unwrap() >= 0.0);
    }
    let first_bad = (0..6u64)
        .find(|&i| {
            let c = Campaign::load(&file).unwrap();
            let (tree, _) = trial_mission(&c, &[], trial_seed(1, i)).unwrap();
            mission_from_value(&tree).is_err()
        })
        .expect("a negative draw among six");
    assert_eq!(kept.len() as u64, first_bad, "jobs 1 runs trials in order");
}

#[test]
fn keep_runs_writes_each_trials_report_and_the_campaign_report_has_its_tables_and_plots() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    ok(&eval(&dir, &["--trials", "1", "--keep-runs"]));
    let records = read_trials(&dir.join(TRIALS_FILE), false).unwrap();
    assert_eq!(records.len(), 2, "one trial at each of the two points");
    for r in &records {
        let run = dir.join(format!("runs/p{}-t{}", r.point, r.index));
        let s: serde_json::Value = serde_json::from_str(&read(&run.join("summary.json"))).unwrap();
        assert_eq!(s["seed"].as_u64(), Some(r.seed));
        assert_eq!(s["outcome"].as_str(), Some(r.outcome.as_str()));
        assert_eq!(s["duration_s"].as_f64(), Some(r.duration_s));
        assert!(run.join("telemetry.csv").exists());
    }
    let summary: serde_json::Value =
        serde_json::from_str(&read(&dir.join("summary.json"))).unwrap();
    let successes = records.iter().filter(|r| r.success()).count();
    assert_eq!(summary["successes"].as_u64(), Some(successes as u64));
    let report = read(&dir.join("report.md"));
    let rate = format!("{:.1} %", 50.0 * successes as f64);
    assert!(
        report.contains(&format!("| 2 | {successes} | {rate} |")),
        "{report}"
    );
    assert!(
        report.contains(
            "| steps[0].approach.speed_mps | steps[0].approach.speed_mps | sweep over 0.1, 0.25 |"
        ),
        "{report}"
    );
    for stem in ["success_rate"]
        .into_iter()
        .chain((successes > 0).then_some("completion_time"))
        .chain((successes < 2).then_some("failures"))
    {
        for ext in ["png", "svg"] {
            let f = dir.join(format!("{stem}.{ext}"));
            assert!(f.exists(), "{} missing", f.display());
        }
        assert!(report.contains(&format!("({stem}.png)")), "{report}");
    }
}

/// Editing the vehicle file a campaign's mission names changes the campaign: resuming into
/// the old output is refused, as for an edited campaign or mission.
#[test]
fn an_edited_vehicle_file_blocks_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let vehicle = tmp.path().join("vehicle.yaml");
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/quadboat.yaml"),
        &vehicle,
    )
    .unwrap();
    let mission = read(&corpus_dir().join("short-approach.yaml"))
        .replace("seed: 1\n", "seed: 1\nvehicle_file: vehicle.yaml\n");
    assert!(mission.contains("vehicle_file"));
    std::fs::write(tmp.path().join("short-approach.yaml"), mission).unwrap();
    let campaign = tmp.path().join("campaign.yaml");
    std::fs::copy(short_campaign(), &campaign).unwrap();
    let dir = tmp.path().join("out");
    let run = |extra: &[&str]| eval_campaign(&campaign, &dir, extra);
    ok(&run(&["--trials", "1"]));
    // Unchanged, the resume goes on.
    ok(&run(&["--trials", "2", "--resume"]));
    // A heavier body: a different vehicle.
    let text = read(&vehicle);
    let edited = text.replacen("mass_kg: 25", "mass_kg: 26", 1);
    assert_ne!(
        edited, text,
        "the vehicle file names its mass as `mass_kg: 25`"
    );
    std::fs::write(&vehicle, edited).unwrap();
    let out = run(&["--resume"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("run into a fresh --out"), "{err}");
}

/// Shards of a swept campaign resumed with more trials per point keep the trials they ran
/// (trials are numbered index first): each shard's file holds only its own trials, and the
/// merge of the extended shards covers every trial once, as one unsharded run of the same
/// size does (before, the numbering moved with the trial count, so resumed shards ran each
/// other's trials).
#[test]
fn resumed_shards_of_a_sweep_keep_their_trials_and_merge_whole() {
    use quadboat::eval::runner::Shard;
    let tmp = tempfile::tempdir().unwrap();
    let shards: Vec<PathBuf> = (0..2).map(|k| tmp.path().join(format!("s{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        let shard = format!("{k}/2");
        ok(&eval(
            d,
            &["--shard", &shard, "--trials", "2", "--jobs", "1"],
        ));
        ok(&eval(
            d,
            &[
                "--shard", &shard, "--trials", "3", "--resume", "--jobs", "1",
            ],
        ));
    }
    let whole = tmp.path().join("whole");
    ok(&eval(&whole, &["--trials", "3", "--jobs", "1"]));
    let points = read_trials(&whole.join(TRIALS_FILE), false)
        .unwrap()
        .iter()
        .map(|r| r.point)
        .max()
        .unwrap()
        + 1;
    assert!(points > 1, "the short campaign sweeps");
    for (k, d) in shards.iter().enumerate() {
        let shard = Shard {
            index: k as u64,
            count: 2,
        };
        for r in read_trials(&d.join(TRIALS_FILE), false).unwrap() {
            assert!(
                shard.runs(r.point, r.index, points),
                "shard {k} holds trial {} of point {}",
                r.index,
                r.point
            );
        }
    }
    let merged = tmp.path().join("merged");
    ok(&merge(&[&shards[0], &shards[1]], &merged, &[]));
    assert_eq!(results(&merged), results(&whole));
}

/// Off a terminal, a campaign's progress is a line per tenth of its trials (not one per
/// trial), the last naming every trial done; `--quiet` writes none.
#[test]
fn progress_off_a_terminal_is_a_line_per_tenth() {
    let tmp = tempfile::tempdir().unwrap();
    let campaign = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/indoor-pickup.yaml");
    let dir = tmp.path().join("out");
    let started = std::time::Instant::now();
    let out = quadboat(&[
        "eval",
        campaign.to_str().unwrap(),
        "--trials",
        "40",
        "--out",
        dir.to_str().unwrap(),
    ]);
    ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.contains("trials  success"))
        .collect();
    // A tenth is 4 trials; a line is also due every 30 s (a few seconds' run has none).
    let by_time = started.elapsed().as_secs() as usize / 30;
    assert!((10..=10 + by_time).contains(&lines.len()), "{err}");
    let last = lines.last().unwrap().trim_start();
    assert!(last.starts_with("40/40 trials"), "{err}");
    let quiet = eval_campaign(&campaign, &tmp.path().join("quiet"), &["--trials", "4"]);
    ok(&quiet);
    assert_eq!(String::from_utf8_lossy(&quiet.stderr), "");
}
