//! Rerun recordings read back by Rerun's own decoder equal the simulation (feature `rerun`).
#![cfg(feature = "rerun")]

use std::path::PathBuf;
use std::process::Command;

use rapier_dem::app::record::{record_scene, scene_info, RecordRun};
use rapier_dem::app::run::{run_kernel, RunOutput};
use rapier_dem::app::scene::Scene;
use rapier_dem::kernel::{BodyState, RotationRule};
use rapier_dem::record::rerun::{
    read_recording, RecordError, Recorder, RecordingContents, ENTITY_BOX, ENTITY_CENTERS,
    ENTITY_CONTACT_FORCES, ENTITY_DISKS, ENTITY_DISK_IMAGES, ENTITY_IMAGES, ENTITY_KE_ROT,
    ENTITY_KE_TRANS, ENTITY_NUM_CONTACTS, ENTITY_OUTLINES, ENTITY_PE, ENTITY_TOTAL,
    ENTITY_VELOCITIES, ENTITY_WALLS, ENTITY_WORK_DISS, ENTITY_WORK_JA,
};
use rapier_dem::record::Frame;

fn tmp(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("record-{}-{name}", std::process::id()))
}

/// Squares, a disk and a rod falling on a fixed floor, cohesive: contacts of both regimes.
fn scene_json() -> String {
    let sq = |x: f64, y: f64, th: f64| {
        serde_json::json!({"center": [x, y], "theta": th,
            "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
            "rounded_radius": 0.1, "mass": 1.0, "velocity": [0.3, -0.5], "omega": 0.7})
    };
    let mut bodies = vec![
        sq(-1.5, 0.75, 0.0),
        sq(0.0, 0.8, 0.3),
        sq(1.5, 2.0, -0.4),
        sq(0.2, 2.1, 0.1),
    ];
    bodies.push(
        serde_json::json!({"center": [-1.2, 2.3], "vertices": [[0.0, 0.0]],
        "rounded_radius": 0.4, "mass": 0.8, "type": 2}),
    );
    bodies.push(serde_json::json!({"center": [1.4, 0.7], "theta": 0.2,
        "vertices": [[-0.6, 0.0], [0.6, 0.0]], "rounded_radius": 0.15, "mass": 0.5, "type": 2}));
    bodies.push(serde_json::json!({"center": [0.0, -0.3],
        "vertices": [[-4.0, -0.2], [4.0, -0.2], [4.0, 0.2], [-4.0, 0.2]],
        "rounded_radius": 0.1, "mass": 1.0, "fixed": true}));
    serde_json::json!({
        "params": {"c_n": 0.5, "c_t": 0.2, "mu": 0.3, "delta_ua": 0.5, "cutoff": 0.1, "k_n": 500.0, "k_na": 5.0},
        "gravity": [0.0, -2.0],
        "bodies": bodies,
        "steps": 1003, "dt": 0.001, "snapshot_every": 100
    })
    .to_string()
}

fn scene() -> Scene {
    Scene::from_json(&scene_json(), "test").expect("valid scene")
}

/// Rerun stores positions as f32: a centre reads back as exactly the f32 nearest the run's.
fn f32_close(a: f32, b: f64) -> bool {
    a == b as f32
}

/// The energies read back (f64 scalars; ke is logged as its translational and rotational
/// parts) against the run's, relative to max(1, |value|): measured at most 2.3e-16 (one
/// rounding of the sum), bound about 100× that.
const ENERGY_READ_BACK: f64 = 2.5e-14;

