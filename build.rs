//! Build script: records the git commit the crate is built from, for `quadboat --version`.
//!
//! Sets `QUADBOAT_GIT_COMMIT` to `git rev-parse --short HEAD`, with `-dirty` when tracked files
//! differ from it, or to `unknown` when the crate is not built from its own git checkout (a
//! crates.io package or a source tarball has no `.git`). Reruns only when HEAD, the branch it
//! points to or the index changes, not on every build.

use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    let manifest_dir = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    let commit = commit(&manifest_dir).unwrap_or_else(|| "unknown".to_string());
    println!("cargo:rustc-env=QUADBOAT_GIT_COMMIT={commit}");
    println!("cargo:rerun-if-changed=build.rs");
}

/// `git` in `dir` with `args`: its trimmed standard output, or `None` if it failed.
fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(args)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The short commit (with `-dirty`), if `dir` is the top of a git work tree.
fn commit(dir: &Path) -> Option<String> {
    // A package unpacked inside some other repository must not report that repository's commit.
    let top = PathBuf::from(git(dir, &["rev-parse", "--show-toplevel"])?);
    if top.canonicalize().ok()? != dir.canonicalize().ok()? {
        return None;
    }
    // HEAD, the branch file it names (in the common dir for a linked work tree), packed refs
    // and the index: a commit, a checkout or staging reruns this script; nothing else does.
    let mut watched = vec![
        "HEAD".to_string(),
        "packed-refs".to_string(),
        "index".to_string(),
    ];
    if let Some(branch) = git(dir, &["symbolic-ref", "-q", "HEAD"]) {
        watched.push(branch);
    }
    for name in &watched {
        if let Some(path) = git(
            dir,
            &["rev-parse", "--path-format=absolute", "--git-path", name],
        ) {
            if Path::new(&path).exists() {
                println!("cargo:rerun-if-changed={path}");
            }
        }
    }
    let hash = git(dir, &["rev-parse", "--short", "HEAD"])?;
    // Without optional locks, `git status` does not rewrite the index it is watched through.
    let dirty = git(
        dir,
        &[
            "--no-optional-locks",
            "status",
            "--porcelain",
            "--untracked-files=no",
        ],
    )
    .is_some_and(|s| !s.is_empty());
    Some(if dirty { format!("{hash}-dirty") } else { hash })
}
