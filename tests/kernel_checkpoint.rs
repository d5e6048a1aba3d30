//! `Simulation::checkpoint` / `restore` in-process: a shuffled, reordered (memory order ≠
//! input order) cohesive packing with friction history, saved at step 300 through CBOR and
//! restored into a run built afresh, equals the uninterrupted run bit for bit at step 900 (on
//! another thread count); the same restore without the field's memory (order and Verlet
//! anchors) does not; checkpoints that do not fit are refused and change nothing.

mod common;

use common::{random_scene, Rng};
use rapier_dem::kernel::{
    FieldMemory, ForceField, FrictionHistory, KernelError, Model, Reorder, RotationRule,
    Simulation, SimulationCheckpoint,
};

fn build(threads: usize) -> Simulation {
    let (mut bodies, mut states, style, coeffs) = random_scene(17, 1100);
    // Shuffled input order: the spatial reordering has work to do.
    let mut rng = Rng(5);
    for k in (1..bodies.len()).rev() {
        let j = rng.below(k + 1);
        bodies.swap(k, j);
        states.swap(k, j);
    }
    let thetas: Vec<f64> = states.iter().map(|s| s.theta).collect();
    let mut field =
        ForceField::try_new(Model::Fraige, style, coeffs, &bodies, &thetas, 0.3).unwrap();
    field.reorder = Reorder::Always;
    field
        .set_history(Some(FrictionHistory {
            k_t: None,
            per_type: vec![],
        }))
        .unwrap();
    field.set_threads(threads);
    Simulation::try_new(
        bodies,
        &states,
        field,
        2e-3,
        nalgebra::Vector2::new(0.0, -1.0),
        RotationRule::Richardson,
    )
    .unwrap()
}

fn bits(sim: &Simulation) -> Vec<u64> {
    let mut out = vec![
        sim.pair_energy().to_bits(),
        sim.work_ja().to_bits(),
        sim.work_diss().to_bits(),
    ];
    for s in sim.states() {
        for x in [
            s.center.x,
            s.center.y,
            s.theta,
            s.velocity.x,
            s.velocity.y,
            s.omega,
        ] {
            out.push(x.to_bits());
        }
    }
    out
}

fn cbor(cp: &SimulationCheckpoint) -> SimulationCheckpoint {
    let mut bytes = vec![];
    ciborium::into_writer(cp, &mut bytes).unwrap();
    ciborium::from_reader(&bytes[..]).unwrap()
}

#[test]
fn a_restored_run_goes_on_bit_for_bit_and_needs_the_field_memory() {
    let mut reference = build(1);
    reference.steps(900);
    assert!(
        reference.field.is_reordered(),
        "the memory order must differ from the input"
    );
    assert!(!reference.field.springs().is_empty(), "springs to carry");
    let want = bits(&reference);

    let mut first = build(2);
    first.steps(300);
    let cp = cbor(&first.checkpoint());
    assert!(!cp.memory.body_of.is_empty() && !cp.memory.anchors.is_empty());
    drop(first);

    let mut resumed = build(1);
    resumed.restore(&cp).unwrap();
    resumed.steps(600);
    assert_eq!(resumed.step_count(), 900);
    assert!(
        bits(&resumed) == want,
        "restored run differs from the uninterrupted one"
    );
    assert_eq!(resumed.field.springs(), reference.field.springs());

    // Without the memory the pairs are summed in another order and the list is rebuilt at
    // other steps: the run differs (which is why the checkpoint holds it).
    let mut forgetful = build(1);
    forgetful
        .restore(&SimulationCheckpoint {
            memory: FieldMemory::default(),
            ..cp.clone()
        })
        .unwrap();
    forgetful.steps(600);
    let got = bits(&forgetful);
    let differing = got.iter().zip(&want).filter(|(a, b)| a != b).count();
    eprintln!(
        "without the field memory: {differing} of {} numbers differ",
        want.len()
    );
    assert!(
        differing > 0,
        "the memory made no difference: the test shows nothing"
    );
}

#[test]
fn checkpoints_that_do_not_fit_are_refused_and_change_nothing() {
    let mut sim = build(1);
    sim.steps(20);
    let cp = sim.checkpoint();
    let before = bits(&sim);
    let check = |sim: &mut Simulation, cp: SimulationCheckpoint, needle: &str| match sim
        .restore(&cp)
    {
        Err(KernelError::Checkpoint(m)) => assert!(m.contains(needle), "{m:?} lacks {needle:?}"),
        other => panic!("expected a refusal naming {needle:?}, got {other:?}"),
    };
    let mut c = cp.clone();
    c.version = 99;
    check(&mut sim, c, "version");
    let mut c = cp.clone();
    c.center.pop();
    check(&mut sim, c, "center");
    let mut c = cp.clone();
    c.velocity[3][1] = f64::NAN;
    check(&mut sim, c, "velocity");
    let mut c = cp.clone();
    c.dt *= 2.0;
    check(&mut sim, c, "dt");
    let mut c = cp.clone();
    c.theta0[7] += 1e-9;
    check(&mut sim, c, "body 7");
    let mut c = cp.clone();
    c.memory.body_of[0] = c.memory.body_of[1];
    check(&mut sim, c, "permutation");
    let mut c = cp.clone();
    c.memory.anchors.truncate(3);
    check(&mut sim, c, "anchors");
    let mut c = cp.clone();
    c.image = vec![[0, 0]; c.center.len()];
    check(&mut sim, c, "image");
    assert!(bits(&sim) == before, "a refused checkpoint changed the run");
    sim.restore(&cp).unwrap();
    assert!(bits(&sim) == before);
}
