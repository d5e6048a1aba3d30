//! The soak's CI version: 20,000 steps of the settled 1,000-grain cohesive pile with friction
//! history (`benches/soak/pile_1000.json`, written by `examples/soak_pile.rs`), on the
//! kernel and the Rapier (f64) engines, each run as its own `rapier-dem soak` child process so
//! that the resident memory it reports is that run's alone.
//!
//! Asserted: the run finishes (exit 0) with every number finite; the resident memory at the
//! end within 5 % of step 1,000 (as the 1,000,000-step runs of the README, "Soak"); the drift
//! of the energy balance KE + PE + PE_gravity − w_ja − w_diss within 100× the drift measured
//! over these 20,000 steps ([`DRIFT_20K`]).
//!
//! About a minute per engine in release on a shared 2-core machine, so not part of the
//! README's test command: `.ci/run` runs it (`cargo test --release --test soak -- --ignored`).

use std::process::Command;

use serde_json::Value;

/// max |E(t) − E(0)| over the 20,000 steps, measured: 0.1721 (kernel) and 0.1719 (Rapier
/// f64), against a scale KE(0) + |PE(0)| + max |ΔPE_gravity| of 57.4 (3.0e-3 of it); the
/// resident memory was 6,104 → 6,104 kB (kernel) and 12,464 → 12,464 kB (Rapier).
const DRIFT_KERNEL: f64 = 0.1721;
/// See [`DRIFT_KERNEL`].
const DRIFT_RAPIER: f64 = 0.1719;

fn soak(engine: &str, drift_measured: f64) {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/soak/pile_1000.json");
    let out = Command::new(env!("CARGO_BIN_EXE_rapier-dem"))
        .args(["soak", scene, "--engine", engine, "--steps", "20000"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{engine}: {:?}: {stderr}", out.status);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    println!("{engine}: {v}");
    fn finite(v: &Value) -> bool {
        match v {
            Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
            Value::Array(a) => a.iter().all(finite),
            Value::Object(o) => o.values().all(finite),
            Value::Null => false,
            _ => true,
        }
    }
    assert!(
        finite(&v) && v["finite"] == Value::Bool(true),
        "{engine}: {v}"
    );
    assert_eq!(v["steps"].as_u64(), Some(20000));
    assert_eq!(v["grains"].as_u64(), Some(1000));
    let m = &v["memory"];
    let (at_1000, end) = (
        m["step_1000_kb"].as_f64().unwrap(),
        m["end_kb"].as_f64().unwrap(),
    );
    assert!(at_1000 > 0.0, "{engine}: no VmRSS: {m}");
    assert!(
        end <= 1.05 * at_1000,
        "{engine}: resident memory grew from {at_1000} kB at step 1000 to {end} kB"
    );
    let drift = v["energy"]["drift_abs"].as_f64().unwrap();
    assert!(
        drift <= 100.0 * drift_measured,
        "{engine}: energy drift {drift:e} above 100 × the measured {drift_measured:e}"
    );
}

#[test]
#[ignore = "about a minute per engine: .ci/run runs it (cargo test --release --test soak -- --ignored)"]
fn soak_20k_kernel() {
    soak("kernel", DRIFT_KERNEL);
}

#[test]
#[ignore = "about a minute per engine: .ci/run runs it (cargo test --release --test soak -- --ignored)"]
fn soak_20k_rapier() {
    soak("rapier", DRIFT_RAPIER);
}
