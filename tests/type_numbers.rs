//! Memory follows the type pairs a scene uses, not its largest type number: a two-body scene
//! of type 4096 or 4,000,000,000 runs in a few MB, and no type argument of the API panics,
//! overflows or aborts.

use std::process::Command;

use rapier_dem::kernel::{CoeffTable, PairCoeff};
use serde_json::{json, Value};

fn two_disks(t0: u64, t1: u64, pair: Option<[u64; 2]>) -> Value {
    let mut s = json!({
        "model": "lammps-2025",
        "params": {"c_n": 0.1, "c_t": 0.1, "mu": 0.1, "delta_ua": 0.5, "cutoff": 0.1,
                   "k_n": 100.0, "k_na": 2.0},
        "bodies": [
            {"center": [0.0, 0.0], "vertices": [[0, 0]], "rounded_radius": 0.5, "mass": 1.0,
             "type": t0},
            {"center": [0.95, 0.1], "vertices": [[0, 0]], "rounded_radius": 0.5, "mass": 1.0,
             "velocity": [-0.1, 0.0], "type": t1}
        ],
        "steps": 100, "dt": 0.001, "snapshot_every": 50
    });
    if let Some(types) = pair {
        s["pair_coeff"] = json!([{"types": types, "k_n": 70.0, "k_na": 1.5}]);
    }
    s
}

fn cli(name: &str, scene: &Value, args: &[&str]) -> (i32, String, String) {
    let path = std::env::temp_dir().join(format!(
        "rapier-dem-types-{}-{name}-{}.json",
        std::process::id(),
        args.join("-")
    ));
    std::fs::write(&path, scene.to_string()).unwrap();
    let mut full = vec![args[0].to_string(), path.display().to_string()];
    full.extend(args[1..].iter().map(|s| s.to_string()));
    let out = Command::new(env!("CARGO_BIN_EXE_rapier-dem"))
        .args(&full)
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&path);
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Peak memory in MB that `rapier-dem bench` reports for its own process (Linux VmHWM).
fn bench_peak_mb(name: &str, scene: &Value, engine: &str) -> f64 {
    let (code, out, err) = cli(name, scene, &["bench", "--engine", engine]);
    assert_eq!(code, 0, "{name} {engine}: {err}");
    let line = out
        .lines()
        .find(|l| l.starts_with("peak memory:"))
        .unwrap_or_else(|| panic!("no peak memory line: {out}"));
    line.split_whitespace().nth(2).unwrap().parse().unwrap()
}

#[test]
fn large_type_numbers_cost_no_memory() {
    for t in [4096u64, 4_000_000_000] {
        let scene = two_disks(1, t, Some([1, t]));
        for engine in ["kernel", "rapier", "rapier-f32"] {
            let mb = bench_peak_mb(&format!("t{t}"), &scene, engine);
            println!("type {t}, {engine}: peak memory {mb} MB");
            assert!(mb < 10.0, "type {t}, {engine}: peak memory {mb} MB");
        }
    }
}

#[test]
fn a_large_type_number_gives_the_same_run_as_a_small_one() {
    // Type 2 and type 4,000,000,000 with the same pair_coeff: the same forces and run.
    let small = two_disks(1, 2, Some([2, 1]));
    let large = two_disks(1, 4_000_000_000, Some([4_000_000_000, 1]));
    for args in [
        &["forces"][..],
        &["run", "--engine", "kernel"],
        &["run", "--engine", "rapier"],
    ] {
        let (c1, a, e1) = cli("small", &small, args);
        let (c2, b, e2) = cli("large", &large, args);
        assert_eq!((c1, c2), (0, 0), "{args:?}: {e1} {e2}");
        assert_eq!(a, b, "{args:?}");
    }
    // and the pair coefficient is the one used (not the default)
    let (_, d, _) = cli("default", &two_disks(1, 2, None), &["forces"]);
    let (_, s, _) = cli("small", &small, &["forces"]);
    assert_ne!(d, s);
}

#[test]
fn coefficient_tables_of_any_type_number() {
    let d = PairCoeff {
        k_n: 100.0,
        k_na: 2.0,
    };
    let c = PairCoeff {
        k_n: 50.0,
        k_na: 1.0,
    };
    // A table declared for 100,000 or u32::MAX + 1 types holds nothing until set.
    let mut t = CoeffTable::new(100_000, d);
    assert!(t.set(99_999, 7, c));
    assert_eq!(t.get(7, 99_999), c);
    assert_eq!(t.get(99_999, 99_999), d);
    let mut t = CoeffTable::new(u32::MAX as usize + 1, d);
    assert!(t.set(u32::MAX, u32::MAX, c));
    assert!(t.set(u32::MAX, 1, c));
    assert_eq!(t.get(u32::MAX, u32::MAX), c);
    assert_eq!(t.get(1, u32::MAX), c);
    assert_eq!(t.get(2, u32::MAX), d);
    let _ = CoeffTable::new(usize::MAX, d);
}

#[cfg(feature = "f64")]
#[test]
fn stage_pair_coefficients_of_any_type_number() {
    use rapier_dem::kernel::PairStyle;
    use rapier_dem::rapier::f64::DemStage;
    let style = PairStyle {
        c_n: 0.1,
        c_t: 0.1,
        mu: 0.1,
        delta_ua: 0.5,
        cutoff: 0.1,
    };
    let mut stage = DemStage::new(
        style,
        PairCoeff {
            k_n: 100.0,
            k_na: 2.0,
        },
    )
    .unwrap();
    let c = PairCoeff {
        k_n: 50.0,
        k_na: 1.0,
    };
    for (i, j) in [(u32::MAX, u32::MAX), (100_000, 3), (4096, 1), (1, 1)] {
        let _ = stage.set_pair_coeff(i, j, c);
    }
}

#[test]
fn many_pair_coeff_entries_load_in_proportion() {
    // A scene with 200,000 pair_coeff entries, each sorting before the previous one:
    // loaded and run in well under 10 s.
    let mut s = two_disks(1, 2, None);
    let entries: Vec<Value> = (0..200_000u64)
        .map(|k| json!({"types": [200_000 - k, 200_001 + k], "k_n": 70.0, "k_na": 1.5}))
        .collect();
    s["pair_coeff"] = json!(entries);
    let t0 = std::time::Instant::now();
    let (code, _, err) = cli("many", &s, &["forces"]);
    assert_eq!(code, 0, "{err}");
    assert!(t0.elapsed().as_secs() < 10, "{:?}", t0.elapsed());
}

#[test]
fn export_refuses_types_lammps_cannot_hold() {
    let s = two_disks(1, 5000, None);
    let dir = std::env::temp_dir().join(format!("rapier-dem-types-export-{}", std::process::id()));
    let path = dir.with_extension("json");
    std::fs::write(&path, s.to_string()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rapier-dem"))
        .args([
            "export-lammps",
            path.to_str().unwrap(),
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&path);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("type 5000") && err.contains("4096"), "{err}");
    assert!(!dir.exists());
}
