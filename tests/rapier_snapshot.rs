//! Snapshot and restore (feature `serde`): a world of grains, fixed walls and one ordinary
//! collider saved at step 500 with Rapier's serde and the stage's, restored into fresh
//! objects, runs bitwise equal to the uninterrupted run to step 1,000 (f64, friction history
//! on, cohesive, user forces, a grain removed before the save).
#![cfg(all(feature = "f64", feature = "serde"))]

#[path = "common/rapier_world.rs"]
mod rapier_world;

use rapier2d_f64::prelude::*;
use rapier_dem::kernel::{BodyState, RoundedPolygon};
use rapier_dem::rapier::f64::{DemCollider, DemHandle, DemStage};
use rapier_world::{stage, World};
use serde::{Deserialize, Serialize};

/// Everything the user saves: Rapier's sets (the pipeline is scratch) and the stage.
#[derive(Serialize, Deserialize)]
struct Saved {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    params: IntegrationParameters,
    dem: DemStage,
}

fn build() -> (World, DemStage, Vec<DemHandle>) {
    let mut w = World::new(1e-3, Vector::new(0.0, -10.0));
    let mut dem = stage(20.0, 2.0);
    w.wall(&mut dem, 12.0, 0.5, Vector::new(0.0, -0.25));
    w.wall(&mut dem, 0.5, 6.0, Vector::new(-6.0, 3.0));
    let mut grains = vec![];
    for k in 0..24 {
        let (ix, iy) = (k % 6, k / 6);
        let shape = match k % 3 {
            0 => RoundedPolygon::disk(0.4).unwrap(),
            1 => RoundedPolygon::rectangle(0.7, 0.6, 0.05).unwrap(),
            _ => RoundedPolygon::regular(5, 0.4, 0.05).unwrap(),
        };
        let at = Vector::new(-4.0 + 0.95 * ix as f64, 0.6 + 0.9 * iy as f64);
        grains.push(
            dem.insert_body(
                &mut w.bodies,
                &mut w.colliders,
                RigidBodyBuilder::dynamic()
                    .translation(at)
                    .rotation(0.1 * k as f64)
                    .linvel(Vector::new(0.3, 0.0)),
                DemCollider::new(shape, 1.0),
            )
            .unwrap(),
        );
    }
    // An ordinary Rapier ball rolling into the pile, and a user force on one grain.
    let ball = w.bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(3.0, 1.0))
            .linvel(Vector::new(-2.0, 0.0)),
    );
    w.colliders
        .insert_with_parent(ColliderBuilder::ball(0.5).density(1.0), ball, &mut w.bodies);
    w.bodies[grains[7].body].add_force(Vector::new(0.0, 4.0), true);
    (w, dem, grains)
}

fn states(w: &World, dem: &mut DemStage) -> Vec<BodyState> {
    dem.evaluate(&w.bodies).unwrap();
    let mut out = vec![];
    dem.states_into(&w.bodies, w.gravity, w.params.dt, &mut out)
        .unwrap();
    out
}

#[test]
fn a_restored_world_runs_bitwise_as_the_uninterrupted_one() {
    let steps =
        |w: &mut World, dem: &mut DemStage, from: usize, to: usize, grains: &[DemHandle]| {
            for n in from..to {
                if n == 300 {
                    // A grain removed before the save: the snapshot holds the registry as it is.
                    w.remove_grain(dem, grains[20].body).unwrap();
                }
                w.step(dem).unwrap();
            }
        };
    let (mut w, mut dem, grains) = build();
    steps(&mut w, &mut dem, 0, 1000, &grains);
    let reference = states(&w, &mut dem);
    let reference_springs = dem.springs().clone();
    let reference_work = dem.work();
    let reference_pe = dem.pair_energy();
    let ball_ref = w
        .bodies
        .iter()
        .find(|(h, _)| !dem.contains(*h))
        .unwrap()
        .1
        .translation();

    let (mut w, mut dem, grains) = build();
    steps(&mut w, &mut dem, 0, 500, &grains);
    assert!(!dem.springs().is_empty(), "springs to save");
    let saved = Saved {
        bodies: w.bodies,
        colliders: w.colliders,
        islands: w.islands,
        broad_phase: w.broad_phase,
        narrow_phase: w.narrow_phase,
        impulse_joints: w.impulse_joints,
        multibody_joints: w.multibody_joints,
        soft_bodies: w.soft_bodies,
        ccd: w.ccd,
        params: w.params,
        dem,
    };
    let mut bytes = vec![];
    ciborium::into_writer(&saved, &mut bytes).unwrap();
    drop(saved);
    eprintln!("snapshot: {} bytes", bytes.len());
    let s: Saved = ciborium::from_reader(&bytes[..]).unwrap();
    let mut w = World {
        bodies: s.bodies,
        colliders: s.colliders,
        islands: s.islands,
        broad_phase: s.broad_phase,
        narrow_phase: s.narrow_phase,
        impulse_joints: s.impulse_joints,
        multibody_joints: s.multibody_joints,
        soft_bodies: s.soft_bodies,
        ccd: s.ccd,
        pipeline: PhysicsPipeline::new(),
        params: s.params,
        gravity: Vector::new(0.0, -10.0),
    };
    let mut dem = s.dem;
    assert_eq!(dem.step_count(), 500);
    steps(&mut w, &mut dem, 500, 1000, &grains);
    let restored = states(&w, &mut dem);
    assert_eq!(restored, reference, "bitwise");
    assert_eq!(dem.springs(), &reference_springs);
    assert_eq!(dem.work(), reference_work);
    assert_eq!(dem.pair_energy().to_bits(), reference_pe.to_bits());
    let ball = w
        .bodies
        .iter()
        .find(|(h, _)| !dem.contains(*h))
        .unwrap()
        .1
        .translation();
    assert_eq!(ball, ball_ref, "the ordinary ball too");
    assert!(
        restored.iter().any(|s| s.velocity.norm() > 1e-3),
        "the pile still moves at step 1,000"
    );
}

/// A snapshot that does not hold a stage is a serde error, not a panic.
#[test]
fn a_malformed_snapshot_is_an_error() {
    let mut bytes = vec![];
    ciborium::into_writer(&vec![1u32, 2, 3], &mut bytes).unwrap();
    assert!(ciborium::from_reader::<DemStage, _>(&bytes[..]).is_err());
    let (_, dem, _) = build();
    let mut bytes = vec![];
    ciborium::into_writer(&dem, &mut bytes).unwrap();
    bytes.truncate(bytes.len() / 2);
    assert!(ciborium::from_reader::<DemStage, _>(&bytes[..]).is_err());
}
