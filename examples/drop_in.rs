//! An ordinary Rapier scene — a ground, a paddle driven by a motorised revolute joint, a few
//! plain rigid bodies — plus a pile of DEM grains. The integration is one call: the user's
//! `pipeline.step(...)` becomes `dem.step(&mut pipeline, ...)`, with the user's own hooks as
//! an argument (chained after the DEM hooks). Grains touch the ground, the paddle and the
//! plain bodies through Rapier's normal contacts, and each other through the DEM law.
//!
//! `cargo run --release --example drop_in [STEPS]` (default 20000 steps of 5e-4 = 10 s).
//! With `--features rerun` it also writes `recordings/drop_in.rrd`.

use std::error::Error;
use std::time::Instant;

use rapier2d_f64::prelude::*;
use rapier_dem::kernel::{PairCoeff, PairStyle, RoundedPolygon};
use rapier_dem::rapier::f64::{dem_integration_parameters, DemCollider, DemStage};

fn main() -> Result<(), Box<dyn Error>> {
    let steps: u64 = match std::env::args().nth(1) {
        Some(s) => s.parse()?,
        None => 20_000,
    };
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    let mut impulse_joints = ImpulseJointSet::new();

    // --- the ordinary Rapier scene ---
    let ground = bodies.insert(RigidBodyBuilder::fixed().translation(Vector::new(0.0, -0.5)));
    colliders.insert_with_parent(ColliderBuilder::cuboid(8.0, 0.5), ground, &mut bodies);
    for x in [-8.2, 8.2] {
        let wall = bodies.insert(RigidBodyBuilder::fixed().translation(Vector::new(x, 2.0)));
        colliders.insert_with_parent(ColliderBuilder::cuboid(0.2, 2.5), wall, &mut bodies);
    }
    // A paddle on a motorised hinge, sweeping through the pile.
    let hinge = bodies.insert(RigidBodyBuilder::fixed().translation(Vector::new(-4.0, 2.6)));
    let paddle = bodies.insert(RigidBodyBuilder::dynamic().translation(Vector::new(-4.0, 1.7)));
    colliders.insert_with_parent(
        ColliderBuilder::cuboid(0.08, 0.9).density(5.0),
        paddle,
        &mut bodies,
    );
    let joint = RevoluteJointBuilder::new()
        .local_anchor1(Vector::ZERO)
        .local_anchor2(Vector::new(0.0, 0.9))
        .motor_velocity(1.5, 50.0)
        .motor_max_force(400.0);
    impulse_joints.insert(hinge, paddle, joint, true);
    // A few plain rigid bodies dropped on the pile.
    let mut plain = vec![];
    for (k, x) in [-1.0, 1.0, 3.0].into_iter().enumerate() {
        let b =
            bodies.insert(RigidBodyBuilder::dynamic().translation(Vector::new(x, 5.0 + k as f64)));
        let shape = if k == 1 {
            ColliderBuilder::ball(0.35)
        } else {
            ColliderBuilder::cuboid(0.4, 0.25)
        };
        colliders.insert_with_parent(shape.density(2.0), b, &mut bodies);
        plain.push(b);
    }

    // --- the DEM pile: ordinary Rapier bodies with DEM colliders ---
    let mut dem = DemStage::new(
        PairStyle {
            c_n: 2.0,
            c_t: 1.0,
            mu: 0.4,
            delta_ua: 0.2,
            cutoff: 0.02,
        },
        PairCoeff {
            k_n: 5.0e3,
            k_na: 5.0,
        },
    )?;
    let shapes = [
        RoundedPolygon::regular(6, 0.16, 0.03)?,
        RoundedPolygon::rectangle(0.25, 0.2, 0.03)?,
        RoundedPolygon::disk(0.17)?,
    ];
    for iy in 0..8 {
        for ix in 0..20 {
            let p = Vector::new(-4.75 + 0.5 * ix as f64, 0.3 + 0.45 * iy as f64);
            dem.insert_body(
                &mut bodies,
                &mut colliders,
                RigidBodyBuilder::dynamic().translation(p),
                DemCollider::new(shapes[(ix + iy) % 3].clone(), 0.1),
            )?;
        }
    }

    // --- the loop: identical to a plain Rapier loop but for the one call ---
    let params = dem_integration_parameters(5e-4); // one substep, no CCD, no speed cap
    let gravity = Vector::new(0.0, -9.81);
    let mut pipeline = PhysicsPipeline::new();
    let mut islands = IslandManager::new();
    let mut broad_phase = BroadPhaseBvh::new();
    let mut narrow_phase = NarrowPhase::new();
    let mut multibody_joints = MultibodyJointSet::new();
    let mut soft_bodies = SoftBodySet::new();
    let mut ccd = CCDSolver::new();
    let user_hooks = (); // the user's own PhysicsHooks, if any
    let events = ();

    // RECORDING (feature `rerun`): every grain as one instance of one entity, every
    // 100 steps, to recordings/drop_in.rrd (the DEM grains; plain bodies are not drawn).
    #[cfg(feature = "rerun")]
    let mut recorder = rapier_dem::record::rerun::Recorder::create(
        "recordings/drop_in.rrd",
        "rapier-dem drop_in",
        &rapier_dem::record::SceneInfo::from_rapier_f64(
            &dem,
            &bodies,
            params.dt,
            "# drop_in: a DEM pile in an ordinary Rapier scene",
        ),
    )?;
    #[cfg(feature = "rerun")]
    recorder.log_rapier_f64(&mut dem, &bodies, gravity, params.dt)?;

    println!(
        "drop_in: {} DEM grains, {} plain bodies + paddle, {steps} steps",
        dem.len(),
        plain.len()
    );
    let every = (steps / 10).max(1);
    let start = Instant::now();
    for n in 1..=steps {
        // was: pipeline.step(gravity, &params, &mut islands, ..., &user_hooks, &events);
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
            &user_hooks,
            &events,
        )?;
        #[cfg(feature = "rerun")]
        if n % 100 == 0 || n == steps {
            recorder.log_rapier_f64(&mut dem, &bodies, gravity, params.dt)?;
        }
        if n % every == 0 || n == steps {
            let e = dem.energies(&bodies, gravity, params.dt)?;
            let chains = dem.contacts().filter(|c| c.applied).count();
            let paddle_omega = bodies[paddle].angvel();
            let heights: Vec<String> = plain
                .iter()
                .map(|b| format!("{:.2}", bodies[*b].translation().y))
                .collect();
            println!(
                "step {n:>6}  DEM ke {:.4} pe {:.4}  contacts {chains:>4}  paddle ω {:+.2}  plain bodies y [{}]",
                e.kinetic(),
                e.pair,
                paddle_omega,
                heights.join(", ")
            );
        }
    }
    let secs = start.elapsed().as_secs_f64();
    let e = dem.energies(&bodies, gravity, params.dt)?;
    println!(
        "steps {steps}, time {:.3}, DEM ke {:.4} pe {:.4}, {:.2} s wall, {:.3e} DEM body-steps/s",
        steps as f64 * params.dt,
        e.kinetic(),
        e.pair,
        secs,
        (dem.len() as u64 * steps) as f64 / secs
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
