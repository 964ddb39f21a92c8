//! The `quadboat` binary end to end: outputs, exit statuses and error messages.

use crate::support::{quadboat, quadboat_in};
use std::path::Path;

#[test]
fn vehicle_json_reports_the_envelope_and_reach() {
    let out = quadboat(&["vehicle", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    let fx = v["fully_actuated"]["envelope"]["max_fx_n"]
        .as_f64()
        .unwrap();
    // Four 10 N thrusters at 45 degrees to the surge axis.
    assert!(
        (fx - 40.0 * std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-9,
        "{fx}"
    );
    let fy = v["underactuated"]["envelope"]["max_fy_n"].as_f64().unwrap();
    assert!(fy.abs() < 1e-9, "no sway with the hulls fore-aft: {fy}");
    let reach = v["kinematics"]["reach_at_zero_m"].as_f64().unwrap();
    assert!((reach - 0.352273).abs() < 1e-4, "{reach}");
    let width = v["fully_actuated"]["posture"]["width_y_m"]
        .as_f64()
        .unwrap();
    assert!((width - 1.29).abs() < 2e-3, "{width}");
}

#[test]
fn vehicle_table_names_its_figures() {
    let out = quadboat(&["vehicle"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "body lift (m)",
        "overall width (m)",
        "fully actuated",
        "underactuated",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
}

#[test]
fn bad_vehicle_files_exit_2_with_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "unknown.yaml",
            "mass_kg: 25\nleg:\n  a7_m: 0.1\n",
            "unknown.yaml:3:",
            "a7_m",
        ),
        (
            "range.yaml",
            "thruster:\n  max_forward_n: 0\n",
            "range.yaml:2:3:",
            "thruster.max_forward_n",
        ),
        ("type.yaml", "mass_kg: heavy\n", "type.yaml:1:", "mass_kg"),
        // Physically impossible: accepted before, then diverged in `run`.
        (
            "inertia.yaml",
            "hydro:\n  yaw_inertia_kgm2: 0\n",
            "inertia.yaml:2:3:",
            "hydro.yaw_inertia_kgm2",
        ),
        (
            "damping.yaml",
            "hydro:\n  damping_yaw_lin: -1.0\n",
            "damping.yaml:2:3:",
            "hydro.damping_yaw_lin",
        ),
        (
            "undamped.yaml",
            "hydro:\n  damping_sway_lin: 0\n  damping_sway_quad: 0\n",
            "undamped.yaml:2:3:",
            "some sway damping",
        ),
    ];
    for (name, text, location, field) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let out = quadboat(&["vehicle", "--vehicle", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(location) && err.contains(field),
            "{name}: {err}"
        );
        assert!(out.stdout.is_empty(), "{name}: nothing printed on failure");
    }
    let missing = dir.path().join("absent.yaml");
    let out = quadboat(&["vehicle", "--vehicle", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("absent.yaml"));
}

#[test]
fn version_names_the_cargo_version_and_the_git_commit() {
    let out = quadboat(&["--version"]);
    assert!(out.status.success());
    let line = String::from_utf8(out.stdout).unwrap();
    let prefix = format!("quadboat {} (commit ", env!("CARGO_PKG_VERSION"));
    let commit = line
        .trim_end()
        .strip_prefix(&prefix)
        .and_then(|rest| rest.strip_suffix(')'))
        .unwrap_or_else(|| panic!("{line:?} is not `{prefix}<commit>)`"));
    let hash = commit.strip_suffix("-dirty").unwrap_or(commit);
    // Built from this checkout, the commit is its HEAD; without git it is `unknown`.
    let head = std::process::Command::new("git")
        .args([
            "-C",
            env!("CARGO_MANIFEST_DIR"),
            "rev-parse",
            "--short",
            "HEAD",
        ])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    match head {
        Some(head) => assert_eq!(hash, head, "{line}"),
        None => assert_eq!(commit, "unknown", "{line}"),
    }
}

/// A short mission that names a vehicle file beside it.
const ANYWHERE_MISSION: &str = "\
name: anywhere
seed: 1
vehicle_file: boat.yaml
world:
  boundary: {kind: open_water}
start:
  position_m: [0.0, 0.0]
steps:
  - name: out
    approach: {point_m: [1.0, 0.0], speed_mps: 0.3}
    timeout_s: 60
";

/// The one report folder under `dir`, checked for the report's main files.
fn report_in(dir: &Path) -> std::path::PathBuf {
    let found: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(found.len(), 1, "{found:?}");
    for file in ["summary.json", "telemetry.csv", "events.jsonl"] {
        assert!(
            found[0].join(file).is_file(),
            "{}",
            found[0].join(file).display()
        );
    }
    found[0].clone()
}

/// Runs `quadboat ARGS` from `cwd`, which must succeed.
fn succeeds_in(cwd: &Path, args: &[&str]) {
    let out = quadboat_in(cwd, args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn run_from_any_directory_reads_files_beside_the_mission_and_writes_where_it_is_run() {
    let tmp = tempfile::tempdir().unwrap();
    let mission_dir = tmp.path().join("some/dir");
    std::fs::create_dir_all(&mission_dir).unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/quadboat.yaml");
    std::fs::copy(shipped, mission_dir.join("boat.yaml")).unwrap();
    let mission = mission_dir.join("mission.yaml");
    std::fs::write(&mission, ANYWHERE_MISSION).unwrap();
    // Run from a folder with neither the vehicle file nor the repository's files.
    let cwd = tmp.path().join("elsewhere");
    std::fs::create_dir_all(&cwd).unwrap();

    succeeds_in(&cwd, &["run", "--quiet", mission.to_str().unwrap()]);
    // The default report folder: runs/<mission>-<UTC time> under the current directory.
    let report = report_in(&cwd.join("runs"));
    let name = report.file_name().unwrap().to_string_lossy().into_owned();
    assert!(
        name.starts_with("anywhere-") && name.ends_with('Z'),
        "{name}"
    );

    // A relative mission path and --out, both from the current directory.
    succeeds_in(
        &cwd,
        &[
            "run",
            "--quiet",
            "../some/dir/mission.yaml",
            "--out",
            "report",
        ],
    );
    assert!(cwd.join("report/summary.json").is_file());

    // The vehicle file is looked for beside the mission, not in the current directory.
    std::fs::rename(mission_dir.join("boat.yaml"), cwd.join("boat.yaml")).unwrap();
    let out = quadboat_in(
        &cwd,
        &["run", mission.to_str().unwrap(), "--quiet", "--out", "x"],
    );
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("boat.yaml"), "{err}");
    assert!(!cwd.join("x").exists());
}

#[test]
fn run_without_a_vehicle_uses_the_compiled_in_defaults_from_any_directory() {
    let tmp = tempfile::tempdir().unwrap();
    let mission = tmp.path().join("mission.yaml");
    let text = ANYWHERE_MISSION.replace("vehicle_file: boat.yaml\n", "");
    std::fs::write(&mission, text).unwrap();
    let cwd = tempfile::tempdir().unwrap();
    succeeds_in(cwd.path(), &["run", "--quiet", mission.to_str().unwrap()]);
    report_in(&cwd.path().join("runs"));
}

#[test]
fn eval_from_any_directory_reads_the_mission_and_vehicle_beside_the_campaign() {
    let tmp = tempfile::tempdir().unwrap();
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/campaigns");
    let dir = tmp.path().join("campaign");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(corpus.join("valid-short.yaml"), dir.join("short.yaml")).unwrap();
    let mission = std::fs::read_to_string(corpus.join("short-approach.yaml")).unwrap();
    std::fs::write(
        dir.join("short-approach.yaml"),
        format!("vehicle_file: boat.yaml\n{mission}"),
    )
    .unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/quadboat.yaml");
    std::fs::copy(shipped, dir.join("boat.yaml")).unwrap();
    let cwd = tmp.path().join("elsewhere");
    std::fs::create_dir_all(&cwd).unwrap();

    let args = [
        "eval",
        "../campaign/short.yaml",
        "--trials",
        "1",
        "--out",
        "out",
        "--quiet",
    ];
    succeeds_in(&cwd, &args);
    assert!(cwd.join("out/summary.json").is_file());
}

#[test]
fn worker_and_trial_counts_beyond_their_limits_are_refused_before_any_work() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let campaign = root.join("tests/data/campaigns/valid-short.yaml");
    let dataset = root.join("datasets/indoor-approach");
    let tmp = tempfile::tempdir().unwrap();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let too_many = (quadboat::config::MAX_WORKERS_PER_CORE * cores + 1).to_string();
    let cases: [(&str, Vec<&str>, &str); 4] = [
        ("eval", vec!["--trials", "0"], "`--trials` = 0"),
        (
            "eval",
            vec!["--trials", "100000000000"],
            "`--trials` = 100000000000",
        ),
        ("eval", vec!["--jobs", &too_many], "`--jobs`"),
        ("replay", vec!["--threads", &too_many], "`--threads`"),
    ];
    for (i, (command, extra, fragment)) in cases.iter().enumerate() {
        let out_dir = tmp.path().join(format!("out{i}"));
        let input = if *command == "eval" {
            &campaign
        } else {
            &dataset
        };
        let mut args = vec![
            *command,
            input.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ];
        args.extend(extra.iter().copied());
        let out = quadboat(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(fragment), "{args:?}: {err}");
        assert!(!out_dir.exists(), "{args:?} wrote {}", out_dir.display());
    }
}

/// `detect --camera` reads the `cam0/sensor.yaml` that `record` writes, and gives the same
/// poses as the same calibration written as a ROS camera_info file (it refused the field
/// `sensor_type` before).
#[test]
fn detect_reads_a_datasets_sensor_yaml_like_the_same_camera_info() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let sensor = root.join("datasets/indoor-approach/cam0/sensor.yaml");
    let image = root.join("datasets/indoor-approach/cam0/data/20000000.jpg");
    let tmp = tempfile::tempdir().unwrap();
    let info = tmp.path().join("camera_info.yaml");
    std::fs::write(
        &info,
        "image_width: 640\nimage_height: 480\ncamera_name: cam0\n\
         camera_matrix: {rows: 3, cols: 3, data: [500, 0, 319.5, 0, 500, 239.5, 0, 0, 1]}\n\
         distortion_model: plumb_bob\n\
         distortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}\n",
    )
    .unwrap();
    let detect = |camera: &Path| {
        let out = quadboat(&[
            "detect",
            image.to_str().unwrap(),
            "--camera",
            camera.to_str().unwrap(),
            "--tag-size",
            "0.12",
            "--json",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let from_sensor = detect(&sensor);
    let from_info = detect(&info);
    assert_eq!(from_sensor, from_info);
    let detections = from_sensor[0]["detections"].as_array().unwrap();
    assert_eq!(detections.len(), 1, "{from_sensor}");
    assert!(detections[0]["pose"].is_object(), "{from_sensor}");
}

/// One output-folder policy: `run`, `eval`, `eval merge`, `eval rerun`, `replay` and `record`
/// refuse a folder that already holds files, touching nothing in it, and write into it with
/// `--force` (leaving files of other names); `eval --force` starts a campaign afresh over
/// the results in it.
#[test]
fn every_command_refuses_a_folder_holding_files_unless_forced() {
    let tmp = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mission = tmp.path().join("short.yaml");
    std::fs::write(
        &mission,
        ANYWHERE_MISSION.replace("vehicle_file: boat.yaml\n", ""),
    )
    .unwrap();
    let campaign = root.join("tests/data/campaigns/valid-short.yaml");
    let campaign_out = tmp.path().join("campaign");
    succeeds_in(
        tmp.path(),
        &[
            "eval",
            campaign.to_str().unwrap(),
            "--trials",
            "1",
            "--out",
            campaign_out.to_str().unwrap(),
            "--quiet",
        ],
    );
    let dataset = root.join("datasets/indoor-approach");
    let record_mission = root.join("datasets/missions/indoor-approach.yaml");
    let commands: Vec<(&str, Vec<String>)> = vec![
        (
            "run",
            vec![
                "run".into(),
                mission.display().to_string(),
                "--quiet".into(),
            ],
        ),
        (
            "eval",
            vec![
                "eval".into(),
                campaign.display().to_string(),
                "--trials".into(),
                "1".into(),
                "--quiet".into(),
            ],
        ),
        (
            "merge",
            vec![
                "eval".into(),
                "merge".into(),
                campaign_out.display().to_string(),
            ],
        ),
        (
            "rerun",
            vec![
                "eval".into(),
                "rerun".into(),
                campaign_out.display().to_string(),
                "--trial".into(),
                "p0-t0".into(),
            ],
        ),
        (
            "replay",
            vec![
                "replay".into(),
                dataset.display().to_string(),
                "--every".into(),
                "30".into(),
                "--quiet".into(),
            ],
        ),
        (
            "record",
            vec![
                "record".into(),
                record_mission.display().to_string(),
                "--every".into(),
                "15".into(),
            ],
        ),
    ];
    for (name, args) in commands {
        let out_dir = tmp.path().join(format!("out-{name}"));
        std::fs::create_dir(&out_dir).unwrap();
        std::fs::write(out_dir.join("notes.txt"), "mine").unwrap();
        let mut args: Vec<&str> = args.iter().map(String::as_str).collect();
        args.extend(["--out", out_dir.to_str().unwrap()]);
        let refused = quadboat_in(tmp.path(), &args);
        assert_eq!(refused.status.code(), Some(2), "{name}");
        let err = String::from_utf8_lossy(&refused.stderr);
        assert!(
            err.contains("already holds files; pass --force"),
            "{name}: {err}"
        );
        assert_eq!(
            std::fs::read_dir(&out_dir).unwrap().count(),
            1,
            "{name} wrote into it"
        );
        args.push("--force");
        let forced = quadboat_in(tmp.path(), &args);
        assert!(
            matches!(forced.status.code(), Some(0 | 1)),
            "{name}: {}",
            String::from_utf8_lossy(&forced.stderr)
        );
        assert_eq!(
            std::fs::read_to_string(out_dir.join("notes.txt")).unwrap(),
            "mine"
        );
        assert!(
            std::fs::read_dir(&out_dir).unwrap().count() > 1,
            "{name} wrote nothing"
        );
    }

    // A campaign's own results: refused naming --resume and --force; --force starts afresh.
    let fresh = |trials: &str, extra: &[&str]| {
        let mut args = vec![
            "eval",
            campaign.to_str().unwrap(),
            "--trials",
            trials,
            "--out",
        ];
        args.push(campaign_out.to_str().unwrap());
        args.push("--quiet");
        args.extend_from_slice(extra);
        quadboat_in(tmp.path(), &args)
    };
    let refused = fresh("2", &[]);
    assert_eq!(refused.status.code(), Some(2));
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        err.contains("--resume to continue them, --force to start afresh"),
        "{err}"
    );
    assert!(fresh("2", &["--force"]).status.success());
    let trials = std::fs::read_to_string(campaign_out.join("trials.jsonl")).unwrap();
    assert_eq!(
        trials.lines().count(),
        4,
        "two trials at each of two points, none kept: {trials}"
    );
    let both = fresh("2", &["--force", "--resume"]);
    assert_eq!(both.status.code(), Some(2), "--force and --resume conflict");
}

/// A settle step's metrics are labelled by axis in summary.json and printed in their own
/// table: the y MAE is the mean |target_ey_m| of the step's rows in telemetry.csv (the wanted
/// offset across is zero), and the table shows it.
#[test]
fn settle_metrics_are_labelled_in_the_summary_and_the_console_table() {
    let tmp = tempfile::tempdir().unwrap();
    let mission = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/visual-step-x.yaml");
    let out_dir = tmp.path().join("run");
    let out = quadboat_in(
        tmp.path(),
        &[
            "run",
            mission.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
            "--quiet",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    let settle = &summary["steps"][0]["metrics"]["settle"];
    for key in ["x_m", "y_m", "psi_rad"] {
        assert!(settle["mae"][key].is_f64(), "mae.{key}: {settle}");
    }
    for key in ["x", "y", "psi"] {
        assert!(
            settle["settling_time_s"].get(key).is_some(),
            "settling_time_s.{key}: {settle}"
        );
    }
    let csv = std::fs::read_to_string(out_dir.join("telemetry.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (step, ey) = (col("step"), col("target_ey_m"));
    let errors: Vec<f64> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| f[step] == "servo" && !f[ey].is_empty())
        .map(|f| f[ey].parse::<f64>().unwrap().abs())
        .collect();
    let mae_y = errors.iter().sum::<f64>() / errors.len() as f64;
    // telemetry.csv writes six decimals: each value, so their mean, is within 5e-7 m.
    let got = settle["mae"]["y_m"].as_f64().unwrap();
    assert!(
        (got - mae_y).abs() <= 5e-7,
        "{got} vs {mae_y} from {} rows",
        errors.len()
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let row = stdout
        .lines()
        .find(|l| l.split_whitespace().take(2).eq(["servo", "y"]))
        .unwrap_or_else(|| panic!("no settle row for y: {stdout}"));
    let cells: Vec<&str> = row.split_whitespace().collect();
    assert_eq!(cells[2], format!("{mae_y:.4}"), "{row}");
    assert_eq!(cells[3], "m", "{row}");
}

/// The flags `quadboat <command> --help` lists, without `--help` and `--version`.
fn help_flags(command: &[&str]) -> std::collections::BTreeSet<String> {
    let mut args = command.to_vec();
    args.push("--help");
    let out = crate::support::quadboat(&args);
    assert!(out.status.success(), "{command:?} --help");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    text.lines()
        .skip_while(|l| !l.starts_with("Options:"))
        .filter_map(|l| {
            let l = l.trim_start();
            let l = l
                .strip_prefix("-h, ")
                .or_else(|| l.strip_prefix("-V, "))
                .unwrap_or(l);
            let flag = l.strip_prefix("--")?.split([' ', '=']).next()?;
            Some(format!("--{flag}"))
        })
        .filter(|f| f != "--help" && f != "--version")
        .collect()
}

/// The subcommands `quadboat <command> --help` lists, without `help`.
fn help_subcommands(command: &[&str]) -> Vec<String> {
    let mut args = command.to_vec();
    args.push("--help");
    let text = String::from_utf8_lossy(&crate::support::quadboat(&args).stdout).into_owned();
    text.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|c| c != "help")
        .collect()
}

/// The README's command table and clap agree: a row for every command and subcommand, and
/// each row names exactly the flags its `--help` lists.
#[test]
fn the_readme_command_table_matches_the_help() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let table = readme
        .split("## Commands")
        .nth(1)
        .and_then(|s| s.split("\n\n").nth(1))
        .expect("README has a command table under ## Commands");
    let mut rows = std::collections::BTreeMap::new();
    for line in table.lines().filter(|l| l.starts_with("| `quadboat ")) {
        let usage = line.trim_start_matches("| `").split('`').next().unwrap();
        let words: Vec<&str> = usage
            .split_whitespace()
            .skip(1)
            .take_while(|w| w.chars().all(|c| c.is_ascii_lowercase()))
            .collect();
        let flags: std::collections::BTreeSet<String> = usage
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
            .filter(|w| w.starts_with("--") && w.len() > 2)
            .map(str::to_string)
            .collect();
        rows.insert(words.join(" "), flags);
    }
    let mut commands = Vec::new();
    for top in help_subcommands(&[]) {
        let subs = help_subcommands(&[&top]);
        commands.push(top.clone());
        commands.extend(subs.into_iter().map(|s| format!("{top} {s}")));
    }
    assert!(commands.len() >= 9, "{commands:?}");
    for command in &commands {
        let words: Vec<&str> = command.split(' ').collect();
        let documented = rows.get(command).unwrap_or_else(|| {
            panic!("README's command table has no row for `quadboat {command}`")
        });
        assert_eq!(
            documented,
            &help_flags(&words),
            "`quadboat {command}`: README vs --help"
        );
    }
    assert_eq!(
        rows.len(),
        commands.len(),
        "README rows {:?} vs {commands:?}",
        rows.keys()
    );
}

/// RESULTS.md's generated tables (all but the pickups over seeds, which take minutes) match
/// a fresh run of their missions with this build: no committed row is stale.
#[test]
fn the_generated_results_tables_match_a_fresh_run() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::process::Command::new("python3")
        .arg(root.join("scripts/results"))
        .args(["--check", "--quadboat", env!("CARGO_BIN_EXE_quadboat")])
        .output()
        .expect("python3 runs scripts/results");
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        said.contains("4 generated tables of RESULTS.md match"),
        "{said}"
    );
}
