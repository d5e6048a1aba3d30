//! The corrections of `fraige` to the rewritten LAMMPS law (`lammps-develop`), one test each,
//! on both laws, against the closed form the correction restores (the README's corrections
//! table), and the candidates measured and not corrected.

mod common;

use rapier_dem::app::run::{forces_of, ForcesOutput};
use rapier_dem::app::scene::Scene;
use rapier_dem::kernel::RotationRule;
use serde_json::{json, Value};

fn scene(model: &str, params: Value, bodies: Vec<Value>, extra: Value) -> Scene {
    let mut s = json!({"model": model, "params": params, "bodies": bodies});
    if let Value::Object(m) = extra {
        for (k, v) in m {
            s[k] = v;
        }
    }
    Scene::from_json(&s.to_string(), model).unwrap_or_else(|e| panic!("{e}"))
}

fn floor(width: f64) -> Value {
    json!({"center": [0.0, -0.5], "vertices": [[-width, -0.5], [width, -0.5], [width, 0.5], [-width, 0.5]],
           "rounded_radius": 0.05, "mass": 100.0, "fixed": true})
}

/// A 1 × 0.6 block whose bottom face lies `overlap` deep in the floor's top face.
fn block(x: f64, overlap: f64, vx: f64) -> Value {
    json!({"center": [x, 0.3 + 0.1 - overlap], "vertices": [[-0.5, -0.3], [0.5, -0.3], [0.5, 0.3], [-0.5, 0.3]],
           "rounded_radius": 0.05, "mass": 1.0, "velocity": [vx, 0.0]})
}

/// Row 1, static: a block sliding face-on on a floor, both bottom corners loaded equally
/// (f_e = k_n·δ each, N = 2·k_n·δ), fast enough for the Coulomb term to saturate. The
/// tangential force is the damping of the two contacts, 2·c_t·v, plus the Coulomb limit:
/// μ·N with the correction (the pair's elastic force), μ·N/2 in LAMMPS develop (the deepest
/// contact's alone).
#[test]
fn coulomb_limit_is_the_pairs_elastic_force() {
    let (k_n, delta, c_t, mu, v) = (1000.0, 1e-3, 0.5, 0.4, 10.0);
    let params = json!({"c_n": 0.3, "c_t": c_t, "mu": mu, "delta_ua": 0.5, "cutoff": 0.05, "k_n": k_n, "k_na": 0.0});
    let fx = |model: &str| {
        let s = scene(
            model,
            params.clone(),
            vec![floor(5.0), block(0.0, delta, v)],
            json!({}),
        );
        forces_of(&s).bodies[1].fx
    };
    let n = 2.0 * k_n * delta;
    let (fraige, develop) = (fx("fraige"), fx("lammps-develop"));
    let expect_fraige = -(2.0 * c_t * v + mu * n);
    let expect_develop = -(2.0 * c_t * v + mu * n / 2.0);
    eprintln!(
        "fx: fraige {fraige} (closed form {expect_fraige}), develop {develop} ({expect_develop})"
    );
    assert!(
        (fraige - expect_fraige).abs() < 1e-12 * n,
        "{fraige} vs {expect_fraige}"
    );
    assert!(
        (develop - expect_develop).abs() < 1e-12 * n,
        "{develop} vs {expect_develop}"
    );
}

