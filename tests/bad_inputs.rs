//! The bad-input corpus: `tests/data/bad/<case>/`, one folder per case, each a hostile input
//! or fault of one class and the answer it must get.
//!
//! A case's `case.yaml` says what it probes (`what`), its class, the command (`args`, run from
//! a copy of the case folder, after the commands of `before`, which must succeed), the exit
//! status, fragments the standard error and output must hold, files that must hold fragments
//! afterwards, paths that must not exist afterwards (`../x` lies beside the copy, outside
//! it), and sparse files to create (a size in bytes, nothing on disk). Every class of
//! [`CLASSES`] has a case, and no case panics.

use crate::support::quadboat_in;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The classes of bad input, as the corpus names them.
const CLASSES: [&str; 8] = [
    "non-finite",
    "limits",
    "loading",
    "paths",
    "outputs",
    "merge",
    "frames",
    "messages",
];

/// One case's `case.yaml`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    /// What the case probes: the wrong answer it got before, or the guarantee.
    what: String,
    /// One of [`CLASSES`].
    class: String,
    /// Commands run first, each of which must exit 0.
    #[serde(default)]
    before: Vec<Vec<String>>,
    /// The command's arguments.
    args: Vec<String>,
    /// Its exit status.
    exit: i32,
    /// Fragments of its standard error.
    #[serde(default)]
    stderr: Vec<String>,
    /// Fragments of its standard output.
    #[serde(default)]
    stdout: Vec<String>,
    /// Files (relative to the copy) and the fragments each must hold afterwards.
    #[serde(default)]
    files: BTreeMap<String, Vec<String>>,
    /// Paths (relative to the copy) that must not exist afterwards.
    #[serde(default)]
    absent: Vec<String>,
    /// Sparse files to create before the command, with their lengths in bytes.
    #[serde(default)]
    sparse: BTreeMap<String, u64>,
}

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad")
}

/// Every case folder, sorted.
fn case_dirs() -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(corpus_dir())
        .expect("tests/data/bad exists")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    dirs
}

fn load_case(dir: &Path) -> Case {
    let text = std::fs::read_to_string(dir.join("case.yaml"))
        .unwrap_or_else(|e| panic!("{}: case.yaml: {e}", dir.display()));
    serde_yaml::from_str(&text).unwrap_or_else(|e| panic!("{}: case.yaml: {e}", dir.display()))
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).unwrap();
        }
    }
}

/// Runs one case; the failures it finds, each naming the case.
fn check_case(dir: &Path) -> Vec<String> {
    let name = dir.file_name().unwrap().to_string_lossy().into_owned();
    let case = load_case(dir);
    let mut failures = Vec::new();
    let mut fail = |what: String| failures.push(format!("{name}: {what}"));
    if !CLASSES.contains(&case.class.as_str()) {
        fail(format!("class {:?} is not one of {CLASSES:?}", case.class));
    }
    // The copy lies one level down, so a path that escapes it stays in the temporary folder.
    let tmp = tempfile::tempdir().unwrap();
    let work = tmp.path().join("case");
    copy_tree(dir, &work);
    for (file, len) in &case.sparse {
        std::fs::File::create(work.join(file))
            .and_then(|f| f.set_len(*len))
            .unwrap();
    }
    for command in &case.before {
        let args: Vec<&str> = command.iter().map(String::as_str).collect();
        let out = quadboat_in(&work, &args);
        if !out.status.success() {
            fail(format!(
                "`before` command {command:?} failed: {}",
                String::from_utf8_lossy(&out.stderr)
            ));
            return failures;
        }
    }
    let args: Vec<&str> = case.args.iter().map(String::as_str).collect();
    let out = quadboat_in(&work, &args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    if out.status.code() != Some(case.exit) {
        fail(format!(
            "exit {:?}, expected {}; stderr: {stderr}",
            out.status.code(),
            case.exit
        ));
    }
    if stderr.contains("panicked") {
        fail(format!("a panic: {stderr}"));
    }
    for fragment in &case.stderr {
        if !stderr.contains(fragment.as_str()) {
            fail(format!("stderr lacks {fragment:?}: {stderr}"));
        }
    }
    for fragment in &case.stdout {
        if !stdout.contains(fragment.as_str()) {
            fail(format!("stdout lacks {fragment:?}: {stdout}"));
        }
    }
    for (file, fragments) in &case.files {
        let text = std::fs::read_to_string(work.join(file)).unwrap_or_default();
        for fragment in fragments {
            if !text.contains(fragment.as_str()) {
                fail(format!("{file} lacks {fragment:?}: {text}"));
            }
        }
    }
    for path in &case.absent {
        if work.join(path).exists() {
            fail(format!("{path} exists afterwards"));
        }
    }
    failures
}

#[test]
fn every_bad_input_gets_its_answer() {
    let failures: Vec<String> = case_dirs().iter().flat_map(|d| check_case(d)).collect();
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn every_class_has_a_case_and_every_case_says_what_it_probes() {
    let cases: Vec<Case> = case_dirs().iter().map(|d| load_case(d)).collect();
    for class in CLASSES {
        assert!(
            cases.iter().any(|c| c.class == class),
            "no case of class {class}"
        );
    }
    for case in &cases {
        assert!(!case.what.trim().is_empty(), "{case:?}");
        assert!(
            !case.stderr.is_empty() || !case.files.is_empty(),
            "a case checks a message or a file: {case:?}"
        );
    }
}
