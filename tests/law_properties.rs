//! Balance laws and symmetries of the rewritten LAMMPS law and of `fraige`, on random dense
//! scenes of every shape kind (disks, rods, triangles to hexagons, irregular convex), with and
//! without friction history: Newton's third law and angular momentum to 1e-12, invariance
//! under a global translation and rotation, bitwise determinism for any thread count.

mod common;

use nalgebra::{Rotation2, Vector2};
use rapier_dem::kernel::{
    Body, BodyState, ForceField, Forces, FrictionHistory, Model, Pose, Twist,
};
#[cfg(feature = "parallel")]
use rapier_dem::kernel::{RotationRule, Simulation};

const MODELS: [Model; 2] = [Model::LammpsDevelop, Model::Fraige];

fn field(
    model: Model,
    seed: u64,
    n: usize,
    history: bool,
) -> (ForceField, Vec<Body>, Vec<BodyState>) {
    let (bodies, states, style, coeffs) = common::random_scene(seed, n);
    let thetas: Vec<f64> = states.iter().map(|s| s.theta).collect();
    let mut f = ForceField::new(model, style, coeffs, &bodies, &thetas, 0.2);
    if history {
        f.history = Some(FrictionHistory::default());
    }
    (f, bodies, states)
}

fn evaluate(f: &mut ForceField, states: &[BodyState], dt: f64) -> Forces {
    let poses: Vec<Pose> = states.iter().map(|s| Pose::at(s.center)).collect();
    let twists: Vec<Twist> = states
        .iter()
        .map(|s| Twist {
            velocity: s.velocity,
            omega: s.omega,
        })
        .collect();
    f.history_dt = dt;
    f.compute(&poses, &twists).clone()
}

/// |Σ F| / Σ|F| and |Σ (x × F + τ)| / Σ (|x × F| + |τ|), about the scene's centroid.
fn imbalance(states: &[BodyState], f: &Forces) -> (f64, f64, f64) {
    let c = states.iter().map(|s| s.center).sum::<Vector2<f64>>() / states.len() as f64;
    let (mut p, mut ps, mut l, mut ls) = (Vector2::zeros(), 0.0, 0.0, 0.0);
    for ((s, fk), &tk) in states.iter().zip(&f.force).zip(&f.torque) {
        let r = s.center - c;
        let m = r.x * fk.y - r.y * fk.x;
        p += fk;
        ps += fk.norm();
        l += m + tk;
        ls += m.abs() + tk.abs();
    }
    (p.norm() / ps, l.abs() / ls, ps)
}

#[test]
fn newton_third_law_and_angular_momentum_hold_to_1e12() {
    let mut worst = (0.0f64, 0.0f64);
    for model in MODELS {
        for seed in 0..40 {
            for history in [false, true] {
                let (mut f, _, states) = field(model, seed, 36, history);
                // Two evaluations: the second with stretched springs.
                evaluate(&mut f, &states, 0.0);
                let forces = evaluate(&mut f, &states, 1e-3);
                let (dp, dl, scale) = imbalance(&states, &forces);
                assert!(scale > 1.0, "{model:?} seed {seed}: nothing interacts");
                assert!(
                    dp <= 1e-12 && dl <= 1e-12,
                    "{model:?} seed {seed} history {history}: {dp:e} {dl:e}"
                );
                worst = (worst.0.max(dp), worst.1.max(dl));
            }
        }
    }
    eprintln!("worst |ΣF|/Σ|F| {:.2e}, |ΣL|/Σ|L| {:.2e}", worst.0, worst.1);
}

/// The same scene moved by a translation and turned by a rotation: forces turn with it and
/// torques and energy stay, to 1e-12 relative to the scene's largest values (measured 9.7e-14
/// for a shift of (3.25, −1.5); the rounding of the moved coordinates grows with the shift:
/// 1.3e-12 at (37.25, −12.5), in LAMMPS develop's p − h quotient). (A knife edge of
/// a geometric test, where a translation's rounding moves a quantity across a threshold of the
/// law, would show as one pair out of tolerance; the seeds here have none.)
#[test]
fn forces_are_invariant_under_a_global_translation_and_rotation() {
    let mut worst = 0.0f64;
    for model in MODELS {
        for seed in 100..130 {
            let (mut f, bodies, states) = field(model, seed, 30, false);
            let base = evaluate(&mut f, &states, 0.0);
            let (shift, angle) = (Vector2::new(3.25, -1.5), 0.7 + 0.01 * seed as f64);
            let rot = Rotation2::new(angle);
            let moved: Vec<BodyState> = states
                .iter()
                .map(|s| BodyState {
                    center: rot * s.center + shift,
                    theta: s.theta + angle,
                    velocity: rot * s.velocity,
                    omega: s.omega,
                })
                .collect();
            let thetas: Vec<f64> = moved.iter().map(|s| s.theta).collect();
            let (_, _, style, coeffs) = common::random_scene(seed, 30);
            let mut g = ForceField::new(model, style, coeffs, &bodies, &thetas, 0.2);
            let turned = evaluate(&mut g, &moved, 0.0);
            let fs = base.force.iter().map(|v| v.norm()).fold(1.0, f64::max);
            let ts = base.torque.iter().map(|t| t.abs()).fold(1.0, f64::max);
            for k in 0..bodies.len() {
                let df = (turned.force[k] - rot * base.force[k]).norm() / fs;
                let dt = (turned.torque[k] - base.torque[k]).abs() / ts;
                worst = worst.max(df).max(dt);
                assert!(
                    df <= 1e-12 && dt <= 1e-12,
                    "{model:?} seed {seed} body {k}: {df:e} {dt:e}"
                );
            }
            let de = (turned.energy - base.energy).abs() / base.energy.abs().max(1.0);
            assert!(de <= 1e-12, "{model:?} seed {seed}: energy {de:e}");
        }
    }
    eprintln!("worst relative change under translation + rotation {worst:.2e}");
}

#[cfg(feature = "parallel")]
#[test]
fn runs_are_bitwise_identical_for_any_thread_count() {
    // Large enough for the pool to be used (2,048 bodies and up).
    for model in MODELS {
        let run = |threads: usize| {
            let (mut f, bodies, states) = field(model, 7, 2500, true);
            f.set_threads(threads);
            let mut sim = Simulation::new(
                bodies,
                &states,
                f,
                1e-3,
                Vector2::new(0.0, -1.0),
                RotationRule::Richardson,
            );
            sim.steps(30);
            let springs = sim.field.springs().clone();
            (sim.states(), sim.work_ja(), sim.work_diss(), springs)
        };
        let one = run(1);
        assert!(one.3.len() > 100, "{model:?}: {} springs", one.3.len());
        for threads in [2, 3] {
            let other = run(threads);
            assert_eq!(one.0, other.0, "{model:?} {threads} threads");
            assert_eq!(
                (one.1.to_bits(), one.2.to_bits()),
                (other.1.to_bits(), other.2.to_bits())
            );
            assert_eq!(one.3, other.3, "{model:?} {threads} threads: springs");
        }
    }
}
