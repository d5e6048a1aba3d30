//! Spatial reordering of the force stage's memory: roles and outputs stay by body index, so
//! a reordered field equals LAMMPS on the fixtures and the input-order field to round-off.

mod common;

use common::{read_fixture, scene_of, Rng};
use nalgebra::Vector2;
use rapier_dem::app::run::ForcesOutput;
use rapier_dem::kernel::{
    Body, BodyState, CoeffTable, ForceField, Forces, FrictionHistory, Model, PairStyle, Pose,
    Reorder, RotationRule, Simulation, Twist,
};

fn poses_twists(states: &[BodyState]) -> (Vec<Pose>, Vec<Twist>) {
    (
        states.iter().map(|s| Pose::at(s.center)).collect(),
        states
            .iter()
            .map(|s| Twist {
                velocity: s.velocity,
                omega: s.omega,
            })
            .collect(),
    )
}

/// Largest difference of forces, torques and energy, relative to max(1, largest value).
fn max_rel_diff(a: &Forces, b: &Forces) -> f64 {
    let s = a
        .force
        .iter()
        .map(|f| f.norm())
        .chain(a.torque.iter().map(|t| t.abs()))
        .fold(1.0f64, f64::max);
    let mut d = ((a.energy - b.energy).abs() / a.energy.abs().max(1.0)).max(0.0);
    for k in 0..a.force.len() {
        d = d.max((a.force[k] - b.force[k]).norm() / s);
        d = d.max((a.torque[k] - b.torque[k]).abs() / s);
    }
    d
}

/// The reordered memory layout (slots, vertex offsets, per-slot data) against LAMMPS. These
/// scenes are generated in near-spatial order, so the cell order rarely swaps the two bodies of
/// a pair; pair roles are exercised by the shuffled scenes below (a role mix-up fails there).
#[test]
fn reordered_field_equals_lammps_on_the_many_body_fixtures() {
    let cases = read_fixture("many_body.json");
    let mut checked = 0;
    for (k, case) in cases.as_array().unwrap().iter().enumerate() {
        let scene = scene_of(case, &format!("many_body#{k}"));
        let expected: ForcesOutput = serde_json::from_value(case["expected"].clone()).unwrap();
        let (poses, twists) = poses_twists(&scene.states);
        let mut field = scene.force_field(0.0);
        field.reorder = Reorder::Always;
        let f = field.compute(&poses, &twists).clone();
        assert!(
            field.is_reordered(),
            "case {k}: the memory order did not change"
        );
        let scale = common::scale(
            expected
                .bodies
                .iter()
                .flat_map(|b| [b.fx, b.fy, b.tz])
                .chain([expected.pe]),
        );
        for (i, b) in expected.bodies.iter().enumerate() {
            let err = (f.force[i].x - b.fx)
                .abs()
                .max((f.force[i].y - b.fy).abs())
                .max((f.torque[i] - b.tz).abs());
            // Measured: 2.0e-16 of the case's scale.
            assert!(err <= 2e-14 * scale, "case {k} body {i}: off by {err:e}");
        }
        assert!((f.energy - expected.pe).abs() <= 2e-14 * scale);
        checked += 1;
    }
    assert!(checked >= 3);
}

/// The properties tests' dense random packing, bodies in shuffled order.
fn shuffled_scene(seed: u64, n: usize) -> (Vec<Body>, Vec<BodyState>, PairStyle, CoeffTable) {
    let (bodies, states, style, coeffs) = common::random_scene(seed, n);
    let mut rng = Rng(seed ^ 0x5eed);
    let mut items: Vec<_> = bodies
        .into_iter()
        .zip(states)
        .map(|bs| (rng.next_u64(), bs))
        .collect();
    items.sort_by_key(|x| x.0);
    let (bodies, states) = items.into_iter().map(|(_, bs)| bs).unzip();
    (bodies, states, style, coeffs)
}

