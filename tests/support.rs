//! Helpers shared by the integration test modules: running the `quadboat` binary, and finding
//! the real-image test data.
//!
//! The real images are not in the repository (their licenses are not the project's). The
//! tests read them from the first copy found: the folder named by `QUADBOAT_TESTDATA`, else
//! `../shared/testdata` beside the repository, else `.testdata/` as `scripts/fetch-testdata`
//! fills it. The copy is checked once per test process against the SHA-256 of every file in
//! `tests/testdata.tsv`; a missing or corrupted copy fails the test that asked for it with
//! the way to get a good one, it never skips.

use sha2::{Digest, Sha256};
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The Python of `.venv` (made by `scripts/setup`), whose packages are independent
/// implementations the tests compare against (the `mcap` reader and writer).
pub fn venv_python() -> PathBuf {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.venv/bin/python"));
    assert!(
        p.exists(),
        "{} is missing: run scripts/setup (it makes the Python environment the tests use)",
        p.display()
    );
    p
}

/// Runs the `quadboat` binary built for these tests with `args`, capturing its output.
pub fn quadboat(args: &[&str]) -> Output {
    quadboat_in(Path::new("."), args)
}

/// Runs the `quadboat` binary with `args` from the current directory `dir`.
pub fn quadboat_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadboat"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the quadboat binary runs")
}

/// The environment variable that names a copy of the test data (the folder holding
/// `apriltag/`; a relative path is from the repository, where `cargo test` runs the tests);
/// when set, it is the only place looked at.
pub const TESTDATA_ENV: &str = "QUADBOAT_TESTDATA";

/// The committed manifest: path, SHA-256, license and source of every test data file.
const MANIFEST: &str = include_str!("testdata.tsv");

/// How to get a good copy, the end of every message about a missing or bad one.
const HOW_TO_GET: &str = "Get the data with `scripts/fetch-testdata` (downloads it into \
    .testdata/ and checks every file), or set QUADBOAT_TESTDATA to a folder holding a copy \
    (the one with apriltag/ in it).";

/// One file of the test data, as the manifest lists it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ManifestEntry {
    /// Path under the test data folder, `/`-separated.
    pub path: String,
    /// SHA-256, lowercase hex: of the file's bytes, or for a `pjpeg:` source of its 8-bit
    /// grayscale pixels row by row (any lossless encoding of them is the same data).
    pub sha256: String,
    /// SPDX license of the file.
    pub license: String,
    /// Where it comes from: a raw upstream URL, or `pjpeg:FILE` for FILE decoded by AprilTag.
    pub source: String,
}

/// Parses the manifest format: `#` comments, then one tab-separated entry per line.
///
/// # Errors
/// The line number and content of a line without four fields or with a malformed checksum.
pub fn parse_manifest(text: &str) -> Result<Vec<ManifestEntry>, String> {
    let mut entries = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split('\t').collect();
        let [path, sha256, license, source] = fields.as_slice() else {
            return Err(format!(
                "manifest line {}: four tab-separated fields expected: {line}",
                i + 1
            ));
        };
        if sha256.len() != 64 || !sha256.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(format!("manifest line {}: bad SHA-256 {sha256:?}", i + 1));
        }
        entries.push(ManifestEntry {
            path: path.to_string(),
            sha256: sha256.to_ascii_lowercase(),
            license: license.to_string(),
            source: source.to_string(),
        });
    }
    Ok(entries)
}

/// The committed manifest's entries.
pub fn manifest() -> Vec<ManifestEntry> {
    parse_manifest(MANIFEST).expect("tests/testdata.tsv parses")
}

/// The folders tried in order: `env` alone when given, else `../shared/testdata` beside
/// `repo`, then `repo/.testdata`.
pub fn candidates(env: Option<&OsStr>, repo: &Path) -> Vec<PathBuf> {
    match env {
        Some(dir) => vec![PathBuf::from(dir)],
        None => vec![repo.join("../shared/testdata"), repo.join(".testdata")],
    }
}

