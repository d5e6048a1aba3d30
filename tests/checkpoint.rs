//! Checkpoint and resume (issue: long runs that lose nothing): a run killed with SIGKILL in
//! the middle and resumed from its last checkpoint prints the uninterrupted run's output byte
//! for byte, kernel and Rapier engines, for another thread count than the first try; the
//! kernel's memory order and Verlet anchors are part of the state (without them a resumed run
//! differs); checkpoints of another run, torn or edited files and bad options are refused
//! with exit 2.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_rapier-dem")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rapier-dem-ck-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A cohesive pile with friction history in a box of fixed walls: squares, pentagons, disks
/// and rods of two types, falling and settling (contacts switch all the time); `periodic`:
/// the 2025 law in a box periodic in x (pairs through the boundary, whose roles depend on the
/// Verlet list's build).
fn pile(n: usize, steps: u64, periodic: bool) -> Value {
    let mut bodies = vec![];
    let wall = |cx: f64, cy: f64, w: f64, h: f64| {
        json!({"center": [cx, cy], "vertices": [[-w, -h], [w, -h], [w, h], [-w, h]],
               "rounded_radius": 0.05, "mass": 1.0, "fixed": true})
    };
    let cols = 12;
    let width = cols as f64 * 1.1;
    bodies.push(wall(width / 2.0, -0.5, width / 2.0 + 1.0, 0.3));
    if !periodic {
        bodies.push(wall(-0.8, 8.0, 0.3, 9.0));
        bodies.push(wall(width + 0.8, 8.0, 0.3, 9.0));
    }
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for k in 0..n {
        let (i, j) = (k % cols, k / cols);
        let vertices = match k % 4 {
            0 => json!([[-0.4, -0.4], [0.4, -0.4], [0.4, 0.4], [-0.4, 0.4]]),
            1 => {
                let v: Vec<[f64; 2]> = (0..5)
                    .map(|m| {
                        let a = m as f64 * std::f64::consts::TAU / 5.0;
                        [0.42 * a.cos(), 0.42 * a.sin()]
                    })
                    .collect();
                json!(v)
            }
            2 => json!([[0.0, 0.0]]),
            _ => json!([[-0.4, 0.0], [0.4, 0.0]]),
        };
        let radius = if k % 4 == 2 { 0.42 } else { 0.08 };
        bodies.push(json!({
            "center": [0.55 + 1.1 * i as f64 + 0.1 * (rnd() - 0.5), 0.6 + 1.05 * j as f64],
            "theta": 3.0 * (rnd() - 0.5),
            "vertices": vertices, "rounded_radius": radius,
            "mass": 0.8 + 0.4 * rnd(), "type": 1 + (k % 2),
            "velocity": [rnd() - 0.5, -rnd()], "omega": rnd() - 0.5
        }));
    }
    let mut scene = json!({
        "model": if periodic { "lammps-2025" } else { "fraige" },
        "params": {"c_n": 2.0, "c_t": 1.0, "mu": 0.4, "delta_ua": 0.5, "cutoff": 0.1,
                   "k_n": 2000.0, "k_na": 20.0},
        "pair_coeff": [{"types": [1, 2], "k_n": 1500.0, "k_na": 10.0}],
        "gravity": [0.0, -9.81],
        "bodies": bodies,
        "steps": steps, "dt": 5e-4, "snapshot_every": 250
    });
    if periodic {
        scene["box"] = json!({"lo": [0.0, -1.0], "hi": [width, 40.0], "periodic": [true, false]});
        scene["params"]["c_n"] = json!(0.5);
    } else {
        scene["history"] = json!({});
    }
    scene
}

fn write_scene(dir: &Path, name: &str, scene: &Value) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string(scene).unwrap()).unwrap();
    p
}

fn run(args: &[&str]) -> std::process::Output {
    Command::new(bin()).args(args).output().unwrap()
}

