//! Hard configurations of the default law (`fraige`), on both engines: many-vertex polygons
//! resting on one vertex, dropped polygons, a face-aligned stack holding its springs.

mod common;

use rapier_dem::app::rapier_f64::SceneWorld;
use rapier_dem::app::run::forces_of;
use rapier_dem::app::scene::Scene;
use rapier_dem::kernel::{RotationRule, Simulation};
use rapier_dem::rapier::DemSettings;
use serde_json::{json, Value};

const RHO: f64 = 0.5;
const RR: f64 = 0.05;
const CUTOFF: f64 = 0.1;
const K_N: f64 = 100.0;

/// A regular n-gon of circumradius ρ with one vertex pointing down.
fn ngon(n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|k| {
            let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::TAU * k as f64 / n as f64;
            [RHO * a.cos(), RHO * a.sin()]
        })
        .collect()
}

/// A fixed floor whose top core line is y = 0 (surface at y = RR).
fn floor() -> Value {
    json!({"center": [0.0, -1.0], "vertices": [[-20.0, -1.0], [20.0, -1.0], [20.0, 1.0], [-20.0, 1.0]],
           "rounded_radius": RR, "mass": 100.0, "fixed": true})
}

fn scene(bodies: Vec<Value>, k_na: f64, extra: Value) -> Scene {
    let mut s = json!({"params": {"c_n": 0.5, "c_t": 0.5, "mu": 0.5, "delta_ua": 0.5, "cutoff": CUTOFF,
                                   "k_n": K_N, "k_na": k_na}, "bodies": bodies});
    if let Some(p) = extra.get("params") {
        for (k, v) in p.as_object().unwrap() {
            s["params"][k] = v.clone();
        }
    }
    if let Value::Object(m) = extra {
        for (k, v) in m {
            if k != "params" {
                s[k] = v;
            }
        }
    }
    Scene::from_json(&s.to_string(), "hard").unwrap_or_else(|e| panic!("{e}"))
}

/// The closed form on one vertex with overlap δ: the contact's k_n·δ − k_na·(r_c + δ), and the
/// cohesion −k_na·(r_c − R_k) of every other vertex k whose surface separation from the floor,
/// R_k = (its height above the lowest vertex) − δ, is within the cutoff.
fn on_vertex_closed_form(n: usize, delta: f64, k_na: f64) -> f64 {
    let v = ngon(n);
    let mut fy = K_N * delta - k_na * (CUTOFF + delta);
    for p in &v[1..] {
        let r = (p[1] + RHO) - delta;
        if r <= CUTOFF {
            fy -= k_na * (CUTOFF - r);
        }
    }
    fy
}

#[test]
fn ngons_resting_on_one_vertex_get_the_closed_form_force() {
    let delta = 0.01;
    for n in [5, 6, 8, 12, 16, 24] {
        for k_na in [0.0, 2.0] {
            let body = json!({"center": [0.3, 2.0 * RR - delta + RHO], "vertices": ngon(n),
                              "rounded_radius": RR, "mass": 1.0});
            let s = scene(vec![floor(), body], k_na, json!({}));
            let expect = on_vertex_closed_form(n, delta, k_na);
            let kernel = forces_of(&s).bodies[1];
            // The Rapier engine evaluates the same state through its stage.
            let mut w = SceneWorld::new(&s, 1e-3, DemSettings::default()).unwrap();
            w.stage.evaluate(&w.bodies).unwrap();
            let f = w.stage.forces().unwrap();
            let rapier = (f.force[1], f.torque[1]);
            eprintln!(
                "{n}-gon, k_na {k_na}: fy {} (closed form {expect})",
                kernel.fy
            );
            for (what, fy, fx, tz) in [
                ("kernel", kernel.fy, kernel.fx, kernel.tz),
                ("rapier", rapier.0.y, rapier.0.x, rapier.1),
            ] {
                assert!(
                    (fy - expect).abs() <= 1e-12 * expect.abs(),
                    "{n}-gon k_na {k_na} {what}: fy {fy} vs {expect}"
                );
                assert!(
                    fx.abs() <= 1e-12 && tz.abs() <= 1e-12,
                    "{n}-gon {what}: fx {fx}, tz {tz}"
                );
            }
        }
    }
    // The numbers: a 12-gon, overlap 0.01: 1.0 and 0.608.
    assert!((on_vertex_closed_form(12, 0.01, 0.0) - 1.0).abs() < 1e-12);
    assert!((on_vertex_closed_form(12, 0.01, 2.0) - 0.608).abs() < 1e-3);
}

/// The deepest overlap of the applied contacts of the last evaluation.
fn max_overlap(contacts: &[rapier_dem::kernel::ContactRecord]) -> f64 {
    contacts
        .iter()
        .filter(|c| c.applied)
        .map(|c| -c.separation)
        .fold(0.0, f64::max)
}

