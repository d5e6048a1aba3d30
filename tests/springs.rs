//! Friction springs (`lammps-develop`, `fraige`): one per pair, keyed by the bodies' stable ids,
//! kept across steps, Verlet rebuilds, spatial reordering and changes of the chosen contacts,
//! renumbered bodies, and visible in the contact records.

mod common;

use nalgebra::Vector2;
use rapier_dem::kernel::{
    ForceField, FrictionHistory, Model, Pose, Reorder, RotationRule, Simulation, Twist,
};

fn pile(model: Model, skin: f64, reorder: Reorder) -> Simulation {
    let (bodies, states, style, coeffs) = common::random_scene(11, 64);
    let thetas: Vec<f64> = states.iter().map(|s| s.theta).collect();
    let mut f = ForceField::new(model, style, coeffs, &bodies, &thetas, skin);
    f.history = Some(FrictionHistory::default());
    f.reorder = reorder;
    Simulation::new(
        bodies,
        &states,
        f,
        1e-3,
        Vector2::new(0.0, -1.0),
        RotationRule::Richardson,
    )
}

/// Verlet rebuilds change only which far pairs are candidates: a run with a skin that forces a
/// rebuild almost every step equals, bit for bit, a run with a skin that never rebuilds, springs
/// included.
#[test]
fn springs_survive_verlet_rebuilds_bit_for_bit() {
    for model in [Model::LammpsDevelop, Model::Fraige] {
        let (mut tight, mut wide) = (
            pile(model, 1e-4, Reorder::Never),
            pile(model, 3.0, Reorder::Never),
        );
        tight.steps(400);
        wide.steps(400);
        let (bt, bw) = (
            tight.field.neighbors().builds(),
            wide.field.neighbors().builds(),
        );
        eprintln!(
            "{model:?}: {bt} rebuilds vs {bw}; {} springs",
            tight.field.springs().len()
        );
        assert!(bt > 100 && bw <= 2, "{bt} {bw}");
        assert!(tight.field.springs().len() > 20);
        assert_eq!(tight.states(), wide.states(), "{model:?}");
        assert_eq!(tight.field.springs(), wide.field.springs(), "{model:?}");
    }
}

/// A block rocking on a floor: which of its corners are the applied contacts (one, the other,
/// or both) changes many times, and the pair keeps its one spring throughout (its ξ changes
/// continuously: the spring is the pair's, not a contact's).
#[test]
fn a_pairs_spring_survives_changes_of_the_chosen_contacts() {
    use rapier_dem::app::scene::Scene;
    let s = serde_json::json!({"model": "fraige",
        "params": {"c_n": 0.5, "c_t": 0.5, "mu": 0.8, "delta_ua": 0.5, "cutoff": 0.05, "k_n": 1e4, "k_na": 0.0},
        "history": {}, "gravity": [0.0, -10.0],
        "bodies": [
            {"center": [0.0, -0.5], "vertices": [[-5.0, -0.5], [5.0, -0.5], [5.0, 0.5], [-5.0, 0.5]],
             "rounded_radius": 0.05, "mass": 10.0, "fixed": true},
            {"center": [0.0, 0.6495], "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
             "rounded_radius": 0.05, "mass": 1.0, "omega": 1.5}]});
    let scene = Scene::from_json(&s.to_string(), "rocking").unwrap();
    let mut sim = scene.simulation(1e-4, RotationRule::Richardson);
    sim.field.record_contacts = true;
    let (mut switches, mut last, mut prev_xi) = (0, vec![], None::<Vector2<f64>>);
    let mut max_jump = 0.0f64;
    for _ in 0..20_000 {
        sim.step();
        let applied: Vec<(usize, bool)> = sim
            .pair_forces()
            .contacts
            .iter()
            .filter(|c| c.applied && c.separation < 0.0)
            .map(|c| (c.body_a, c.point_a.x > 0.0))
            .collect();
        if applied.is_empty() {
            prev_xi = None;
            continue;
        }
        if applied != last {
            switches += 1;
            last = applied;
        }
        let springs = sim.field.springs().springs();
        assert_eq!(springs.len(), 1, "one spring for the pair");
        let xi = springs[0].xi;
        if let Some(p) = prev_xi {
            max_jump = max_jump.max((xi - p).norm());
        }
        prev_xi = Some(xi);
    }
    eprintln!("{switches} changes of the applied corners; largest step of ξ {max_jump:.3e}");
    assert!(switches >= 4, "the block must rock: {switches}");
}

/// Bodies given ids keep their springs when the caller renumbers them: the same bodies in
/// reverse input order, with ids that follow them, give the same springs (by ids) and forces.
#[test]
fn springs_follow_the_ids_not_the_indices() {
    let (bodies, states, style, coeffs) = common::random_scene(5, 36);
    let n = bodies.len();
    let make = |order: &[usize]| {
        let b: Vec<_> = order.iter().map(|&k| bodies[k].clone()).collect();
        let s: Vec<_> = order.iter().map(|&k| states[k]).collect();
        let thetas: Vec<f64> = s.iter().map(|s| s.theta).collect();
        let mut f = ForceField::new(Model::Fraige, style, coeffs.clone(), &b, &thetas, 0.3);
        f.history = Some(FrictionHistory::default());
        f.set_ids(order.iter().map(|&k| 1000 + k as u64).collect());
        f.history_dt = 1e-3;
        let poses: Vec<Pose> = s.iter().map(|s| Pose::at(s.center)).collect();
        let twists: Vec<Twist> = s
            .iter()
            .map(|s| Twist {
                velocity: s.velocity,
                omega: s.omega,
            })
            .collect();
        for _ in 0..3 {
            f.compute(&poses, &twists);
        }
        f
    };
    let forward: Vec<usize> = (0..n).collect();
    let backward: Vec<usize> = (0..n).rev().collect();
    let (a, b) = (make(&forward), make(&backward));
    assert!(a.springs().len() > 10);
    assert_eq!(a.springs().len(), b.springs().len());
    for (x, y) in a.springs().springs().iter().zip(b.springs().springs()) {
        assert_eq!(x.ids, y.ids);
        assert!(
            (x.xi - y.xi).norm() <= 1e-15 * x.xi.norm().max(1e-300) + 1e-18,
            "{x:?} {y:?}"
        );
    }
    for k in 0..n {
        let fa = a.forces().force[k];
        let fb = b.forces().force[n - 1 - k];
        assert!((fa - fb).norm() <= 1e-12 * fa.norm().max(1.0));
    }
}

/// The contact records carry their pair's spring, seen from the record's first body.
#[test]
fn contact_records_show_the_spring() {
    let mut sim = pile(Model::Fraige, 0.3, Reorder::Never);
    sim.steps(100);
    sim.field.record_contacts = true;
    sim.step();
    let store = sim.field.springs();
    let mut seen = 0;
    for c in sim
        .pair_forces()
        .contacts
        .iter()
        .filter(|c| c.applied && c.separation < 0.0)
    {
        let (a, b) = (sim.field.id(c.body_a), sim.field.id(c.body_b));
        let xi = store.lookup(a, b).expect("a touching pair has a spring");
        assert_eq!(c.spring, xi);
        seen += 1;
    }
    assert!(seen > 10, "{seen}");
}