fn simulation(
    model: Model,
    reorder: Reorder,
    threads: usize,
    scene: &(Vec<Body>, Vec<BodyState>, PairStyle, CoeffTable),
) -> Simulation {
    let (b, s, style, c) = scene;
    let thetas: Vec<f64> = s.iter().map(|x| x.theta).collect();
    let mut ff = ForceField::new(model, *style, c.clone(), b, &thetas, 0.2);
    ff.reorder = reorder;
    ff.set_threads(threads);
    if model == Model::Fraige {
        ff.history = Some(FrictionHistory::default());
    }
    Simulation::new(
        b.clone(),
        s,
        ff,
        1e-3,
        Vector2::new(0.0, -1.0),
        RotationRule::Richardson,
    )
}

#[test]
fn shuffled_input_is_reordered_and_runs_like_the_input_order() {
    let scene = shuffled_scene(5, 3000);
    for model in [Model::Lammps2025, Model::Fraige] {
        let mut auto = simulation(model, Reorder::Auto, 1, &scene);
        let mut never = simulation(model, Reorder::Never, 1, &scene);
        assert!(
            auto.field.is_reordered(),
            "{model:?}: Auto left a shuffled scene alone"
        );
        assert!(!never.field.is_reordered());
        assert!(max_rel_diff(never.pair_forces(), auto.pair_forces()) < 1e-13);
        // The sums differ in the last bits; the 2025 law's discrete choices turn such a
        // difference into a jump sooner or later (measured: after 15 steps here), the
        // corrected law stays at round-off (1e-15 after 30 steps).
        let steps = if model == Model::Lammps2025 { 10 } else { 30 };
        for _ in 0..steps {
            auto.step();
            never.step();
        }
        let mut worst: f64 = 0.0;
        for (a, b) in auto.states().iter().zip(never.states()) {
            worst = worst
                .max((a.center - b.center).norm())
                .max((a.theta - b.theta).abs())
                .max((a.velocity - b.velocity).norm());
        }
        // Measured: 1.0e-15 (fraige), 7.2e-16 (lammps-2025).
        assert!(worst < 1e-13, "{model:?}: states differ by {worst:e}");
        if model == Model::Fraige {
            assert!(auto.field.springs().len() > 100);
            assert_eq!(auto.field.springs().len(), never.field.springs().len());
            // The store stays sorted by id (binary-search lookups).
            let ids: Vec<_> = auto
                .field
                .springs()
                .springs()
                .iter()
                .map(|s| s.ids)
                .collect();
            assert!(ids.windows(2).all(|w| w[0] < w[1]));
        }
        // Contacts name bodies by index: the same set as in input order.
        let key = |f: &Forces| {
            let mut v: Vec<_> = f.contacts.iter().map(|c| (c.body_a, c.body_b)).collect();
            v.sort_unstable();
            v
        };
        auto.field.record_contacts = true;
        never.field.record_contacts = true;
        auto.step();
        never.step();
        assert!(!auto.pair_forces().contacts.is_empty());
        assert_eq!(key(auto.pair_forces()), key(never.pair_forces()));
    }
}

/// Reordered (the parallel pair loop then mostly adds straight into owned bodies) and left
/// scattered (`Never`: most bodies meet pairs in several parts, so every body is gathered),
/// the results are those of one thread, bit for bit.
#[test]
fn reordered_results_are_bitwise_identical_for_any_thread_count() {
    let scene = shuffled_scene(9, 4500);
    for model in [Model::Lammps2025, Model::Fraige] {
        for reorder in [Reorder::Auto, Reorder::Never] {
            let run = |threads| {
                let mut sim = simulation(model, reorder, threads, &scene);
                for _ in 0..15 {
                    sim.step();
                }
                assert_eq!(sim.field.is_reordered(), reorder == Reorder::Auto);
                (sim.states(), sim.pair_energy().to_bits())
            };
            let (a, ea) = run(1);
            for threads in [2, 3] {
                let (b, eb) = run(threads);
                assert_eq!(ea, eb, "{model:?} {reorder:?} {threads}");
                for (x, y) in a.iter().zip(&b) {
                    assert_eq!(x.center.x.to_bits(), y.center.x.to_bits());
                    assert_eq!(x.center.y.to_bits(), y.center.y.to_bits());
                    assert_eq!(x.theta.to_bits(), y.theta.to_bits());
                    assert_eq!(x.omega.to_bits(), y.omega.to_bits());
                }
            }
        }
    }
}