#[test]
fn dropped_ngons_rest_no_deeper_than_their_weight_allows() {
    let (m, g, k_n) = (1.0, 10.0, 1000.0);
    let limit = 1.05 * m * g / k_n;
    for (k, n) in [5usize, 6, 8, 12, 16, 24].into_iter().enumerate() {
        let body = json!({"center": [0.0, 1.2], "theta": 0.3 + 0.37 * k as f64, "vertices": ngon(n),
                          "rounded_radius": RR, "mass": m});
        let extra =
            json!({"gravity": [0.0, -g], "history": {}, "params": {"k_n": k_n, "c_n": 10.0}});
        let s = scene(vec![floor(), body], 0.0, extra);
        let mut sim = s.simulation(1e-3, RotationRule::Richardson);
        sim.steps(12000);
        sim.field.record_contacts = true;
        sim.step();
        let kernel = max_overlap(&sim.pair_forces().contacts);
        let speed = sim.state(1).velocity.norm();
        let mut w = SceneWorld::new(&s, 1e-3, DemSettings::default()).unwrap();
        for _ in 0..12001 {
            w.step().unwrap();
        }
        let rapier = max_overlap(w.stage.contact_records());
        eprintln!("{n}-gon: deepest overlap kernel {kernel:.6e}, rapier {rapier:.6e} (limit {limit:.6e}), speed {speed:.1e}");
        // On the floor (the rounder polygons still rock or roll: up to 5.5e-2 after 12 s).
        assert!(speed < 0.2, "{n}-gon still moving: {speed}");
        assert!(
            kernel > 0.4 * m * g / k_n && kernel <= limit,
            "{n}-gon kernel {kernel}"
        );
        assert!(
            rapier > 0.4 * m * g / k_n && rapier <= limit,
            "{n}-gon rapier {rapier}"
        );
    }
}

/// A face-aligned stack of 10 unit squares on a floor under gravity, with friction history,
/// started in equilibrium with a small sideways velocity of every square: the springs take the
/// kick, and every face (9 between squares and the floor's) keeps its one spring at every step
/// while the stack rests, none is ever dropped and re-created (the former law keyed springs by
/// contact and lost them when sub-ulp offsets of the equal faces switched the chosen
/// contacts), and nothing slides away.
#[test]
fn face_aligned_stack_holds_its_springs() {
    // Started at rest in equilibrium: the face under square j carries (10 − j)·m·g on two
    // contacts, each k_n·δ_j.
    let (k_n, g) = (1e5, 10.0);
    // The floor's top core line is y = 0: the first square's centre at 0.5 + 2·RR − δ_0.
    let mut y = 0.0;
    let squares: Vec<Value> = (0..10)
        .map(|j| {
            let delta = (10 - j) as f64 * g / (2.0 * k_n);
            y += 2.0 * RR - delta + if j == 0 { 0.5 } else { 1.0 };
            json!({"center": [0.0, y], "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
                   "rounded_radius": RR, "mass": 1.0, "velocity": [0.01 * (j % 3) as f64, 0.0]})
        })
        .collect();
    let mut bodies = vec![floor()];
    bodies.extend(squares);
    let s = json!({"params": {"c_n": 50.0, "c_t": 50.0, "mu": 0.6, "delta_ua": 0.5, "cutoff": CUTOFF,
                               "k_n": k_n, "k_na": 0.0},
                   "gravity": [0.0, -g], "history": {}, "bodies": bodies});
    let s = Scene::from_json(&s.to_string(), "stack").unwrap();
    let dt = 2e-4;
    // Kernel engine.
    let mut sim: Simulation = s.simulation(dt, RotationRule::Richardson);
    sim.steps(10_000);
    let ids0: Vec<(u64, u64)> = sim
        .field
        .springs()
        .springs()
        .iter()
        .map(|p| p.ids)
        .collect();
    assert_eq!(ids0.len(), 10, "one spring per face: {ids0:?}");
    let x0: Vec<f64> = (0..11).map(|k| sim.state(k).center.x).collect();
    for step in 0..5000 {
        sim.step();
        let ids: Vec<(u64, u64)> = sim
            .field
            .springs()
            .springs()
            .iter()
            .map(|p| p.ids)
            .collect();
        assert_eq!(ids, ids0, "kernel step {step}: a spring was dropped");
    }
    let creep = (0..11)
        .map(|k| (sim.state(k).center.x - x0[k]).abs())
        .fold(0.0, f64::max);
    let speed = (0..11)
        .map(|k| sim.state(k).velocity.norm())
        .fold(0.0, f64::max);
    eprintln!(
        "stack (kernel): 10 springs held for 5000 steps, creep {creep:.3e}, speed {speed:.3e}"
    );
    // A slender column on stuck springy joints sways, lightly damped (measured: 2.4e-4): it
    // moves, but nothing slides away.
    assert!(
        creep < 1e-2,
        "the stack slides: creep {creep}, speed {speed}"
    );
    // Rapier engine: the stage's springs, keyed by its grain ids.
    let mut w = SceneWorld::new(&s, dt, DemSettings::default()).unwrap();
    for _ in 0..10_000 {
        w.step().unwrap();
    }
    let ids0: Vec<(u64, u64)> = w.stage.springs().springs().iter().map(|p| p.ids).collect();
    assert_eq!(ids0.len(), 10);
    for step in 0..5000 {
        w.step().unwrap();
        let ids: Vec<(u64, u64)> = w.stage.springs().springs().iter().map(|p| p.ids).collect();
        assert_eq!(ids, ids0, "rapier step {step}: a spring was dropped");
    }
}
