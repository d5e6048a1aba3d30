//! Periodic boxes with the laws that have no periodic oracle (`lammps-develop`, `fraige`): a
//! periodic scene equals the same bodies in an open 3 × 3 (or 3 × 1) replication of the cell,
//! and a cluster drifting across the boundary follows its open-space trajectory after
//! unwrapping; also the periodic pair list against a brute-force enumeration of the images.

mod common;

use nalgebra::Vector2;
use rapier_dem::app::run::{forces_of, run_kernel};
use rapier_dem::app::scene::Scene;
use rapier_dem::kernel::RotationRule;
use serde_json::{json, Value};

/// Bodies of every shape kind on a jittered grid filling a cell of `side` × `side` (the
/// outermost ones reach across the boundary), moving, cohesive, damped, with friction.
fn cell_bodies(seed: u64, per_side: usize, side: f64) -> Vec<Value> {
    let (bodies, states, _, _) = common::random_scene(seed, per_side * per_side);
    let pitch = side / per_side as f64;
    bodies
        .iter()
        .zip(&states)
        .enumerate()
        .map(|(k, (b, s))| {
            let (ix, iy) = (k % per_side, k / per_side);
            let jitter = s.center - Vector2::new(ix as f64 * 1.05, iy as f64 * 1.05);
            let c = Vector2::new((ix as f64 + 0.5) * pitch, (iy as f64 + 0.5) * pitch) + jitter * 0.5;
            json!({"center": [c.x, c.y], "theta": s.theta, "velocity": [s.velocity.x, s.velocity.y],
                   "omega": s.omega, "vertices": b.shape.vertices.iter().map(|v| [v.x, v.y]).collect::<Vec<_>>(),
                   "rounded_radius": b.shape.rounded_radius, "mass": b.mass, "izz": b.izz})
        })
        .collect()
}

