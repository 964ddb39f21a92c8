//! Output folders checked before any work: each command names its folder (`--out` or the
//! default) and this module refuses, before a mission is simulated or a frame read, a path
//! that is a file, lies under a file, or cannot be written, and a folder that already holds
//! files unless the command was given `--force` (one policy for every command that writes a
//! folder).

use anyhow::bail;
use std::path::{Path, PathBuf};

/// The probe file written and removed to learn that a folder takes files.
const PROBE: &str = ".quadboat-write-probe";

/// Whether an output folder that already holds files may be written into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Existing {
    /// Refuse it (the default): a finished report is not overwritten by accident.
    Refuse,
    /// Write into it (`--force`; `eval --resume` continues the folder's campaign): files of
    /// the same names are replaced, others are left.
    WriteInto,
}

impl Existing {
    /// [`Existing::WriteInto`] when `force`, else [`Existing::Refuse`].
    pub fn forced(force: bool) -> Self {
        if force {
            Self::WriteInto
        } else {
            Self::Refuse
        }
    }
}

/// Checks that `dir` can be the output folder of `option` (`--out`), creating nothing that
/// is not already there: `dir` is a folder, or the nearest part of it that exists is one,
/// and a file can be created in that folder; a folder that holds files only with
/// [`Existing::WriteInto`].
///
/// # Errors
/// What is in the way and the fix: a file where the folder should be, a folder that cannot
/// be written, or one that holds files.
pub fn check_output_dir(option: &str, dir: &Path, existing_files: Existing) -> anyhow::Result<()> {
    let shown = dir.display();
    if existing_files == Existing::Refuse && dir.is_dir() {
        // A campaign's lock file alone is a writer's bookkeeping, not output (the lock
        // itself refuses a folder another process writes).
        let holds_files = std::fs::read_dir(dir)
            .map(|entries| {
                entries
                    .flatten()
                    .any(|e| e.file_name() != quadboat::eval::lock::LOCK_FILE)
            })
            .unwrap_or(false);
        if holds_files {
            bail!(
                "{option} {shown}: the folder already holds files; pass --force to write into \
                 it (files of the same names are replaced), or give another folder"
            );
        }
    }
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

/// This machine's core count, the default of `--jobs` and `--threads` (shown by `--help`).
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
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
        let err = check_output_dir("--out", &file, Existing::Refuse)
            .unwrap_err()
            .to_string();
        assert!(err.contains("it is a file, not a folder"), "{err}");
        let under = file.join("a/b");
        let err = check_output_dir("--out", &under, Existing::Refuse)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(&format!("{} is a file", file.display())),
            "{err}"
        );
        let fresh = tmp.path().join("new/deeper");
        check_output_dir("--out", &fresh, Existing::Refuse).unwrap();
        assert!(!tmp.path().join("new").exists(), "nothing is created");
        assert_eq!(
            std::fs::read_dir(tmp.path()).unwrap().count(),
            1,
            "no probe left"
        );
    }

    #[test]
    fn a_folder_holding_files_is_refused_unless_forced_and_an_empty_one_taken() {
        let tmp = tempfile::tempdir().unwrap();
        check_output_dir("--out", tmp.path(), Existing::Refuse).unwrap();
        std::fs::write(tmp.path().join("summary.json"), "{}").unwrap();
        let err = check_output_dir("--out", tmp.path(), Existing::Refuse)
            .unwrap_err()
            .to_string();
        assert!(err.contains("already holds files; pass --force"), "{err}");
        check_output_dir("--out", tmp.path(), Existing::WriteInto).unwrap();
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_folder_that_cannot_be_written_is_refused() {
        let err = check_output_dir("--out", Path::new("/proc/quadboat-out"), Existing::Refuse)
            .unwrap_err()
            .to_string();
        assert!(err.contains("cannot write in /proc"), "{err}");
    }
}
