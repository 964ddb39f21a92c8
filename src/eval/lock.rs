//! The exclusive lock on a campaign output folder: one writer at a time.
//!
//! A run (or a merge) holds an advisory lock (`flock`) on the folder's `.lock` file for as long
//! as it writes there, and writes who it is into the file. A second writer gets an error naming
//! the first (its process id, host and start time). The operating system releases the lock when
//! its holder exits, however it exits: a run killed with `kill -9` leaves the file with its
//! holder's name but no lock, and the next writer takes it over and says whose it was. The file
//! is never removed (removing it while another process has it open would let two writers lock
//! two different files of one name); a writer that finishes empties it.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// The lock file's name inside an output folder.
pub const LOCK_FILE: &str = ".lock";

/// An error taking the lock.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another writer holds the folder.
    #[error(
        "{} is being written by another quadboat process ({holder}): wait for it to finish, or \
         choose another --out",
        dir.display()
    )]
    Held {
        /// The folder.
        dir: PathBuf,
        /// Who holds it, as its lock file says.
        holder: String,
    },
    /// The lock file could not be opened, locked or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The lock file.
        path: PathBuf,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
}

/// A held lock on an output folder (module docs); released when dropped.
#[derive(Debug)]
pub struct OutputLock {
    file: File,
    taken_over: Option<String>,
}

impl OutputLock {
    /// Locks `dir` (creating it if needed) for this process.
    ///
    /// # Errors
    /// [`LockError::Held`] when another writer holds it; [`LockError::Io`].
    pub fn acquire(dir: &Path) -> Result<Self, LockError> {
        let path = dir.join(LOCK_FILE);
        let io = |source| LockError::Io {
            path: path.clone(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(io)?;
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(io)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                return Err(LockError::Held {
                    dir: dir.to_path_buf(),
                    holder: holder_of(&mut file),
                })
            }
            Err(TryLockError::Error(e)) => return Err(io(e)),
        }
        let previous = holder_of(&mut file);
        let taken_over = (previous != UNKNOWN_HOLDER).then_some(previous);
        file.set_len(0).map_err(io)?;
        file.seek(SeekFrom::Start(0)).map_err(io)?;
        file.write_all(this_process().as_bytes())
            .and_then(|()| file.sync_all())
            .map_err(io)?;
        Ok(Self { file, taken_over })
    }

    /// The holder named by a lock file that no process held any more (a run that was killed),
    /// which this lock took over.
    pub fn taken_over(&self) -> Option<&str> {
        self.taken_over.as_deref()
    }

    /// Whether `dir` is locked by a writer now (a folder without a lock file is not).
    ///
    /// # Errors
    /// [`LockError::Held`] naming the writer when it is.
    pub fn check_free(dir: &Path) -> Result<(), LockError> {
        let path = dir.join(LOCK_FILE);
        // Read only, and a shared lock: a folder of finished shards may be read-only, and
        // two checks need not exclude each other.
        let Ok(mut file) = File::open(&path) else {
            return Ok(());
        };
        match file.try_lock_shared() {
            Err(TryLockError::WouldBlock) => Err(LockError::Held {
                dir: dir.to_path_buf(),
                holder: holder_of(&mut file),
            }),
            // Unlocked when `file` closes.
            Ok(()) | Err(TryLockError::Error(_)) => Ok(()),
        }
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Emptied while still held: the next writer sees a folder released in order. The lock
        // itself goes with the file handle.
        let _ = self.file.set_len(0);
        let _ = self.file.sync_all();
    }
}

const UNKNOWN_HOLDER: &str = "holder unknown";

/// What a lock file says of its holder.
fn holder_of(file: &mut File) -> String {
    let mut text = String::new();
    let read = file
        .seek(SeekFrom::Start(0))
        .and_then(|_| file.take(4096).read_to_string(&mut text));
    let text = text.trim();
    if read.is_err() || text.is_empty() {
        UNKNOWN_HOLDER.to_string()
    } else {
        text.to_string()
    }
}

/// This process, as a lock file names it: process id, host and start time.
fn this_process() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map_or_else(|| "unknown host".to_string(), |h| h.trim().to_string());
    let since = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    format!(
        "pid {} on {host}, since {since} s after the Unix epoch",
        std::process::id()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_writer_is_refused_by_name_until_the_first_releases() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let first = OutputLock::acquire(&out).unwrap();
        assert!(first.taken_over().is_none());
        // A second open file description of the same file cannot take the lock, even in the
        // same process (flock locks belong to the open file).
        let err = OutputLock::acquire(&out).unwrap_err().to_string();
        let pid = format!("pid {}", std::process::id());
        assert!(err.contains(&pid) && err.contains("another --out"), "{err}");
        assert!(OutputLock::check_free(&out).is_err());
        drop(first);
        OutputLock::check_free(&out).unwrap();
        let again = OutputLock::acquire(&out).unwrap();
        // Released in order: nothing to take over.
        assert!(again.taken_over().is_none());
    }

    #[test]
    fn a_lock_left_by_a_killed_run_is_taken_over_and_named() {
        let dir = tempfile::tempdir().unwrap();
        // What a killed run leaves: its name in the file, no process holding it.
        std::fs::write(
            dir.path().join(LOCK_FILE),
            "pid 4194303 on elsewhere, since 1 s after the Unix epoch\n",
        )
        .unwrap();
        OutputLock::check_free(dir.path()).unwrap();
        let lock = OutputLock::acquire(dir.path()).unwrap();
        assert_eq!(
            lock.taken_over(),
            Some("pid 4194303 on elsewhere, since 1 s after the Unix epoch")
        );
        let now = std::fs::read_to_string(dir.path().join(LOCK_FILE)).unwrap();
        assert!(
            now.starts_with(&format!("pid {} on", std::process::id())),
            "{now}"
        );
    }
}