/// Row 1, dynamic: the block sliding down an incline (tilted gravity, tan θ = 1 > 3μ: the
/// Coulomb term saturated) reaches the terminal speed where gravity balances friction and the
/// two contacts' tangential damping: v = m·g·(sin θ − μ·cos θ)/(2·c_t) with the correction (the
/// Coulomb law, N = m·g·cos θ); LAMMPS develop's limit uses the deeper contact's load N_d
/// alone (measured), v = (m·g·sin θ − μ·N_d)/(2·c_t).
#[test]
fn incline_terminal_speed_follows_the_coulomb_law() {
    let (g, mu, c_t, k_n, theta) = (10.0f64, 0.2, 2.0, 1e4, std::f64::consts::FRAC_PI_4);
    let params = json!({"c_n": 20.0, "c_t": c_t, "mu": mu, "delta_ua": 0.5, "cutoff": 0.05, "k_n": k_n, "k_na": 0.0});
    let gravity = json!([g * theta.sin(), -g * theta.cos()]);
    let run = |model: &str| {
        let overlap = g * theta.cos() / (2.0 * k_n);
        let s = scene(
            model,
            params.clone(),
            vec![floor(40.0), block(-30.0, overlap, 0.0)],
            json!({"gravity": gravity, "dt": 2e-4, "steps": 30000, "snapshot_every": 30000}),
        );
        let mut sim = s.simulation(2e-4, RotationRule::Richardson);
        sim.steps(30000);
        sim.field.record_contacts = true;
        sim.step();
        let n_deep = sim
            .pair_forces()
            .contacts
            .iter()
            .filter(|c| c.applied)
            .map(|c| c.normal_law)
            .fold(0.0, f64::max);
        (sim.state(1).velocity.x, n_deep)
    };
    let (v_fraige, _) = run("fraige");
    let (v_develop, n_deep) = run("lammps-develop");
    let expect_fraige = g * (theta.sin() - mu * theta.cos()) / (2.0 * c_t);
    let expect_develop = (g * theta.sin() - mu * n_deep) / (2.0 * c_t);
    eprintln!("terminal v: fraige {v_fraige} (closed form {expect_fraige}), develop {v_develop} ({expect_develop}, N_d = {n_deep})");
    assert!(
        (v_fraige / expect_fraige - 1.0).abs() < 1e-6,
        "{v_fraige} vs {expect_fraige}"
    );
    assert!(
        (v_develop / expect_develop - 1.0).abs() < 1e-4,
        "{v_develop} vs {expect_develop}"
    );
    assert!(v_develop > 1.02 * v_fraige);
}