/// Centres and energies read back equal the run's snapshots at every logged step: centres
/// exactly (as f32), pe and the work tallies bit for bit, ke and the total to
/// [`ENERGY_READ_BACK`].
fn check_against(rec: &RecordingContents, run: &RunOutput, n_bodies: usize) {
    let steps: Vec<i64> = run.snapshots.iter().map(|s| s.step as i64).collect();
    assert_eq!(rec.steps(), steps, "logged steps");
    for s in &run.snapshots {
        let step = s.step as i64;
        let centers = rec.centers(step).expect("centres at a logged step");
        assert_eq!(
            centers.len(),
            n_bodies,
            "one centre per body at step {step}"
        );
        for (k, (c, b)) in centers.iter().zip(&s.bodies).enumerate() {
            assert!(
                f32_close(c[0], b.center[0]) && f32_close(c[1], b.center[1]),
                "step {step} body {k}: read back {c:?}, simulated {:?}",
                b.center
            );
        }
        let kt = rec.scalar(ENTITY_KE_TRANS, step).expect("ke_trans");
        let kr = rec.scalar(ENTITY_KE_ROT, step).expect("ke_rot");
        let pe = rec.scalar(ENTITY_PE, step).expect("pe");
        let total = rec.scalar(ENTITY_TOTAL, step).expect("total");
        let tol = ENERGY_READ_BACK * s.ke.abs().max(1.0);
        assert!(
            (kt + kr - s.ke).abs() <= tol,
            "step {step}: ke {} vs {}",
            kt + kr,
            s.ke
        );
        assert_eq!(pe, s.pe, "step {step}: pe");
        assert!((total - (s.ke + s.pe)).abs() <= ENERGY_READ_BACK * total.abs().max(1.0));
        // The corrected law's work tallies (this scene uses the default law).
        let (w_ja, w_diss) = (
            s.w_ja.expect("w_ja in run"),
            s.w_diss.expect("w_diss in run"),
        );
        let (r_ja, r_diss) = (
            rec.scalar(ENTITY_WORK_JA, step).expect("work_ja"),
            rec.scalar(ENTITY_WORK_DISS, step).expect("work_diss"),
        );
        assert_eq!(
            r_ja.to_bits(),
            w_ja.to_bits(),
            "step {step}: w_ja {r_ja} vs {w_ja}"
        );
        assert_eq!(
            r_diss.to_bits(),
            w_diss.to_bits(),
            "step {step}: w_diss {r_diss} vs {w_diss}"
        );
        let t_ns = rec.sim_time_ns.get(&step).copied().expect("sim_time");
        assert_eq!(t_ns, (s.time * 1e9).round() as i64, "step {step}: sim_time");
    }
}

#[test]
fn kernel_recording_reads_back_equal() {
    let scene = scene();
    let spec = scene.run_spec("test").unwrap();
    let out = tmp("kernel.rrd");
    let run = RecordRun {
        every: Some(250),
        progress: false,
        ..RecordRun::new(&out)
    };
    let summary = record_scene(&scene, spec, &run).expect("recorded");
    assert_eq!(
        summary.frames, 6,
        "steps 0, 250, 500, 750, 1000 and the last, 1003"
    );
    assert_eq!(summary.last_step, 1003);
    assert!(summary.bytes > 0);
    let back = read_recording(&out).expect("read back");
    let expected = run_kernel(&scene, spec.steps, spec.dt, 250, RotationRule::Richardson);
    check_against(&back, &expected, scene.bodies.len());

    // One entity per kind, never one per body.
    for e in [
        ENTITY_CENTERS,
        ENTITY_OUTLINES,
        ENTITY_DISKS,
        ENTITY_VELOCITIES,
        ENTITY_CONTACT_FORCES,
        ENTITY_WALLS,
    ] {
        assert!(
            back.entities.contains(&format!("/{e}")),
            "missing {e}: {:?}",
            back.entities
        );
    }
    assert!(
        back.entities.iter().all(|e| !e.contains("body_")),
        "{:?}",
        back.entities
    );
    assert!(back.has_blueprint, "blueprint stored");
    let doc = back.texts.get("/").expect("scene text at the root");
    assert!(doc.contains("dt") && doc.contains("k_n"), "{doc}");
    // Outlines: 5 moving non-disk bodies (4 squares, closed = 5 points; 1 rod, 2 points).
    let strips = &back.strips[&format!("/{ENTITY_OUTLINES}")][&0];
    assert_eq!(
        strips.iter().map(Vec::len).collect::<Vec<_>>(),
        vec![5, 5, 5, 5, 2]
    );
    // The disk's position is its centre.
    let disk = back.points[&format!("/{ENTITY_DISKS}")][&500][0];
    assert!(f32_close(
        disk[0],
        expected.snapshots[2].bodies[4].center[0]
    ));
    // Contacts happened (the pile lands on the floor).
    assert!(back.scalar(ENTITY_NUM_CONTACTS, 1003).unwrap() > 0.0);
}