fn scene(model: &str, bodies: Vec<Value>, extra: Value) -> Scene {
    let mut s = json!({"model": model,
        "params": {"c_n": 0.3, "c_t": 0.2, "mu": 0.2, "delta_ua": 0.5, "cutoff": 0.1, "k_n": 100.0, "k_na": 2.0},
        "bodies": bodies});
    if let Value::Object(m) = extra {
        for (k, v) in m {
            s[k] = v;
        }
    }
    Scene::from_json(&s.to_string(), model).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_periodic_cell_equals_its_open_replication() {
    let side = 5.0;
    for model in ["fraige", "lammps-develop"] {
        for periodic in [[true, true], [true, false]] {
            let cell = cell_bodies(3, 5, side);
            let n = cell.len();
            let boxed = scene(
                model,
                cell.clone(),
                json!({"box": {"lo": [0.0, 0.0], "hi": [side, side], "periodic": periodic}}),
            );
            let periodic_forces = forces_of(&boxed);
            // The central copy first, then its 8 (or 2) neighbours.
            let mut copies = vec![(0i32, 0i32)];
            for sy in -1..=1 {
                for sx in -1..=1 {
                    if (sx, sy) != (0, 0) && (periodic[1] || sy == 0) {
                        copies.push((sx, sy));
                    }
                }
            }
            let mut open = vec![];
            for &(sx, sy) in &copies {
                for b in &cell {
                    let mut b = b.clone();
                    b["center"][0] = json!(b["center"][0].as_f64().unwrap() + sx as f64 * side);
                    b["center"][1] = json!(b["center"][1].as_f64().unwrap() + sy as f64 * side);
                    open.push(b);
                }
            }
            let open_forces = forces_of(&scene(model, open, json!({})));
            let central = rapier_dem::app::run::ForcesOutput {
                pe: 0.0,
                bodies: open_forces.bodies[..n].to_vec(),
            };
            let reference = rapier_dem::app::run::ForcesOutput {
                pe: 0.0,
                ..periodic_forces.clone()
            };
            let worst = common::compare_forces(&central, &reference, 1e-12)
                .unwrap_or_else(|e| panic!("{model} {periodic:?}: {e}"));
            let through = periodic_forces
                .bodies
                .iter()
                .zip(&forces_of(&scene(model, cell.clone(), json!({}))).bodies)
                .filter(|(a, b)| (a.fx - b.fx).abs() > 1e-6)
                .count();
            eprintln!("{model} {periodic:?}: {n} bodies, {through} with forces through the boundary, worst {worst:.2e}");
            assert!(through >= 4, "the cell must interact through its boundary");
        }
    }
}

/// A cohesive cluster drifting across the corner of a periodic box, alone in it (it never
/// meets its own images): the run equals the open-space run after unwrapping, to rounding
/// (the periodic run's pairs through the boundary see the wrapped centres plus a period).
#[test]
fn a_cluster_crossing_the_boundary_follows_its_open_space_trajectory() {
    for model in ["fraige", "lammps-develop"] {
        let mut cluster = cell_bodies(9, 4, 4.2);
        for b in &mut cluster {
            b["velocity"] = json!([3.0, 2.0]);
            b["center"][0] = json!(b["center"][0].as_f64().unwrap() + 12.0);
            b["center"][1] = json!(b["center"][1].as_f64().unwrap() + 13.0);
        }
        let run = json!({"steps": 1000, "dt": 1e-3, "snapshot_every": 250, "history": {}});
        let mut boxed_extra = run.clone();
        boxed_extra["box"] =
            json!({"lo": [0.0, 0.0], "hi": [18.0, 18.0], "periodic": [true, true]});
        let (open, boxed) = (
            scene(model, cluster.clone(), run),
            scene(model, cluster, boxed_extra),
        );
        let spec = open.run_spec("x").unwrap();
        let a = run_kernel(
            &open,
            spec.steps,
            spec.dt,
            spec.snapshot_every,
            RotationRule::Richardson,
        );
        let b = run_kernel(
            &boxed,
            spec.steps,
            spec.dt,
            spec.snapshot_every,
            RotationRule::Richardson,
        );
        let mut worst = 0.0f64;
        let mut wrapped = 0;
        for (sa, sb) in a.snapshots.iter().zip(&b.snapshots) {
            for (x, y) in sa.bodies.iter().zip(&sb.bodies) {
                let im = y.image.unwrap();
                wrapped += (im != [0, 0]) as usize;
                for (k, &ik) in im.iter().enumerate() {
                    worst = worst.max((x.center[k] - (y.center[k] + ik as f64 * 18.0)).abs());
                    worst = worst.max((x.velocity[k] - y.velocity[k]).abs());
                }
                worst = worst
                    .max((x.theta - y.theta).abs())
                    .max((x.omega - y.omega).abs());
            }
            assert!(
                (sa.pe - sb.pe).abs() <= 1e-12 * sa.pe.abs().max(1.0),
                "{model} step {}: pe {} vs {}",
                sa.step,
                sa.pe,
                sb.pe
            );
        }
        eprintln!("{model}: worst difference after unwrapping {worst:.2e} ({wrapped} wrapped body-snapshots)");
        assert!(wrapped > 10, "the cluster must cross the boundary");
        assert!(worst <= 1e-12, "{model}: {worst}");
    }
}

/// Two grains touching through the x boundary and sheared past each other, with friction
/// history: the periodic run equals the same grains side by side in open space, where their
/// spring stretches step after step (one pair, one or two contacts: no chaos, no role
/// question). Disks, and squares face to face: 2.9e-14 measured (before the fix the springs
/// through the boundary were looked up without their shift and reset every step: 0.15).
#[test]
fn a_spring_through_the_boundary_lives_as_in_open_space() {
    let side = 6.0;
    let steps = 300;
    let square = json!([[-0.45, -0.45], [0.45, -0.45], [0.45, 0.45], [-0.45, 0.45]]);
    for (name, vertices, rr, x_a) in [
        ("disks", json!([[0.0, 0.0]]), 0.5, 0.2),
        ("squares", square, 0.05, 0.2),
    ] {
        for model in ["fraige", "lammps-develop"] {
            // Centre distance 0.96 through the boundary: overlap 0.04.
            let body = |x: f64, vy: f64| {
                json!({"center": [x, 1.0], "vertices": vertices, "rounded_radius": rr,
                       "mass": 1.0, "velocity": [0.0, vy]})
            };
            let x_b = x_a - 0.96;
            let run = |boxed: bool| {
                let x = if boxed { x_b + side } else { x_b };
                let mut extra = json!({"steps": steps, "dt": 1e-3, "snapshot_every": steps,
                                       "history": {}});
                if boxed {
                    extra["box"] =
                        json!({"lo": [0.0, 0.0], "hi": [side, side], "periodic": [true, false]});
                }
                let s = scene(model, vec![body(x_a, 0.5), body(x, -0.5)], extra);
                run_kernel(&s, steps, 1e-3, steps, RotationRule::Richardson)
            };
            let (open, boxed) = (run(false), run(true));
            let (so, sb) = (
                open.snapshots.last().unwrap(),
                boxed.snapshots.last().unwrap(),
            );
            let mut worst = 0.0f64;
            for (b, (x, y)) in so.bodies.iter().zip(&sb.bodies).enumerate() {
                // Grain 1 starts one period to the right of its open-space twin.
                let mut im = y.image.unwrap_or([0, 0]);
                im[0] -= b as i32;
                for (k, &ik) in im.iter().enumerate() {
                    worst = worst.max((x.center[k] - (y.center[k] + ik as f64 * side)).abs());
                    worst = worst.max((x.velocity[k] - y.velocity[k]).abs());
                }
                worst = worst.max((x.omega - y.omega).abs());
            }
            // The spring slows the shear: without it the grains keep more of their speed.
            let slowed = 0.5 - so.bodies[0].velocity[1];
            eprintln!("{name} {model}: periodic vs open after {steps} steps {worst:.2e}; shear speed lost {slowed:.3e}");
            assert!(
                slowed > 1e-3,
                "{name} {model}: the contact must shear ({slowed:e})"
            );
            assert!(worst <= 3e-12, "{name} {model}: {worst:e}");
        }
    }
}