/// Row 2: a vertex within rounding of the other body's core. A rod whose end is 1.1e-16 from a
/// square's right edge (1.1 − 0.6 = 0.5000000000000001): the closed form is a repulsion
/// k_n·(r_a + r_b − d) along the edge normal, no tangential part (nothing moves). The
/// correction takes the edge's normal; LAMMPS develop divides the rounding-level offset
/// p − h by its length, a normal in an arbitrary direction (checked against the develop
/// oracle when it is installed).
#[test]
fn normal_at_the_core_surface_is_the_edge_normal() {
    let params = json!({"c_n": 0.5, "c_t": 0.2, "mu": 0.3, "delta_ua": 0.5, "cutoff": 0.05, "k_n": 100.0, "k_na": 0.0});
    let bodies = vec![
        json!({"center": [0.0, 0.0], "rounded_radius": 0.1, "mass": 1.0,
               "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]}),
        json!({"center": [1.1, 0.2], "vertices": [[-0.6, 0.0], [0.6, 0.0]], "rounded_radius": 0.1, "mass": 1.0}),
    ];
    let forces = |model: &str| forces_of(&scene(model, params.clone(), bodies.clone(), json!({})));
    let fraige = forces("fraige");
    let d = (1.1f64 - 0.6) - 0.5;
    let expect = 100.0 * (0.2 - d);
    let rod = fraige.bodies[1];
    eprintln!(
        "fraige rod force ({}, {}), closed form ({expect}, 0)",
        rod.fx, rod.fy
    );
    assert!((rod.fx - expect).abs() < 1e-12 * expect && rod.fy.abs() < 1e-12 * expect);
    let develop = forces("lammps-develop").bodies[1];
    eprintln!("develop rod force ({}, {})", develop.fx, develop.fy);
    assert!(
        develop.fy.abs() > 1e-3 * expect,
        "develop's normal is rounding noise here"
    );
    if let Some(oracle) = common::external::develop_oracle() {
        let mut s = json!({"model": "lammps-develop", "params": params, "bodies": bodies});
        s["params"]["k_na"] = json!(0.0);
        let path = std::env::temp_dir().join(format!("corr-normal-{}.json", std::process::id()));
        std::fs::write(&path, s.to_string()).unwrap();
        let out = std::process::Command::new(oracle)
            .arg("forces")
            .arg(&path)
            .output()
            .unwrap();
        let theirs: ForcesOutput = serde_json::from_slice(&out.stdout).unwrap();
        common::compare_forces(&forces("lammps-develop"), &theirs, 1e-10).unwrap();
    }
}

/// Measured, not corrected: a square sliding face-on past the corner of another loses one
/// whole interaction when the overlap of the faces (length L) vanishes, in both laws alike:
/// in contact (R < EPS·rmin) when L falls to EPS·rmin (the two end contacts are then closer
/// than EPS·rmin and the deepest alone is applied), in the cohesive zone at L = 0 (two
/// vertex–edge terms become one vertex–vertex term: the mutual-nearest rule counts it once).
/// pe drops by one interaction's energy e(R) = ½k_n·R²·[R<0] − ½k_na·(r_c − R)², the normal
/// force by one interaction's force. These are rules of Fraige's two-point contact model; a
/// fix needs another contact model (counting vertex–vertex pairs from both sides only leaves
/// the jump to the choice of the applied contacts).
#[test]
fn facing_edges_that_stop_overlapping_drop_one_interaction_in_both_laws() {
    let (k_n, k_na, rc, rr) = (100.0, 2.0, 0.1, 0.05);
    let params = json!({"c_n": 0.0, "c_t": 0.0, "mu": 0.0, "delta_ua": 0.5, "cutoff": rc, "k_n": k_n, "k_na": k_na});
    let sq = |x: f64, y: f64, fixed: bool| {
        json!({"center": [x, y], "rounded_radius": rr, "mass": 1.0, "fixed": fixed,
               "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]})
    };
    let eps_rmin = 1e-3 * rr;
    // (surface separation R of the faces, the L at which the jump happens)
    for (r, l_jump) in [(-0.01f64, eps_rmin), (0.04, 0.0)] {
        let x = 1.0 + 2.0 * rr + r;
        let e = 0.5 * k_n * r.min(0.0).powi(2) - 0.5 * k_na * (rc - r) * (rc - r);
        let f = -k_n * r.min(0.0) - k_na * (rc - r);
        for model in ["fraige", "lammps-develop"] {
            // The moving square slid up by 1 − L: its faces overlap the fixed one's over L.
            let at = |l: f64| {
                let s = scene(
                    model,
                    params.clone(),
                    vec![sq(0.0, 0.0, true), sq(x, 1.0 - l, false)],
                    json!({}),
                );
                forces_of(&s)
            };
            let (two, one) = (at(l_jump + 1e-9), at(l_jump - 1e-9));
            let (de, df) = (two.pe - one.pe, two.bodies[1].fx - one.bodies[1].fx);
            eprintln!("{model}, R = {r}: at L = {l_jump:e} pe jumps by {de:.6e} (one interaction: {e:.6e}), fx by {df:.6e} ({f:.6e})");
            assert!(
                (de - e).abs() < 1e-6 * e.abs(),
                "{model} R = {r}: {de} vs {e}"
            );
            assert!(
                (df - f).abs() < 1e-5 * f.abs(),
                "{model} R = {r}: {df} vs {f}"
            );
        }
    }
}

/// Row 3: a dense random packing (every shape kind, deep overlaps, pairs with three or more
/// contacts on faces of different directions) given in reverse body order. With the symmetric
/// contact length the forces are the same, body for body (the law no longer depends on the
/// bodies' numbering); LAMMPS develop measures δ_a along the tangent of the contact listed
/// first, i's, and its forces change by O(10) (the develop oracle itself changes by the same
/// when its pair roles are swapped, checked when it is installed).
#[test]
fn forces_do_not_depend_on_the_body_numbering() {
    let (bodies, states, style, coeffs) = common::random_scene(5, 36);
    let (c, c12) = (coeffs.get(1, 1), coeffs.get(1, 2));
    let json_of = |order: &[usize], model: &str| {
        let bs: Vec<Value> = order
            .iter()
            .map(|&k| {
                let (b, s) = (&bodies[k], &states[k]);
                json!({"center": [s.center.x, s.center.y], "theta": s.theta,
                       "velocity": [s.velocity.x, s.velocity.y], "omega": s.omega,
                       "vertices": b.shape.vertices.iter().map(|v| [v.x, v.y]).collect::<Vec<_>>(),
                       "rounded_radius": b.shape.rounded_radius, "mass": b.mass, "izz": b.izz,
                       "type": b.body_type})
            })
            .collect();
        json!({"model": model, "params": {"c_n": style.c_n, "c_t": style.c_t, "mu": style.mu,
                 "delta_ua": style.delta_ua, "cutoff": style.cutoff, "k_n": c.k_n, "k_na": c.k_na},
               "pair_coeff": [{"types": [1, 2], "k_n": c12.k_n, "k_na": c12.k_na}], "bodies": bs})
    };
    let n = bodies.len();
    let forward: Vec<usize> = (0..n).collect();
    let backward: Vec<usize> = (0..n).rev().collect();
    let forces = |order: &[usize], model: &str| {
        forces_of(&Scene::from_json(&json_of(order, model).to_string(), model).unwrap())
    };
    for (model, tol_or_min) in [("fraige", 1e-12), ("lammps-develop", 1.0)] {
        let (a, b) = (forces(&forward, model), forces(&backward, model));
        let scale = common::scale(a.bodies.iter().flat_map(|f| [f.fx, f.fy]));
        let worst = (0..n)
            .map(|k| {
                let (x, y) = (a.bodies[k], b.bodies[n - 1 - k]);
                (x.fx - y.fx)
                    .abs()
                    .max((x.fy - y.fy).abs())
                    .max((x.tz - y.tz).abs())
            })
            .fold(0.0, f64::max);
        eprintln!(
            "{model}: reversed numbering changes the forces by {worst:.3e} (scale {scale:.1})"
        );
        if model == "fraige" {
            assert!(worst <= tol_or_min * scale, "{worst}");
        } else {
            assert!(worst >= tol_or_min, "{worst}");
        }
    }
    if let Some(oracle) = common::external::develop_oracle() {
        let pairs: Vec<[usize; 2]> = (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| [i + 1, j + 1]))
            .collect();
        let run = |order: Vec<[usize; 2]>| {
            let mut s = json_of(&forward, "lammps-develop");
            s["pair_order"] = json!(order);
            let path = std::env::temp_dir().join(format!("corr-roles-{}.json", std::process::id()));
            std::fs::write(&path, s.to_string()).unwrap();
            let out = std::process::Command::new(&oracle)
                .arg("forces")
                .arg(&path)
                .output()
                .unwrap();
            serde_json::from_slice::<ForcesOutput>(&out.stdout).unwrap()
        };
        let lower_i = run(pairs.clone());
        let higher_i = run(pairs.iter().map(|&[i, j]| [j, i]).collect());
        common::compare_forces(&forces(&forward, "lammps-develop"), &lower_i, 1e-10).unwrap();
        let swapped = (0..n)
            .map(|k| (lower_i.bodies[k].fx - higher_i.bodies[k].fx).abs())
            .fold(0.0, f64::max);
        eprintln!("develop oracle: swapping the pair roles changes fx by {swapped:.3e}");
        assert!(swapped >= 1.0);
    }
}