fn ok_stdout(args: &[&str]) -> Vec<u8> {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// Starts `args`, waits until `checkpoint` has been written at least `writes` times (its
/// modification changes), kills the process with SIGKILL and returns how long it ran.
fn kill_after_checkpoints(args: &[&str], checkpoint: &Path, writes: usize) -> Duration {
    let t0 = Instant::now();
    let mut child = Command::new(bin())
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut seen = 0;
    let mut last = None;
    while seen < writes {
        if let Ok(meta) = std::fs::metadata(checkpoint) {
            let stamp = (meta.modified().ok(), meta.len());
            if last != Some(stamp) {
                last = Some(stamp);
                seen += 1;
            }
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before {writes} checkpoints: make it longer");
        }
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "no checkpoint in 300 s"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    let status = child.wait().unwrap();
    assert!(!status.success(), "killed, not finished");
    t0.elapsed()
}

fn killed_and_resumed(engine: &str, n: usize, steps: u64, every: u64, periodic: bool) {
    let dir = scratch(&format!("{engine}-{periodic}"));
    let scene = write_scene(&dir, "pile.json", &pile(n, steps, periodic));
    let scene = scene.to_str().unwrap();
    let reference = ok_stdout(&["run", scene, "--engine", engine, "--threads", "1"]);
    let ck = dir.join("run.ck");
    let cks = ck.to_str().unwrap();
    let every = every.to_string();
    let args = [
        "run",
        scene,
        "--engine",
        engine,
        "--threads",
        "2",
        "--checkpoint",
        cks,
        "--checkpoint-every",
        &every,
    ];
    let ran = kill_after_checkpoints(&args, &ck, 2);
    let bytes = std::fs::metadata(&ck).unwrap().len();
    // Resumed on another thread count, checkpointing on into the same file.
    let resumed = ok_stdout(&[
        "run",
        scene,
        "--engine",
        engine,
        "--threads",
        "1",
        "--resume",
        cks,
        "--checkpoint",
        cks,
        "--checkpoint-every",
        &every,
    ]);
    eprintln!(
        "{engine} (periodic {periodic}): killed after {:.2} s, checkpoint {bytes} bytes, \
         output {} bytes",
        ran.as_secs_f64(),
        reference.len()
    );
    assert!(
        resumed == reference,
        "{engine}: the resumed output differs from the uninterrupted run's"
    );
    // Resuming from the last checkpoint of a finished run gives the same output again.
    let again = ok_stdout(&["run", scene, "--engine", engine, "--resume", cks]);
    assert!(again == reference, "{engine}: second resume differs");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_killed_kernel_run_resumes_to_the_same_bytes() {
    killed_and_resumed("kernel", 240, 6000, 500, false);
}

#[test]
fn a_killed_periodic_2025_kernel_run_resumes_to_the_same_bytes() {
    killed_and_resumed("kernel", 120, 6000, 500, true);
}

#[test]
fn a_killed_rapier_run_resumes_to_the_same_bytes() {
    killed_and_resumed("rapier", 120, 3000, 250, false);
}

#[test]
fn a_killed_periodic_2025_rapier_run_resumes_to_the_same_bytes() {
    killed_and_resumed("rapier", 96, 3000, 250, true);
}

#[test]
fn a_killed_rapier_f32_run_resumes_to_the_same_bytes() {
    killed_and_resumed("rapier-f32", 60, 2000, 250, false);
}

/// Exit 2 with a message naming the problem.
fn refused(args: &[&str], needle: &str) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
}

#[test]
fn checkpoints_of_another_run_and_damaged_files_are_refused() {
    let dir = scratch("refusals");
    let a = write_scene(&dir, "a.json", &pile(24, 400, false));
    let mut other = pile(24, 400, false);
    other["bodies"][5]["mass"] = json!(1.5);
    let b = write_scene(&dir, "b.json", &other);
    let ck = dir.join("a.ck");
    let (a, b, cks) = (
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        ck.to_str().unwrap(),
    );
    ok_stdout(&["run", a, "--checkpoint", cks, "--checkpoint-every", "100"]);
    refused(&["run", b, "--resume", cks], "another run");
    refused(&["run", a, "--engine", "rapier", "--resume", cks], "engine");
    let bytes = std::fs::read(&ck).unwrap();
    let torn = dir.join("torn.ck");
    std::fs::write(&torn, &bytes[..bytes.len() / 2]).unwrap();
    refused(&["run", a, "--resume", torn.to_str().unwrap()], "torn");
    let mut flipped = bytes.clone();
    let mid = flipped.len() / 2;
    flipped[mid] ^= 0x10;
    let edited = dir.join("edited.ck");
    std::fs::write(&edited, &flipped).unwrap();
    refused(
        &["run", a, "--resume", edited.to_str().unwrap()],
        "checksum",
    );
    refused(&["run", a, "--resume", a], "not a rapier-dem checkpoint");
    refused(
        &[
            "run",
            a,
            "--resume",
            dir.join("missing.ck").to_str().unwrap(),
        ],
        "cannot read",
    );
    refused(&["run", a, "--checkpoint", cks], "--checkpoint-every");
    refused(
        &["run", a, "--checkpoint", cks, "--checkpoint-every", "0"],
        ">= 1",
    );
    refused(&["run", a, "--threads", "0"], "--threads");
    let _ = std::fs::remove_dir_all(&dir);
}
