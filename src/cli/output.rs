//! Output folders checked before any work: each command names its folder (`--out` or the
//! default) and this module refuses, before a mission is simulated or a frame read, a path
//! that is a file, lies under a file, or cannot be written.

use anyhow::bail;
use std::path::{Path, PathBuf};

/// The probe file written and removed to learn that a folder takes files.
const PROBE: &str = ".quadboat-write-probe";

/// Checks that `dir` can be the output folder of `option` (`--out`), creating nothing that
/// is not already there: `dir` is a folder, or the nearest part of it that exists is one,
/// and a file can be created in that folder.
///
/// # Errors
/// What is in the way and the fix: a file where the folder should be, or a folder that
/// cannot be written.
pub fn check_output_dir(option: &str, dir: &Path) -> anyhow::Result<()> {
    let shown = dir.display();
    let existing = nearest_existing(dir);
    if !existing.is_dir() {
        if existing == dir {
            bail!("{option} {shown}: it is a file, not a folder; give a folder (it is created when missing)");
        }
        bail!(
            "{option} {shown}: {} is a file, so the folder cannot be created under it; give \
             another folder",
            existing.display()
        );
    }
    let probe = existing.join(PROBE);
    match std::fs::File::create(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => bail!(
            "{option} {shown}: cannot write in {}: {e}; give a folder you can write to",
            existing.display()
        ),
    }
}

/// `dir` itself when it exists, else its nearest ancestor that does (`.` for a relative
/// path none of whose parts exist).
fn nearest_existing(dir: &Path) -> PathBuf {
    dir.ancestors()
        .find(|a| !a.as_os_str().is_empty() && a.exists())
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_in_the_way_is_named_and_a_writable_folder_passes_untouched() {
        let tmp = tempfile::tempdir().unwrap();
        let file = tmp.path().join("afile");
        std::fs::write(&file, "x").unwrap();
        let err = check_output_dir("--out", &file).unwrap_err().to_string();
        assert!(err.contains("it is a file, not a folder"), "{err}");
        let under = file.join("a/b");
        let err = check_output_dir("--out", &under).unwrap_err().to_string();
        assert!(
            err.contains(&format!("{} is a file", file.display())),
            "{err}"
        );
        let fresh = tmp.path().join("new/deeper");
        check_output_dir("--out", &fresh).unwrap();
        assert!(!tmp.path().join("new").exists(), "nothing is created");
        assert_eq!(
            std::fs::read_dir(tmp.path()).unwrap().count(),
            1,
            "no probe left"
        );
    }

    #[test]
    fn a_folder_that_cannot_be_written_is_refused() {
        let err = check_output_dir("--out", Path::new("/proc/quadboat-out"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("cannot write in /proc"), "{err}");
    }
}
