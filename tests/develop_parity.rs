//! Parity with the rewritten LAMMPS pair style (`"model": "lammps-develop"`) on the fixtures
//! generated from its own source by the LAMMPS-develop oracle (`tests/fixtures/lammps-develop/`,
//! `tools/gen_develop_fixtures.py`).
//!
//! Forces, torques, energy and work: |ours − oracle| ≤ 1e-10 · max(1, largest |value| of that
//! quantity in the case). Trajectories (history, gravity): position and angle within 1e-9,
//! velocity and ω within 1e-8 up to step 1000, for the kernel and the Rapier engine (f64).

mod common;

use common::{compare_forces, compare_runs, read_fixture_in, scale, scene_of};
use rapier_dem::app::run::{forces_of, run_kernel, BodyForce, ForcesOutput, RunOutput};
use rapier_dem::app::sequence::{run_sequence, SequenceFile};
use rapier_dem::kernel::{Model, RotationRule};
use serde_json::Value;

const SET: &str = "lammps-develop";
const TOL: f64 = 1e-10;

fn force_cases(file: &str, min_cases: usize) {
    let cases = read_fixture_in(SET, file);
    let cases = cases.as_array().expect("a list of cases");
    assert!(cases.len() >= min_cases, "{file}: {} cases", cases.len());
    let (mut worst, mut failures, mut history) = (0.0f64, vec![], 0);
    for case in cases {
        let name = case["name"].as_str().unwrap().to_string();
        let scene = scene_of(case, &name);
        assert_eq!(scene.model, Model::LammpsDevelop, "{name}");
        history += scene.history.is_some() as usize;
        let expected: ForcesOutput = serde_json::from_value(case["expected"].clone()).unwrap();
        // One setup evaluation does no work: the oracle's "w" is [0, 0].
        let w = &case["expected"]["w"];
        assert!(
            w[0].as_f64() == Some(0.0) && w[1].as_f64() == Some(0.0),
            "{name}: {w}"
        );
        match compare_forces(&forces_of(&scene), &expected, TOL) {
            Ok(w) => worst = worst.max(w),
            Err(e) => failures.push(format!("{name}: {e}")),
        }
    }
    eprintln!(
        "{file}: {} cases ({history} with history), worst {worst:.3e}",
        cases.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(history > 0, "{file}: no case with history");
}

#[test]
fn two_body_cases_match_the_develop_source() {
    force_cases("two_body.json", 300);
}

#[test]
fn many_body_scenes_match_the_develop_source() {
    force_cases("many_body.json", 3);
}

fn frame_forces(f: &Value) -> ForcesOutput {
    ForcesOutput {
        pe: f["pe"].as_f64().unwrap(),
        bodies: serde_json::from_value::<Vec<BodyForce>>(f["bodies"].clone()).unwrap(),
    }
}

fn sequence(name: &str) {
    let case = read_fixture_in(SET, &format!("sequences/{name}.json"));
    let seq: SequenceFile = serde_json::from_value(case["sequence"].clone()).unwrap();
    assert!(
        seq.states.len() >= 500,
        "{name}: {} states",
        seq.states.len()
    );
    assert!(seq.scene.history.is_some(), "{name}: no history");
    let ours = run_sequence(&seq, name).unwrap();
    let frames = case["expected"]["frames"].as_array().unwrap();
    assert_eq!(ours.frames.len(), frames.len());
    // Work is compared on the scale of the whole sequence, as the forces per frame.
    let ws = [0, 1].map(|q| scale(frames.iter().map(|f| f["w"][q].as_f64().unwrap())));
    let mut worst = 0.0f64;
    for (k, (o, t)) in ours.frames.iter().zip(frames).enumerate() {
        let ours_f = ForcesOutput {
            pe: o.pe,
            bodies: o.bodies.clone(),
        };
        worst = worst.max(
            compare_forces(&ours_f, &frame_forces(t), TOL)
                .unwrap_or_else(|e| panic!("{name} frame {k}: {e}")),
        );
        for (q, w) in [o.w_ja, o.w_diss].into_iter().enumerate() {
            let err = (w - t["w"][q].as_f64().unwrap()).abs() / ws[q];
            worst = worst.max(err);
            assert!(
                err <= TOL,
                "{name} frame {k}: w[{q}] {w} vs {} ({err:.3e})",
                t["w"][q]
            );
        }
    }
    eprintln!("{name}: {} frames, worst {worst:.3e}", frames.len());
}

#[test]
fn sequence_block_sliding() {
    sequence("block_sliding");
}

#[test]
fn sequence_disk_rolling() {
    sequence("disk_rolling");
}

#[test]
fn sequence_block_resting() {
    sequence("block_resting");
}

#[test]
fn sequence_square_stack() {
    sequence("square_stack");
}

/// Compares a run with the oracle's, positions 1e-9, velocities, energies and work 1e-8.
fn check_run(name: &str, ours: &RunOutput, expected: &Value) {
    let theirs: RunOutput = serde_json::from_value(expected.clone()).unwrap();
    let (ex, ev) =
        compare_runs(ours, &theirs, 1000, 1e-9, 1e-8).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut worst_w = 0.0f64;
    for (o, t) in ours
        .snapshots
        .iter()
        .zip(expected["snapshots"].as_array().unwrap())
        .filter(|(o, _)| o.step <= 1000)
    {
        assert_eq!(o.step, t["step"].as_u64().unwrap());
        let pairs = [
            ("pe", o.pe, &t["pe"]),
            ("ke", o.ke, &t["ke"]),
            ("w_ja", o.w_ja.unwrap(), &t["w"][0]),
            ("w_diss", o.w_diss.unwrap(), &t["w"][1]),
        ];
        for (what, x, y) in pairs {
            let y = y.as_f64().unwrap();
            let err = (x - y).abs() / y.abs().max(1.0);
            worst_w = worst_w.max(err);
            assert!(err <= 1e-8, "{name} step {}: {what} {x} vs {y}", o.step);
        }
    }
    eprintln!(
        "{name}: worst position/angle {ex:.3e}, velocity/omega {ev:.3e}, energy/work {worst_w:.3e}"
    );
}

fn trajectory(name: &str) {
    let case = read_fixture_in(SET, &format!("trajectories/{name}.json"));
    let scene = scene_of(&case, name);
    let spec = scene.run_spec(name).unwrap();
    assert!(spec.steps >= 1000 && scene.history.is_some() && scene.gravity.norm() > 0.0);
    assert!((16..=64).contains(&scene.bodies.len()));
    let kernel = run_kernel(
        &scene,
        spec.steps,
        spec.dt,
        spec.snapshot_every,
        RotationRule::Richardson,
    );
    check_run(&format!("{name} (kernel)"), &kernel, &case["expected"]);
    let rapier = rapier_dem::app::rapier_f64::run_scene(&scene, spec).unwrap();
    check_run(&format!("{name} (rapier)"), &rapier, &case["expected"]);
}

#[test]
fn trajectory_pile_with_history_matches_the_develop_source() {
    trajectory("traj_pile_31");
}

#[test]
fn trajectory_cluster_with_history_matches_the_develop_source() {
    trajectory("traj_cluster_37");
}

/// Where the develop source aborts ("A vertex of a body touches the core", distance exactly 0;
/// the oracle exits with status 3 on each case here) the kernel takes the normal of the nearest
/// edge line (a polygon), the perpendicular toward the other body (a rod) or the direction to
/// the other body's centre (a disk): the limit from outside, so the forces there equal those
/// 1e-9 away to 1e-6 (the law's own normal (p − h)/|p − h| carries a rounding noise of
/// 1e-16/1e-9 there). Two disks at one centre have no normal: no force (LAMMPS gives NaN), the
/// energy of the law at R = −(r₁ + r₂).
#[test]
fn where_the_source_aborts_the_forces_are_the_limit_from_outside() {
    use rapier_dem::app::scene::Scene;
    let square = |x: f64, y: f64| {
        serde_json::json!({"center": [x, y], "rounded_radius": 0.1, "mass": 1.0,
            "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]], "omega": 0.3})
    };
    let rod = |x: f64, y: f64| {
        serde_json::json!({"center": [x, y], "vertices": [[-0.625, 0.0], [0.625, 0.0]],
            "rounded_radius": 0.1, "mass": 1.0, "velocity": [0.2, 0.1]})
    };
    let disk = |x: f64, y: f64| {
        serde_json::json!({"center": [x, y], "vertices": [[0.0, 0.0]], "rounded_radius": 0.3,
            "mass": 1.0, "velocity": [0.0, -0.4]})
    };
    let forces = |bodies: Vec<Value>| {
        let s = serde_json::json!({"model": "lammps-develop",
            "params": {"c_n": 0.5, "c_t": 0.2, "mu": 0.3, "delta_ua": 0.5, "cutoff": 0.05,
                       "k_n": 100.0, "k_na": 2.0}, "bodies": bodies});
        forces_of(&Scene::from_json(&s.to_string(), "abort").unwrap())
    };
    let eps = 1e-9;
    // Exactly representable: a corner of B on A's edge and A's corner on B's edge; a rod's end
    // on A's edge; a disk's centre on it; a square's corner on a rod.
    let cases: Vec<(Vec<Value>, Vec<Value>)> = vec![
        (
            vec![square(0.0, 0.0), square(1.0, 0.6)],
            vec![square(0.0, 0.0), square(1.0 + eps, 0.6)],
        ),
        (
            vec![square(0.0, 0.0), rod(1.125, 0.25)],
            vec![square(0.0, 0.0), rod(1.125 + eps, 0.25)],
        ),
        (
            vec![square(0.0, 0.0), disk(0.5, 0.125)],
            vec![square(0.0, 0.0), disk(0.5 + eps, 0.125)],
        ),
        (
            vec![rod(0.0, 0.0), square(0.25, 0.5)],
            vec![rod(0.0, 0.0), square(0.25, 0.5 + eps)],
        ),
    ];
    for (k, (on, near)) in cases.into_iter().enumerate() {
        let (a, b) = (forces(on), forces(near));
        assert!(
            b.bodies.iter().any(|f| f.fx.abs() + f.fy.abs() > 1.0),
            "case {k}: no contact"
        );
        common::compare_forces(&a, &b, 1e-6).unwrap_or_else(|e| panic!("case {k}: {e}"));
    }
    let two = forces(vec![disk(1.0, 2.0), disk(1.0, 2.0)]);
    let r = -0.6f64;
    let expected = 0.5 * 100.0 * r * r - 0.5 * 2.0 * (0.05 - r) * (0.05 - r);
    assert!(
        (two.pe - expected).abs() < 1e-15,
        "{} vs {expected}",
        two.pe
    );
    assert!(two
        .bodies
        .iter()
        .all(|f| f.fx == 0.0 && f.fy == 0.0 && f.tz == 0.0));
}
