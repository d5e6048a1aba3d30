//! The time-budgeted proptest loop of the fuzz tests (`tests/fuzz_*.rs`; no application
//! layer, so the plugin-only build runs `tests/fuzz_stage.rs` too).
//!
//! Budget: `RAPIER_DEM_FUZZ_SECONDS` (default [`DEFAULT_SECONDS`]) per fuzz test; seed:
//! `RAPIER_DEM_FUZZ_SEED`, a number or `clock` (default [`DEFAULT_SEED`], so the test command
//! and CI gate on a sequence of cases that is the same on every machine — a slower machine
//! runs a shorter prefix of it — while `clock` explores new cases; printed either way, so a
//! failure can be replayed).
#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestError, TestRng, TestRunner};

/// Cases the program accepted (exit 0 / `Ok`) and refused (exit 2 / a typed error), for the
/// summary line.
pub static ACCEPTED: AtomicU64 = AtomicU64::new(0);
/// See [`ACCEPTED`].
pub static REFUSED: AtomicU64 = AtomicU64::new(0);

/// Seconds each fuzz test runs when `RAPIER_DEM_FUZZ_SECONDS` is not set (keeps the normal
/// `cargo test --release` fast).
pub const DEFAULT_SECONDS: f64 = 3.0;

/// How long one CLI case may take before it counts as a hang (cases take milliseconds).
pub const CASE_LIMIT: Duration = Duration::from_secs(30);

/// The time budget of one fuzz test.
pub fn budget() -> Duration {
    let secs = std::env::var("RAPIER_DEM_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.trim().parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .unwrap_or(DEFAULT_SECONDS);
    Duration::from_secs_f64(secs)
}

/// The seed when `RAPIER_DEM_FUZZ_SEED` is not set: a gate must not depend on the day it
/// runs (a clock seed made CI fail on a case no earlier run had drawn).
pub const DEFAULT_SEED: u64 = 20_261_223;

/// The seed of this run: `RAPIER_DEM_FUZZ_SEED` (a number, or `clock` for one from the clock),
/// else [`DEFAULT_SEED`].
pub fn seed() -> u64 {
    match std::env::var("RAPIER_DEM_FUZZ_SEED") {
        Ok(s) if s.trim() == "clock" => std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_nanos() as u64),
        Ok(s) => s.trim().parse().unwrap_or_else(|_| {
            panic!("RAPIER_DEM_FUZZ_SEED must be a number or `clock`, got {s:?}")
        }),
        Err(_) => DEFAULT_SEED,
    }
}

/// Runs `check` on values of `strategy` until the time budget is spent (in batches of
/// `batch` cases, each batch seeded from the run's seed and its number); a failure is shrunk
/// by proptest and reported with `describe(minimal value)` and the seed. Returns the number
/// of cases run.
pub fn fuzz<S: Strategy>(
    name: &str,
    strategy: S,
    batch: u32,
    describe: impl Fn(&S::Value) -> String,
    check: impl Fn(S::Value) -> Result<(), TestCaseError>,
) -> u64
where
    S::Value: std::fmt::Debug,
{
    let budget = budget();
    let seed = seed();
    let cases = AtomicU64::new(0);
    let t0 = Instant::now();
    let mut round = 0u64;
    eprintln!("{name}: seed {seed} (RAPIER_DEM_FUZZ_SEED), budget {budget:?}");
    loop {
        let mut bytes = [0u8; 32];
        bytes[..8].copy_from_slice(&seed.to_le_bytes());
        bytes[8..16].copy_from_slice(&round.to_le_bytes());
        let config = Config {
            cases: batch,
            failure_persistence: None,
            max_shrink_iters: 2000,
            max_shrink_time: 300_000,
            ..Config::default()
        };
        let mut runner =
            TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &bytes));
        let result = runner.run(&strategy, |v| {
            cases.fetch_add(1, Ordering::Relaxed);
            check(v)
        });
        match result {
            Ok(()) => {}
            Err(TestError::Fail(reason, value)) => {
                let text = describe(&value);
                let dir = failure_dir();
                let file = dir.join(format!("{name}-{seed}-{round}.txt"));
                let _ = std::fs::write(&file, &text);
                panic!(
                    "{name}: failing case (seed {seed}, round {round}; written to {}):\n{reason}\n--- minimal input ---\n{text}\n--- value ---\n{value:?}",
                    file.display()
                );
            }
            Err(TestError::Abort(reason)) => panic!("{name}: aborted: {reason}"),
        }
        round += 1;
        if t0.elapsed() >= budget {
            break;
        }
    }
    let n = cases.load(Ordering::Relaxed);
    let secs = t0.elapsed().as_secs_f64();
    println!(
        "{name}: {n} cases in {secs:.1} s ({:.1} cases/s; {} accepted, {} refused), seed {seed}",
        n as f64 / secs.max(1e-9),
        ACCEPTED.load(Ordering::Relaxed),
        REFUSED.load(Ordering::Relaxed),
    );
    n
}

/// Where failing inputs are written (under the target directory).
pub fn failure_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/fuzz-failures");
    let _ = std::fs::create_dir_all(&dir);
    dir
}
