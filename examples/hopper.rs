//! A hopper: cohesive rounded polygons (hexagons, pentagons, squares) poured under gravity
//! into a V of fixed DEM walls, discharging through the outlet into a bin of fixed DEM walls.
//!
//! `cargo run --release --example hopper [STEPS]` (default 25000 steps of 2e-4 = 5 s).
//! With `--features rerun` it also writes `recordings/hopper.rrd`.

use std::error::Error;
use std::time::Instant;

use rapier2d_f64::prelude::*;
use rapier_dem::kernel::{PairCoeff, PairStyle, RoundedPolygon};
use rapier_dem::rapier::f64::{dem_integration_parameters, DemCollider, DemStage};

fn main() -> Result<(), Box<dyn Error>> {
    let steps: u64 = match std::env::args().nth(1) {
        Some(s) => s.parse()?,
        None => 25_000,
    };
    let dt = 2e-4;
    // Stiff, damped, mildly cohesive: the pull at touching is k_na·cutoff = 0.3, about a third
    // of a grain's weight.
    let mut dem = DemStage::new(
        PairStyle {
            c_n: 4.0,
            c_t: 2.0,
            mu: 0.4,
            delta_ua: 0.2,
            cutoff: 0.03,
        },
        PairCoeff {
            k_n: 1.0e4,
            k_na: 10.0,
        },
    )?;
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();

    // The hopper: two walls from (±4, 4) down to (±0.8, 0), outlet 1.6 wide (~4 grains).
    let outlet = 0.8;
    for side in [-1.0, 1.0] {
        let (top, bottom) = (
            Vector::new(4.0 * side, 4.0),
            Vector::new(outlet * side, 0.0),
        );
        let along = top - bottom;
        let normal_out = Vector::new(along.y, -along.x).normalize() * side;
        let centre = 0.5 * (top + bottom) + normal_out * 0.15;
        dem.insert_body(
            &mut bodies,
            &mut colliders,
            RigidBodyBuilder::fixed()
                .translation(centre)
                .rotation(along.y.atan2(along.x)),
            DemCollider::new(
                RoundedPolygon::rectangle(along.length() + 0.3, 0.2, 0.05)?,
                1.0,
            ),
        )?;
    }
    // The bin below the outlet: a floor and two side walls, 0.1 apart (walls never touch).
    for (c, w, h) in [
        (Vector::new(0.0, -6.2), 12.4, 0.4),
        (Vector::new(-6.0, -3.9), 0.4, 3.8),
        (Vector::new(6.0, -3.9), 0.4, 3.8),
    ] {
        dem.insert_body(
            &mut bodies,
            &mut colliders,
            RigidBodyBuilder::fixed().translation(c),
            DemCollider::new(RoundedPolygon::rectangle(w, h, 0.05)?, 1.0),
        )?;
    }
    // Grains: a 15 × 16 block above the hopper, poured from rest.
    let shapes = [
        RoundedPolygon::regular(6, 0.17, 0.03)?,
        RoundedPolygon::regular(5, 0.18, 0.03)?,
        RoundedPolygon::rectangle(0.26, 0.26, 0.03)?,
    ];
    let mut grains = vec![];
    for iy in 0..16 {
        for ix in 0..15 {
            let k = (ix + 2 * iy) % shapes.len();
            let p = Vector::new(-3.15 + 0.45 * ix as f64, 4.6 + 0.45 * iy as f64);
            let h = dem.insert_body(
                &mut bodies,
                &mut colliders,
                RigidBodyBuilder::dynamic()
                    .translation(p)
                    .rotation(0.3 * (ix + iy) as f64),
                DemCollider::new(shapes[k].clone(), 0.1),
            )?;
            grains.push(h);
        }
    }
    let poured = grains.len();

    let params = dem_integration_parameters(dt);
    let gravity = Vector::new(0.0, -9.81);
    let mut pipeline = PhysicsPipeline::new();
    let mut islands = IslandManager::new();
    let mut broad_phase = BroadPhaseBvh::new();
    let mut narrow_phase = NarrowPhase::new();
    let mut impulse_joints = ImpulseJointSet::new();
    let mut multibody_joints = MultibodyJointSet::new();
    let mut soft_bodies = SoftBodySet::new();
    let mut ccd = CCDSolver::new();

    // RECORDING (feature `rerun`): every grain as one instance of one entity, every
    // 250 steps, to recordings/hopper.rrd.
    #[cfg(feature = "rerun")]
    let mut recorder = rapier_dem::record::rerun::Recorder::create(
        "recordings/hopper.rrd",
        "rapier-dem hopper",
        &rapier_dem::record::SceneInfo::from_rapier_f64(
            &dem,
            &bodies,
            params.dt,
            "# hopper: cohesive rounded polygons discharging into a bin",
        ),
    )?;
    #[cfg(feature = "rerun")]
    recorder.log_rapier_f64(&mut dem, &bodies, gravity, params.dt)?;

    println!("hopper: {poured} grains, {steps} steps of dt {dt}");
    let every = (steps / 10).max(1);
    let start = Instant::now();
    for n in 1..=steps {
        dem.step(
            &mut pipeline,
            gravity,
            &params,
            &mut islands,
            &mut broad_phase,
            &mut narrow_phase,
            &mut bodies,
            &mut colliders,
            &mut impulse_joints,
            &mut multibody_joints,
            &mut soft_bodies,
            &mut ccd,
            &(),
            &(),
        )?;
        #[cfg(feature = "rerun")]
        if n % 250 == 0 || n == steps {
            recorder.log_rapier_f64(&mut dem, &bodies, gravity, params.dt)?;
        }
        if n % every == 0 || n == steps {
            let e = dem.energies(&bodies, gravity, params.dt)?;
            let discharged = grains
                .iter()
                .filter(|h| bodies[h.body].translation().y < -0.3)
                .count();
            println!(
                "step {n:>6}  t {:.2}  discharged {discharged:>4} of {poured}  ke {:.4}  pe {:.4}",
                n as f64 * dt,
                e.kinetic(),
                e.pair
            );
        }
    }
    let secs = start.elapsed().as_secs_f64();
    let discharged = grains
        .iter()
        .filter(|h| bodies[h.body].translation().y < -0.3)
        .count();
    println!(
        "steps {steps}, time {:.3}, discharged {discharged} of {poured}, {:.2} s wall, {:.3e} body-steps/s",
        steps as f64 * dt,
        secs,
        (poured as u64 * steps) as f64 / secs
    );
    #[cfg(feature = "rerun")]
    {
        let s = recorder.finish()?;
        println!(
            "recording {}: {} frames, {} bytes",
            s.path, s.frames, s.bytes
        );
    }
    Ok(())
}
