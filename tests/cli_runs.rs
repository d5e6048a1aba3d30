//! `run` output of the corrected law: work tallies in every snapshot, equal across engines,
//! and KE + PE − w_ja − w_diss conserved; the LAMMPS law prints exactly the contract's keys.

use std::process::Command;

use serde_json::{json, Value};

fn scene(model: &str, c_n: f64) -> Value {
    let sq = |x: f64, y: f64, vx: f64, w: f64| {
        json!({"center": [x, y], "theta": 0.1 * x, "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
               "rounded_radius": 0.05, "mass": 1.0, "velocity": [vx, 0.0], "omega": w})
    };
    let disk = |x: f64, y: f64, r: f64, vx: f64, vy: f64| {
        json!({"center": [x, y], "vertices": [[0.0, 0.0]], "rounded_radius": r, "mass": 1.0,
               "velocity": [vx, vy], "omega": 0.4})
    };
    // Disks on and against a slab: every interaction changes continuously (no corner of one
    // polygon passes another's: those switch the contact model's rules, see the validation
    // audit), so KE + PE − w_ja − w_diss is conserved to O(dt²).
    let slab = json!({"center": [0.0, -0.45], "vertices": [[-2.0, -0.4], [2.0, -0.4], [2.0, 0.4], [-2.0, 0.4]],
                      "rounded_radius": 0.05, "mass": 4.0, "velocity": [0.05, 0.0]});
    let _ = sq;
    json!({
        "model": model,
        "params": {"c_n": c_n, "c_t": 0.5, "mu": 0.3, "delta_ua": 0.2, "cutoff": 0.1, "k_n": 1000.0, "k_na": 50.0},
        "bodies": [slab, disk(-0.6, 0.33, 0.35, 0.3, -0.2), disk(0.1, 0.32, 0.3, -0.3, -0.1), disk(-0.25, 0.95, 0.3, 0.0, -0.3), disk(1.2, 0.5, 0.25, -0.4, -0.3)],
        "steps": 2000, "dt": 1e-4, "snapshot_every": 500
    })
}

fn run(scene: &Value, engine: &str) -> Value {
    // One file per scene and engine: the tests of this file run in parallel.
    let text = scene.to_string();
    let tag = text.bytes().fold(0xcbf29ce484222325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100000001b3)
    });
    let path = std::env::temp_dir().join(format!(
        "rapier-dem-run-{}-{engine}-{tag:x}.json",
        std::process::id()
    ));
    std::fs::write(&path, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rapier-dem"))
        .args(["run", path.to_str().unwrap(), "--engine", engine])
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&path);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn fraige_run_reports_work_tallies_and_conserves_the_corrected_energy() {
    let out = run(&scene("fraige", 0.0), "kernel");
    let snaps = out["snapshots"].as_array().unwrap();
    assert_eq!(snaps.len(), 5);
    let conserved: Vec<f64> = snaps
        .iter()
        .map(|s| {
            s["ke"].as_f64().unwrap() + s["pe"].as_f64().unwrap()
                - s["w_ja"].as_f64().unwrap()
                - s["w_diss"].as_f64().unwrap()
        })
        .collect();
    let w_diss = snaps.last().unwrap()["w_diss"].as_f64().unwrap();
    assert!(w_diss < -1e-4, "friction must dissipate: {w_diss}");
    for c in &conserved {
        assert!(
            (c - conserved[0]).abs() < 1e-4 * conserved[0].abs().max(1.0),
            "{conserved:?}"
        );
    }
}

#[test]
fn work_tallies_agree_between_kernel_and_rapier_engines() {
    let s = scene("fraige", 2.0);
    let (k, r) = (run(&s, "kernel"), run(&s, "rapier"));
    for (a, b) in k["snapshots"]
        .as_array()
        .unwrap()
        .iter()
        .zip(r["snapshots"].as_array().unwrap())
    {
        for key in ["w_ja", "w_diss", "pe", "ke"] {
            let (x, y) = (a[key].as_f64().unwrap(), b[key].as_f64().unwrap());
            // Measured: 4.4e-15 (pe) relative to max(1, |value|).
            assert!(
                (x - y).abs() <= 5e-13 * x.abs().max(1.0),
                "step {}: {key} kernel {x} rapier {y}",
                a["step"]
            );
        }
    }
}

#[test]
fn lammps_run_prints_exactly_the_contract_keys() {
    let out = run(&scene("lammps-2025", 0.5), "kernel");
    let keys: Vec<&String> = out["snapshots"][1].as_object().unwrap().keys().collect();
    assert_eq!(
        keys,
        ["bodies", "ke", "pe", "step", "time"]
            .iter()
            .collect::<Vec<_>>()
    );
}