/// The first candidate folder that exists.
///
/// # Errors
/// Names every place looked at and how to get the data.
pub fn locate(env: Option<&OsStr>, repo: &Path) -> Result<PathBuf, String> {
    let tried = candidates(env, repo);
    if let Some(dir) = tried.iter().find(|d| d.is_dir()) {
        return Ok(dir.clone());
    }
    let places: Vec<String> = tried.iter().map(|d| d.display().to_string()).collect();
    let what = if env.is_some() {
        format!("{TESTDATA_ENV} names {}, which is not a folder.", places[0])
    } else {
        format!(
            "no test data found ({TESTDATA_ENV} is not set; looked in {}).",
            places.join(" and ")
        )
    };
    Err(format!("{what} {HOW_TO_GET}"))
}

/// Checks that every file of `entries` is under `root` with its SHA-256.
///
/// # Errors
/// The first missing, unreadable or different file, by its full path, and how to get a good
/// copy.
pub fn verify(root: &Path, entries: &[ManifestEntry]) -> Result<(), String> {
    for entry in entries {
        let file = root.join(&entry.path);
        let actual = checksum(&file, entry)
            .map_err(|e| format!("test data file {}: {e}. {HOW_TO_GET}", file.display()))?;
        if actual != entry.sha256 {
            return Err(format!(
                "test data file {} is corrupted or not the expected version: its SHA-256 is \
                 {actual}, tests/testdata.tsv says {}. Replace the copy: {HOW_TO_GET}",
                file.display(),
                entry.sha256
            ));
        }
    }
    Ok(())
}

/// The test data folder for `env` and `repo`: located, then verified against `entries`.
///
/// # Errors
/// As [`locate`] and [`verify`].
pub fn resolve(
    env: Option<&OsStr>,
    repo: &Path,
    entries: &[ManifestEntry],
) -> Result<PathBuf, String> {
    let root = locate(env, repo)?;
    verify(&root, entries)?;
    Ok(root)
}

/// The test data file `rel` (a path the manifest lists, such as
/// `apriltag/visp-realsense/AprilTag.png`) in the verified copy.
///
/// # Panics
/// With how to get the data, if no good copy is found (checked once per process), or if
/// `rel` is not in the manifest.
pub fn testdata(rel: &str) -> PathBuf {
    static ROOT: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    let entries = manifest();
    assert!(
        entries.iter().any(|e| e.path == rel),
        "{rel} is not in tests/testdata.tsv: list every test data file there"
    );
    let root = ROOT.get_or_init(|| {
        let env = std::env::var_os(TESTDATA_ENV);
        resolve(
            env.as_deref(),
            Path::new(env!("CARGO_MANIFEST_DIR")),
            &entries,
        )
    });
    match root {
        Ok(root) => root.join(rel),
        Err(message) => panic!("{message}"),
    }
}

/// The SHA-256 of `file` as `entry` defines it (file bytes, or decoded pixels for `pjpeg:`).
fn checksum(file: &Path, entry: &ManifestEntry) -> Result<String, String> {
    let bytes = std::fs::read(file).map_err(|e| e.to_string())?;
    if !entry.source.starts_with("pjpeg:") {
        return Ok(hex(&Sha256::digest(&bytes)));
    }
    match image::load_from_memory(&bytes).map_err(|e| e.to_string())? {
        image::DynamicImage::ImageLuma8(gray) => Ok(hex(&Sha256::digest(gray.as_raw()))),
        other => Err(format!(
            "not an 8-bit grayscale image ({:?})",
            other.color()
        )),
    }
}

/// Lowercase hex of `bytes`.
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// A simulated run and the telemetry rows it streamed.
pub struct Ran {
    /// The run's output.
    pub out: quadboat::mission::runner::RunOutput,
    /// Every row, in order.
    pub rows: Vec<quadboat::telemetry::TelemetryRow>,
}

