//! Periodic boxes against LAMMPS 22 Jul 2025 (`boundary p p p` and `p f p`, `neighbor nsq`,
//! re-neighbouring every step): the fixtures of `tests/fixtures/lammps-2025-periodic/`
//! (`tools/gen_periodic_fixtures.py`), forces 1e-10 relative to max(1, largest value), the
//! trajectories 1e-9 in position (unwrapped: centre + image·L) and angle, 1e-8 in velocity
//! and ω up to step 1000, on the kernel and the Rapier engine; and the pair list the kernel
//! builds equals LAMMPS's, roles and shifts included.

mod common;

use common::{compare_forces, read_fixture_in, scene_of};
use rapier_dem::app::run::{forces_of, run_kernel, ForcesOutput, RunOutput};
use rapier_dem::kernel::RotationRule;
use serde_json::Value;

const SET: &str = "lammps-2025-periodic";

fn forces_cases(file: &str, min: usize) {
    let cases = read_fixture_in(SET, file);
    let cases = cases.as_array().unwrap();
    assert!(cases.len() >= min, "{file}: {}", cases.len());
    let (mut worst, mut failures, mut pairs_checked) = (0.0f64, vec![], 0);
    for case in cases {
        let name = case["name"].as_str().unwrap().to_string();
        let scene = scene_of(case, &name);
        assert!(scene.periodic.is_some(), "{name}: no periodic box");
        let expected: ForcesOutput = serde_json::from_value(case["expected"].clone()).unwrap();
        match compare_forces(&forces_of(&scene), &expected, 1e-10) {
            Ok(w) => worst = worst.max(w),
            Err(e) => failures.push(format!("{name}: {e}")),
        }
        // The evaluated pairs (within reach) are LAMMPS's, with its roles and shifts.
        let mut field = scene.force_field(0.0);
        let (states, _) = scene.wrapped_states();
        let poses: Vec<_> = states
            .iter()
            .map(|s| rapier_dem::kernel::Pose::at(s.center))
            .collect();
        let twists = vec![rapier_dem::kernel::Twist::default(); states.len()];
        field.compute(&poses, &twists);
        let pbox = scene.periodic.unwrap();
        let reach = |k: usize| {
            let b = &scene.bodies[k];
            if b.shape.is_disk() {
                b.shape.rounded_radius
            } else {
                b.shape.bounding_radius()
            }
        };
        let mut ours: Vec<(usize, usize, [i32; 2])> = field
            .neighbors()
            .pairs()
            .iter()
            .zip(field.neighbors().shifts())
            .map(|(&(i, j), &s)| (i as usize, j as usize, s))
            .filter(|&(i, j, s)| {
                let d = states[i].center - pbox.image_of(states[j].center, s);
                d.norm() <= reach(i) + reach(j) + scene.style.cutoff
            })
            .collect();
        let mut theirs: Vec<(usize, usize, [i32; 2])> = case["pairs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| {
                let s = [
                    p[2][0].as_i64().unwrap() as i32,
                    p[2][1].as_i64().unwrap() as i32,
                ];
                (
                    p[0].as_u64().unwrap() as usize,
                    p[1].as_u64().unwrap() as usize,
                    s,
                )
            })
            .collect();
        ours.sort_unstable();
        theirs.sort_unstable();
        if ours != theirs {
            failures.push(format!("{name}: pairs {ours:?}, LAMMPS {theirs:?}"));
        }
        pairs_checked += theirs.len();
    }
    eprintln!(
        "{file}: {} cases, {pairs_checked} pairs, worst {worst:.3e}",
        cases.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn few_body_periodic_cases_match_lammps() {
    forces_cases("few_body.json", 100);
}

#[test]
fn periodic_packings_match_lammps() {
    forces_cases("many_body.json", 5);
}

/// Compares a periodic run with LAMMPS's: unwrapped centres (a body within round-off of a
/// boundary may be wrapped on one side only), every centre in [lo, hi) on a periodic axis.
fn check_run(
    name: &str,
    ours: &RunOutput,
    expected: &Value,
    lo: [f64; 2],
    l: [f64; 2],
    periodic: [bool; 2],
) {
    let theirs: RunOutput = serde_json::from_value(expected.clone()).unwrap();
    let unwrap = |r: &RunOutput| {
        let mut r = r.clone();
        for s in &mut r.snapshots {
            for b in &mut s.bodies {
                let im = b.image.unwrap_or([0, 0]);
                for a in 0..2 {
                    b.center[a] += im[a] as f64 * l[a];
                }
            }
        }
        r
    };
    for s in &ours.snapshots {
        for b in &s.bodies {
            for a in 0..2 {
                assert!(
                    !periodic[a] || (b.center[a] >= lo[a] && b.center[a] < lo[a] + l[a]),
                    "{name} step {}: centre {:?} outside the box",
                    s.step,
                    b.center
                );
            }
        }
    }
    let (ex, ev) = common::compare_runs(&unwrap(ours), &unwrap(&theirs), 1000, 1e-9, 1e-8)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let wraps: i32 = ours
        .snapshots
        .last()
        .unwrap()
        .bodies
        .iter()
        .map(|b| b.image.unwrap().iter().map(|v| v.abs()).sum::<i32>())
        .sum();
    eprintln!("{name}: worst position/angle {ex:.3e}, velocity/omega {ev:.3e}; {wraps} periods wrapped at the end");
    assert!(wraps > 0, "{name}: no body crossed the boundary");
}

fn trajectory(file: &str) {
    let case = read_fixture_in(SET, &format!("trajectories/{file}.json"));
    let scene = scene_of(&case, file);
    let spec = scene.run_spec(file).unwrap();
    let pbox = scene.periodic.unwrap();
    assert!(spec.steps >= 1000 && (16..=64).contains(&scene.bodies.len()));
    let (lo, l) = ([pbox.lo.x, pbox.lo.y], [pbox.length().x, pbox.length().y]);
    let kernel = run_kernel(
        &scene,
        spec.steps,
        spec.dt,
        spec.snapshot_every,
        RotationRule::Richardson,
    );
    check_run(
        &format!("{file} (kernel)"),
        &kernel,
        &case["expected"],
        lo,
        l,
        pbox.periodic,
    );
    let rapier = rapier_dem::app::rapier_f64::run_scene(&scene, spec).unwrap();
    check_run(
        &format!("{file} (rapier)"),
        &rapier,
        &case["expected"],
        lo,
        l,
        pbox.periodic,
    );
}

#[test]
fn periodic_gas_trajectory_matches_lammps() {
    trajectory("traj_gas");
}

#[test]
fn periodic_cluster_trajectory_matches_lammps() {
    trajectory("traj_cluster");
}
