//! Fuzzing of every input reader, on stable Rust, within a time budget.
//!
//! Each target ([`targets::all`]) first replays its regression inputs
//! (`tests/data/fuzz/<target>/`, finds of earlier runs) and its seeds, then tries mutated
//! inputs until its share of the budget is spent: `QUADBOAT_FUZZ_SECONDS` in all (60 by
//! default), split evenly; `QUADBOAT_FUZZ_SEED` picks the sequence (1 by default), so a run is
//! repeatable up to where its time ends. Every input must be taken without a panic, within
//! [`INPUT_TIME_LIMIT`], adding at most [`INPUT_MEMORY_LIMIT`] of resident memory at its peak
//! (measured by the kernel: address space reserved and never touched does not count), and a refusal
//! must be a message (naming the file, where the target says which). An input that breaks a
//! rule is written to `target/tmp/fuzz-finds/<target>/` with the rule, and the test fails;
//! once mended, the input goes into `tests/data/fuzz/<target>/` and is replayed from then on.

#[path = "../common/bags.rs"]
mod bags;
mod mutate;
mod targets;

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use targets::Target;

/// The longest an input may take.
const INPUT_TIME_LIMIT: Duration = Duration::from_secs(10);

/// The most resident memory an input may add at its peak.
const INPUT_MEMORY_LIMIT: usize = 1 << 30;

/// Mutated inputs larger than this are not tried (they test the disk, not the reader).
const MAX_INPUT_BYTES: usize = 4 << 20;

/// A field of `/proc/self/status` in bytes (`VmRSS`, `VmHWM`).
fn status_bytes(field: &str) -> usize {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix(field)?.strip_prefix(':'))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<usize>().ok())
        .map_or(0, |kb| kb << 10)
}

/// Resets the process's peak resident size to its present one (Linux's `clear_refs` 5).
fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

fn env_number(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// What went wrong with one input.
enum Broken {
    /// A panic, with its message.
    Panic(String),
    /// Not done within [`INPUT_TIME_LIMIT`].
    Hang,
    /// Resident bytes added at the peak beyond [`INPUT_MEMORY_LIMIT`].
    Memory(usize),
    /// A refusal that is no proper message.
    BadRefusal(String),
}

impl std::fmt::Display for Broken {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Panic(m) => write!(f, "panic: {m}"),
            Self::Hang => write!(f, "not done within {} s", INPUT_TIME_LIMIT.as_secs()),
            Self::Memory(b) => write!(f, "{} MiB more resident memory at its peak", b >> 20),
            Self::BadRefusal(m) => write!(f, "refused without a proper message: {m}"),
        }
    }
}

/// Tries one input on a thread of its own, watched for time; its peak memory is measured.
/// Whether it was accepted (`false`: refused with a proper message).
fn try_input(target: &Target, input: &[u8], dir: &Path) -> Result<bool, Broken> {
    let (tx, rx) = mpsc::channel();
    let run = target.run;
    let owned = input.to_vec();
    let dir_owned = dir.to_path_buf();
    reset_peak_rss();
    let base = status_bytes("VmRSS");
    std::thread::Builder::new()
        .stack_size(32 << 20)
        .spawn(move || {
            let outcome = std::panic::catch_unwind(|| run(&owned, &dir_owned));
            let _ = tx.send(outcome);
        })
        .unwrap();
    let outcome = match rx.recv_timeout(INPUT_TIME_LIMIT) {
        Ok(outcome) => outcome,
        Err(_) => return Err(Broken::Hang),
    };
    let used = status_bytes("VmHWM").saturating_sub(base);
    match outcome {
        Err(panic) => Err(Broken::Panic(
            panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default(),
        )),
        Ok(_) if used > INPUT_MEMORY_LIMIT => Err(Broken::Memory(used)),
        Ok(Err(message)) if message.trim().is_empty() => {
            Err(Broken::BadRefusal("an empty message".into()))
        }
        Ok(Err(message)) if target.names.is_some_and(|n| !message.contains(n)) => Err(
            Broken::BadRefusal(format!("the message does not name the file: {message}")),
        ),
        Ok(outcome) => Ok(outcome.is_ok()),
    }
}

/// 64-bit FNV-1a, naming a find by its bytes.
fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn save_find(target: &Target, input: &[u8], broken: &Broken) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("fuzz-finds")
        .join(target.name);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{:016x}", fnv(input)));
    std::fs::write(&path, input).unwrap();
    std::fs::write(path.with_extension("why"), format!("{broken}\n")).unwrap();
    path
}