#[cfg(any(feature = "f64", feature = "f32"))]
fn rapier_case(
    engine: rapier_dem::app::run::Engine,
    name: &str,
    expected: impl Fn(&Scene, rapier_dem::app::scene::RunSpec) -> RunOutput,
) {
    let scene = scene();
    let spec = scene.run_spec("test").unwrap();
    let out = tmp(name);
    let run = RecordRun {
        engine,
        progress: false,
        ..RecordRun::new(&out)
    };
    record_scene(&scene, spec, &run).expect("recorded");
    let back = read_recording(&out).expect("read back");
    check_against(&back, &expected(&scene, spec), scene.bodies.len());
}

#[cfg(feature = "f64")]
#[test]
fn rapier_recording_reads_back_equal() {
    rapier_case(
        rapier_dem::app::run::Engine::Rapier,
        "rapier.rrd",
        |s, spec| rapier_dem::app::rapier_f64::run_scene(s, spec).expect("rapier run"),
    );
}

#[cfg(feature = "f32")]
#[test]
fn rapier_f32_recording_reads_back_equal() {
    rapier_case(
        rapier_dem::app::run::Engine::RapierF32,
        "rapier-f32.rrd",
        |s, spec| rapier_dem::app::rapier_f32::run_scene(s, spec).expect("rapier-f32 run"),
    );
}

#[test]
fn recorder_api_logs_plain_frames() {
    let scene = scene();
    let info = scene_info(&scene, 0.001, "plain frames");
    let out = tmp("plain.rrd");
    let mut rec = Recorder::create(&out, "rapier-dem-test", &info).unwrap();
    let mut states: Vec<BodyState> = scene.states.clone();
    for step in [0u64, 10, 20] {
        for s in &mut states {
            s.center.x += 0.125;
        }
        let frame = Frame {
            step,
            time: step as f64 * 0.001,
            bodies: &states,
            contacts: &[],
            kinetic_translational: 1.0,
            kinetic_rotational: 0.5,
            pair_energy: -0.25,
            work_ja: 0.0,
            work_diss: 0.0,
        };
        rec.log(&frame).unwrap();
    }
    // A frame with the wrong number of bodies or a NaN is refused, not a panic.
    let short = Frame {
        bodies: &states[..2],
        ..Frame {
            step: 30,
            time: 0.03,
            bodies: &states,
            contacts: &[],
            kinetic_translational: 0.0,
            kinetic_rotational: 0.0,
            pair_energy: 0.0,
            work_ja: 0.0,
            work_diss: 0.0,
        }
    };
    assert!(matches!(
        rec.log(&short),
        Err(RecordError::BodyCount {
            expected: 7,
            got: 2,
            ..
        })
    ));
    let mut bad = states.clone();
    bad[3].center.y = f64::NAN;
    let nan = Frame {
        bodies: &bad,
        ..short
    };
    assert!(matches!(rec.log(&nan), Err(RecordError::NonFinite { .. })));
    assert_eq!(rec.finish().unwrap().frames, 3);
    let back = read_recording(&out).unwrap();
    assert_eq!(back.steps(), vec![0, 10, 20]);
    assert_eq!(back.scalar(ENTITY_TOTAL, 20), Some(1.25));
    let c = back.centers(20).unwrap();
    assert!(f32_close(c[6][0], scene.states[6].center.x + 0.375));
}

#[test]
fn bad_inputs_are_errors() {
    let scene = scene();
    let spec = scene.run_spec("test").unwrap();
    let run = RecordRun {
        every: Some(0),
        progress: false,
        ..RecordRun::new(tmp("zero.rrd"))
    };
    assert!(matches!(
        record_scene(&scene, spec, &run),
        Err(RecordError::Invalid(_))
    ));
    // A directory where the file should be.
    let dir = tmp("a-directory.rrd");
    std::fs::create_dir_all(&dir).unwrap();
    let run = RecordRun {
        progress: false,
        ..RecordRun::new(&dir)
    };
    assert!(record_scene(&scene, spec, &run).is_err());
    assert!(read_recording(tmp("missing.rrd")).is_err());
    let garbage = tmp("garbage.rrd");
    std::fs::write(&garbage, b"not an rrd file at all").unwrap();
    assert!(read_recording(&garbage).is_err());
}