impl std::ops::Deref for Ran {
    type Target = quadboat::mission::runner::RunOutput;
    fn deref(&self) -> &Self::Target {
        &self.out
    }
}

/// `file` on the ideal twin (`sim: {profile: ideal}`): for tests of the engine's logic, which
/// the calibrated twin's imperfections would only blur.
pub fn on_ideal_twin(
    mut file: quadboat::sim::scenario::SimMission,
) -> quadboat::sim::scenario::SimMission {
    file.scenario.sim = quadboat::sim::realism::SimSection {
        profile: quadboat::sim::realism::SimProfile::Ideal,
        ..Default::default()
    };
    file
}

/// Runs `file` in the simulator (its missions resolve from `missions/`), keeping the rows.
pub fn run_sim(file: &quadboat::sim::scenario::SimMission, seed: Option<u64>) -> Ran {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions");
    let mut rows = Vec::new();
    let out = quadboat::sim::scenario::run_mission(file, &dir, seed, &mut rows, |_| {})
        .expect("the mission starts");
    Ran { out, rows }
}

#[cfg(test)]
mod testdata_resolver {
    use super::*;

    /// A repository folder `repo/` in a temporary directory, with `../shared/testdata` and
    /// `.testdata` beside and inside it when asked, and a third folder for the variable.
    struct Layout {
        tmp: tempfile::TempDir,
    }

    impl Layout {
        fn new(shared: bool, fetched: bool) -> Self {
            let tmp = tempfile::tempdir().unwrap();
            std::fs::create_dir_all(tmp.path().join("repo")).unwrap();
            if shared {
                std::fs::create_dir_all(tmp.path().join("shared/testdata")).unwrap();
            }
            if fetched {
                std::fs::create_dir_all(tmp.path().join("repo/.testdata")).unwrap();
            }
            std::fs::create_dir_all(tmp.path().join("elsewhere")).unwrap();
            Layout { tmp }
        }

        fn repo(&self) -> PathBuf {
            self.tmp.path().join("repo")
        }

        fn path(&self, rel: &str) -> PathBuf {
            self.tmp.path().join(rel)
        }
    }

    fn same(a: &Path, b: &Path) -> bool {
        a.canonicalize().unwrap() == b.canonicalize().unwrap()
    }

    #[test]
    fn testdata_the_variable_wins_then_shared_then_fetched() {
        let all = Layout::new(true, true);
        let env = all.path("elsewhere");
        let found = locate(Some(env.as_os_str()), &all.repo()).unwrap();
        assert!(same(&found, &env));
        let found = locate(None, &all.repo()).unwrap();
        assert!(same(&found, &all.path("shared/testdata")));

        let fetched_only = Layout::new(false, true);
        let found = locate(None, &fetched_only.repo()).unwrap();
        assert!(same(&found, &fetched_only.path("repo/.testdata")));
    }

    #[test]
    fn testdata_missing_everywhere_says_how_to_get_it() {
        let none = Layout::new(false, false);
        let err = locate(None, &none.repo()).unwrap_err();
        assert!(err.contains("scripts/fetch-testdata"), "{err}");
        assert!(err.contains(TESTDATA_ENV), "{err}");
        assert!(err.contains(".testdata"), "{err}");
    }

    #[test]
    fn testdata_a_variable_pointing_nowhere_is_not_overridden() {
        // A copy exists beside the repository, but the variable asked for another place.
        let all = Layout::new(true, true);
        let nowhere = all.path("no-such-folder");
        let err = locate(Some(nowhere.as_os_str()), &all.repo()).unwrap_err();
        assert!(err.contains("no-such-folder"), "{err}");
        assert!(err.contains("scripts/fetch-testdata"), "{err}");
    }

    fn entry(path: &str, content: &[u8]) -> ManifestEntry {
        ManifestEntry {
            path: path.to_string(),
            sha256: hex(&Sha256::digest(content)),
            license: "CC0-1.0".to_string(),
            source: format!("https://example.org/{path}"),
        }
    }