/// The regression inputs of a target: every file of `tests/data/fuzz/<target>/`.
fn regressions(target: &Target) -> Vec<Vec<u8>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/fuzz")
        .join(target.name);
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    paths.retain(|p| p.is_file());
    paths.sort();
    paths.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

/// What fuzzing one target did.
struct Report {
    inputs: usize,
    refused: usize,
    /// Seeds the reader accepted: mutations start from inputs that work.
    seeds_accepted: usize,
    finds: Vec<String>,
}

fn fuzz(target: &Target, budget: Duration, seed: u64) -> Report {
    let work = tempfile::tempdir().unwrap();
    (target.prepare)(work.path());
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ fnv(target.name.as_bytes()));
    let mut report = Report {
        inputs: 0,
        refused: 0,
        seeds_accepted: 0,
        finds: Vec::new(),
    };
    // Regression inputs first, then the seeds, then mutations; each tagged as a seed or not.
    let regression_inputs = regressions(target);
    let mut fixed = regression_inputs
        .into_iter()
        .map(|r| (r, false))
        .chain(target.seeds.iter().map(|s| (s.clone(), true)));
    let start = Instant::now();
    while report.finds.len() < 5 {
        let (input, is_seed) = if let Some(item) = fixed.next() {
            item
        } else if start.elapsed() < budget && !target.seeds.is_empty() {
            let seed_input = &target.seeds[rng.gen_range(0..target.seeds.len())];
            let input = (target.mutate)(seed_input, &mut rng);
            if input.len() > MAX_INPUT_BYTES {
                continue;
            }
            (input, false)
        } else {
            break;
        };
        report.inputs += 1;
        match try_input(target, &input, work.path()) {
            Ok(accepted) => {
                report.refused += usize::from(!accepted);
                report.seeds_accepted += usize::from(accepted && is_seed);
            }
            Err(broken) => {
                let path = save_find(target, &input, &broken);
                report.finds.push(format!("{broken}: {}", path.display()));
                if matches!(broken, Broken::Hang) {
                    // The stuck thread may hold the folder: go on in a fresh one.
                    break;
                }
            }
        }
    }
    report
}

#[test]
fn every_reader_takes_hostile_input_without_panic_hang_or_runaway_memory() {
    check_the_memory_measure();
    let total = Duration::from_secs(env_number("QUADBOAT_FUZZ_SECONDS", 60));
    let seed = env_number("QUADBOAT_FUZZ_SEED", 1);
    let targets = targets::all();
    let share = total / targets.len() as u32;
    let mut failures = Vec::new();
    for target in &targets {
        let report = fuzz(target, share, seed);
        eprintln!(
            "fuzz {}: {} inputs ({} seeds and regressions), {} refused, in {:.1} s; {} finds",
            target.name,
            report.inputs,
            target.seeds.len() + regressions(target).len(),
            report.refused,
            share.as_secs_f64(),
            report.finds.len()
        );
        if report.seeds_accepted == 0 {
            failures.push(format!("{}: no seed is accepted", target.name));
        }
        for find in report.finds {
            failures.push(format!("{}: {find}", target.name));
        }
    }
    assert!(
        failures.is_empty(),
        "inputs that break a reader (mend it, then copy the file into \
         tests/data/fuzz/<target>/):\n{}",
        failures.join("\n")
    );
}

/// The memory measure sees resident memory: 64 MiB written counts, 2 GiB reserved and never
/// touched does not. (Checked first by the fuzzing test, alone in the process.)
fn check_the_memory_measure() {
    reset_peak_rss();
    let base = status_bytes("VmRSS");
    let touched = std::hint::black_box(vec![1u8; 64 << 20]);
    let grown = status_bytes("VmHWM").saturating_sub(base);
    assert!(grown >= 60 << 20, "{grown} bytes for 64 MiB written");
    drop(touched);
    reset_peak_rss();
    let base = status_bytes("VmRSS");
    let reserved: Vec<u8> = std::hint::black_box(Vec::with_capacity(2 << 30));
    let grown = status_bytes("VmHWM").saturating_sub(base);
    assert!(grown < 16 << 20, "{grown} bytes for a reservation");
    drop(reserved);
}