#[test]
fn cli_record_verb() {
    let exe = env!("CARGO_BIN_EXE_rapier-dem");
    let scene_path = tmp("scene.json");
    std::fs::write(&scene_path, scene_json()).unwrap();
    let out = tmp("cli.rrd");
    let o = Command::new(exe)
        .args([
            "record",
            scene_path.to_str().unwrap(),
            "--engine",
            "kernel",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&o.stdout).expect("one JSON object on stdout");
    // Default K = snapshot_every = 100: steps 0, 100, ..., 1000 and the last step 1003.
    assert_eq!(summary["frames"], 12);
    let back = read_recording(&out).unwrap();
    let expected = run_kernel(&scene(), 1003, 0.001, 100, RotationRule::Richardson);
    check_against(&back, &expected, 7);

    let o = Command::new(exe)
        .args([
            "record",
            scene_path.to_str().unwrap(),
            "--every",
            "0",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "--every 0 is refused");
    let bad = tmp("bad.json");
    std::fs::write(&bad, "{\"params\": {}}").unwrap();
    let o = Command::new(exe)
        .args(["record", bad.to_str().unwrap(), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bad.json"));
}

/// A periodic run draws its box and, every frame, the images of the grains that straddle a
/// boundary: the image outline is the grain's outline shifted by the box length.
#[test]
fn periodic_recording_draws_box_and_images() {
    let sq = |x: f64, y: f64| {
        serde_json::json!({"center": [x, y], "theta": 0.3,
            "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
            "rounded_radius": 0.1, "mass": 1.0, "velocity": [0.2, 0.0]})
    };
    let json = serde_json::json!({
        "params": {"c_n": 0.5, "c_t": 0.2, "mu": 0.3, "delta_ua": 0.5, "cutoff": 0.1, "k_n": 500.0, "k_na": 5.0},
        "box": {"lo": [-2.0, -2.0], "hi": [2.0, 2.0], "periodic": [true, true]},
        // One square across x = 2 (its image at x - 4), one in the middle (no image), one
        // disk across y = -2 (its image at y + 4).
        "bodies": [sq(1.7, 0.0), sq(0.0, 0.2),
            {"center": [-0.3, -1.8], "vertices": [[0.0, 0.0]], "rounded_radius": 0.4, "mass": 0.8}],
        "steps": 10, "dt": 0.001, "snapshot_every": 10
    })
    .to_string();
    let scene = Scene::from_json(&json, "periodic").expect("valid scene");
    let spec = scene.run_spec("periodic").unwrap();
    let out = tmp("periodic.rrd");
    let run = RecordRun {
        every: Some(10),
        progress: false,
        ..RecordRun::new(&out)
    };
    record_scene(&scene, spec, &run).expect("recorded");
    let back = read_recording(&out).expect("read back");
    assert!(
        back.entities.contains(&format!("/{ENTITY_BOX}")),
        "{:?}",
        back.entities
    );
    for step in [0, 10] {
        let bodies = &back.strips[&format!("/{ENTITY_OUTLINES}")][&step];
        let images = &back.strips[&format!("/{ENTITY_IMAGES}")][&step];
        assert_eq!(images.len(), 1, "step {step}: one straddling square");
        assert_eq!(bodies[0].len(), images[0].len());
        for (p, q) in bodies[0].iter().zip(&images[0]) {
            assert!(
                (q[0] - (p[0] - 4.0)).abs() <= 4.0 * f32::EPSILON * 4.0,
                "{p:?} {q:?}"
            );
            assert_eq!(q[1], p[1]);
        }
        let disk = back.points[&format!("/{ENTITY_DISKS}")][&step][0];
        let image = &back.points[&format!("/{ENTITY_DISK_IMAGES}")][&step];
        assert_eq!(image.len(), 1, "step {step}: the disk's image");
        assert_eq!(image[0][0], disk[0]);
        assert!((image[0][1] - (disk[1] + 4.0)).abs() <= 4.0 * f32::EPSILON * 4.0);
    }
}
