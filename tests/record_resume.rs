//! Crash-safe recordings (feature `rerun`): a `record` in parts killed with SIGKILL leaves
//! only whole `.rrd` files, which `rerun rrd verify` accepts with its default checks (footers
//! included) and which hold every frame up to the last closed part; `--resume` removes the
//! parts after the checkpoint and goes on in new parts of the same Rerun recording, whose
//! frames then equal the uninterrupted recording's, frame for frame and number for number.
#![cfg(feature = "rerun")]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rapier_dem::record::parts::PartNames;
use rapier_dem::record::rerun::{read_recording, read_recording_parts, RecordingContents};
use serde_json::json;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_rapier-dem")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rapier-dem-rr-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A cohesive pile with friction history falling on a floor: `n` squares and disks.
fn scene(dir: &Path, n: usize, steps: u64) -> PathBuf {
    let mut bodies = vec![
        json!({"center": [6.0, -0.5], "vertices": [[-8, -0.3], [8, -0.3], [8, 0.3], [-8, 0.3]],
        "rounded_radius": 0.05, "mass": 1.0, "fixed": true}),
    ];
    for k in 0..n {
        let (i, j) = (k % 10, k / 10);
        let v = if k % 2 == 0 {
            json!([[-0.4, -0.4], [0.4, -0.4], [0.4, 0.4], [-0.4, 0.4]])
        } else {
            json!([[0.0, 0.0]])
        };
        bodies.push(
            json!({"center": [1.1 * i as f64 + 0.05 * j as f64, 0.6 + 1.05 * j as f64],
            "theta": 0.1 * k as f64, "vertices": v,
            "rounded_radius": if k % 2 == 0 { 0.08 } else { 0.45 }, "mass": 1.0,
            "velocity": [0.2, -0.5]}),
        );
    }
    let s = json!({"model": "fraige", "history": {},
        "params": {"c_n": 2.0, "c_t": 1.0, "mu": 0.4, "delta_ua": 0.5, "cutoff": 0.1, "k_n": 2000.0, "k_na": 20.0},
        "gravity": [0.0, -9.81], "bodies": bodies, "steps": steps, "dt": 5e-4, "snapshot_every": 20});
    let p = dir.join("scene.json");
    std::fs::write(&p, s.to_string()).unwrap();
    p
}

fn record(args: &[&str]) {
    let out = Command::new(bin())
        .arg("record")
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn verify(rerun: &Path, files: &[PathBuf]) {
    assert!(!files.is_empty());
    let out = Command::new(rerun)
        .args(["rrd", "verify"])
        .args(files)
        .env("RERUN_ANALYTICS", "0")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "rerun rrd verify {files:?}: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Steps with body centres, and the centres, of `bodies/centers`.
fn centers(c: &RecordingContents) -> &std::collections::BTreeMap<i64, Vec<[f32; 2]>> {
    &c.points["/bodies/centers"]
}

fn killed_and_resumed(engine: &str) {
    let Some(rerun) = common::external::rerun_cli() else {
        return;
    };
    let dir = scratch(engine);
    let sc = scene(&dir, 60, 4000);
    let sc = sc.to_str().unwrap();
    let whole = dir.join("whole.rrd");
    record(&[sc, "--engine", engine, "--out", whole.to_str().unwrap()]);
    let reference = read_recording(&whole).unwrap();
    assert_eq!(centers(&reference).len(), 201);

    let out = dir.join("run.rrd");
    let ck = dir.join("run.ck");
    let args = [
        "record",
        sc,
        "--engine",
        engine,
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "2",
        "--checkpoint",
        ck.to_str().unwrap(),
        "--checkpoint-every",
        "400",
        "--flush-every",
        "7",
    ];
    let names = PartNames::new(&out);
    // Killed once three parts are closed (two checkpoints and one flush, at least).
    let t0 = Instant::now();
    let mut child = Command::new(bin())
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    while names.present().len() < 3 || !ck.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was killed"
        );
        assert!(t0.elapsed() < Duration::from_secs(300));
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let parts = names.present();
    eprintln!(
        "{engine}: killed after {:.2} s with {} closed parts",
        t0.elapsed().as_secs_f64(),
        parts.len()
    );
    // Every .rrd left is whole (footer included), and holds every frame up to the last
    // closed part: a prefix of the reference's frames, equal to them.
    verify(&rerun, &parts);
    let killed = read_recording_parts(&out).unwrap();
    let got = centers(&killed);
    assert!(got.len() >= 14, "{} frames kept", got.len());
    let want: Vec<_> = centers(&reference).iter().take(got.len()).collect();
    assert!(
        got.iter().zip(&want).all(|(a, b)| a.0 == b.0 && a.1 == b.1),
        "kept frames differ"
    );

    // Resumed on one thread: the parts after the checkpoint are replaced; the whole
    // recording verifies and equals the uninterrupted one.
    record(&[
        sc,
        "--engine",
        engine,
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "1",
        "--resume",
        ck.to_str().unwrap(),
        "--checkpoint",
        ck.to_str().unwrap(),
        "--checkpoint-every",
        "400",
        "--flush-every",
        "7",
    ]);
    let parts = names.present();
    verify(&rerun, &parts);
    assert!(
        std::fs::read_dir(&dir).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".partial")),
        "a finished recording leaves no open part"
    );
    let resumed = read_recording_parts(&out).unwrap();
    assert!(
        centers(&resumed) == centers(&reference),
        "resumed frames differ"
    );
    for entity in [
        "/energy/total",
        "/energy/work_diss",
        "/stats/contacts",
        "/scales/force",
    ] {
        assert!(
            resumed.scalars[entity] == reference.scalars[entity],
            "{entity} differs"
        );
    }
    assert!(resumed.strips["/bodies/outlines"] == reference.strips["/bodies/outlines"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_killed_kernel_recording_is_whole_and_resumes() {
    killed_and_resumed("kernel");
}

#[test]
fn a_killed_rapier_recording_is_whole_and_resumes() {
    killed_and_resumed("rapier");
}