    #[test]
    fn testdata_a_good_copy_is_accepted_and_a_corrupted_one_refused() {
        let layout = Layout::new(false, false);
        let root = layout.path("elsewhere");
        let entries = [
            entry("a/one.txt", b"one\n"),
            entry("a/two.png", b"\x89PNG two"),
        ];
        std::fs::create_dir_all(root.join("a")).unwrap();
        std::fs::write(root.join("a/one.txt"), b"one\n").unwrap();
        std::fs::write(root.join("a/two.png"), b"\x89PNG two").unwrap();
        let found = resolve(Some(root.as_os_str()), &layout.repo(), &entries).unwrap();
        assert!(same(&found, &root));

        // One flipped byte.
        std::fs::write(root.join("a/two.png"), b"\x89PNG twp").unwrap();
        let err = resolve(Some(root.as_os_str()), &layout.repo(), &entries).unwrap_err();
        assert!(
            err.contains("two.png") && err.contains("corrupted"),
            "{err}"
        );
        assert!(err.contains(&entries[1].sha256), "{err}");
        assert!(err.contains("scripts/fetch-testdata"), "{err}");

        // A file missing from the copy.
        std::fs::remove_file(root.join("a/two.png")).unwrap();
        let err = verify(&root, &entries).unwrap_err();
        assert!(
            err.contains("two.png") && err.contains("scripts/fetch-testdata"),
            "{err}"
        );
    }

    #[test]
    fn testdata_decoded_photos_are_checked_by_their_pixels() {
        let layout = Layout::new(false, false);
        let root = layout.path("elsewhere");
        let mut gray = image::GrayImage::from_fn(7, 5, |x, y| image::Luma([(x * 30 + y) as u8]));
        let mut entry = entry("p.png", gray.as_raw());
        entry.source = "pjpeg:p.jpg".to_string();
        gray.save(root.join("p.png")).unwrap();
        assert_eq!(verify(&root, std::slice::from_ref(&entry)), Ok(()));

        // One pixel changed.
        gray.put_pixel(3, 2, image::Luma([255]));
        gray.save(root.join("p.png")).unwrap();
        let err = verify(&root, std::slice::from_ref(&entry)).unwrap_err();
        assert!(err.contains("p.png") && err.contains("corrupted"), "{err}");

        // The same pixels in colour are not the grayscale copy.
        image::DynamicImage::ImageLuma8(gray)
            .to_rgb8()
            .save(root.join("p.png"))
            .unwrap();
        let err = verify(&root, &[entry]).unwrap_err();
        assert!(
            err.contains("grayscale") && err.contains("scripts/fetch-testdata"),
            "{err}"
        );
    }

    #[test]
    fn testdata_manifest_entries_are_well_formed_and_pinned() {
        let entries = manifest();
        assert!(entries.len() >= 29, "{}", entries.len());
        for e in &entries {
            assert!(e.path.starts_with("apriltag/"), "{e:?}");
            assert!(!e.license.is_empty(), "{e:?}");
            if let Some(from) = e.source.strip_prefix("pjpeg:") {
                assert!(entries.iter().any(|o| o.path == from), "{e:?}");
                continue;
            }
            // https://raw.githubusercontent.com/OWNER/REPO/COMMIT/PATH with a full commit.
            let rest = e
                .source
                .strip_prefix("https://raw.githubusercontent.com/")
                .unwrap_or_else(|| panic!("{e:?}"));
            let commit = rest.split('/').nth(2).unwrap_or_default();
            assert!(
                commit.len() == 40 && commit.bytes().all(|b| b.is_ascii_hexdigit()),
                "{e:?}"
            );
        }
        assert!(parse_manifest("a\tb\tc\n").is_err());
        assert!(parse_manifest("a\tnot-hex\tc\td\n").is_err());
    }
}
