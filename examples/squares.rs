//! LAMMPS `examples/body/in.squares` through Rapier: the two rounded squares of
//! `data.squares` (4×4 cores with rounded radius 0.25, mass 1, izz 2.67) replicated 4×4
//! (32 squares), random velocities at T = 0.5 with zero total momentum,
//! `pair_style body/rounded/polygon 0.1 0.1 0.1 0.5 0.5`, `pair_coeff * * 100 2`, dt 0.001,
//! under `fix nve/body` (here: Rapier + the DEM stage, Richardson rotation) in a square box of
//! fixed DEM walls instead of LAMMPS's periodic box.
//!
//! `cargo run --release --example squares [STEPS]` (default 100000, LAMMPS's `steps`).
//! With `--features rerun` it also writes `recordings/squares.rrd`.

use std::error::Error;
use std::time::Instant;

use rapier2d_f64::prelude::*;
use rapier_dem::kernel::{Model, PairCoeff, PairStyle, RoundedPolygon};
use rapier_dem::rapier::f64::{dem_integration_parameters, DemCollider, DemStage};

/// Deterministic Gaussian numbers (LCG + Box–Muller).
struct Gauss(u64);

impl Gauss {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn next(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let steps: u64 = match std::env::args().nth(1) {
        Some(s) => s.parse()?,
        None => 100_000,
    };
    let (replicas, cell, temperature, dt) = (4usize, 12.0, 0.5, 0.001);
    // The LAMMPS 2025 law, as `pair_style body/rounded/polygon` computes it.
    let mut dem = DemStage::with_model(
        Model::Lammps2025,
        PairStyle {
            c_n: 0.1,
            c_t: 0.1,
            mu: 0.1,
            delta_ua: 0.5,
            cutoff: 0.5,
        },
        PairCoeff {
            k_n: 100.0,
            k_na: 2.0,
        },
    )?;
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();

    // data.squares: atoms at (0, 0) and (5, 1) in a 12 × 12 cell, replicated 4 × 4.
    let square = RoundedPolygon::rectangle(4.0, 4.0, 0.25)?;
    let (mass, izz) = (1.0, 2.67);
    let mut rng = Gauss(980411);
    let mut grains = vec![];
    let mut vels = vec![];
    for ry in 0..replicas {
        for rx in 0..replicas {
            for (x, y) in [(0.0, 0.0), (5.0, 1.0)] {
                let p = Vector::new(x + cell * rx as f64, y + cell * ry as f64);
                grains.push(p);
                vels.push((
                    Vector::new(rng.next(), rng.next()) * (temperature / mass).sqrt(),
                    rng.next() * (temperature / izz).sqrt(),
                ));
            }
        }
    }
    // `velocity create ... mom yes`: zero total momentum; then scale to T (2 + 1 dof per body).
    let mean = vels.iter().map(|v| v.0).sum::<Vector>() / vels.len() as f64;
    let mut ke = 0.0;
    for v in &mut vels {
        v.0 -= mean;
        ke += 0.5 * mass * v.0.length_squared() + 0.5 * izz * v.1 * v.1;
    }
    let dof = 3.0 * vels.len() as f64 - 2.0;
    let scale = (0.5 * dof * temperature / ke).sqrt();
    for (p, v) in grains.iter().zip(&vels) {
        dem.insert_body(
            &mut bodies,
            &mut colliders,
            RigidBodyBuilder::dynamic()
                .translation(*p)
                .linvel(v.0 * scale)
                .angvel(v.1 * scale),
            DemCollider::new(square.clone(), mass).izz(izz),
        )?;
    }
    // The box: the replicated cell spans [-6, 42]²; fixed DEM walls just outside it.
    // The side walls stop 1.25 short of the floor and ceiling: the walls do not touch each
    // other (no wall–wall pair energy), and a 4.5-wide square cannot pass the 0.75 gaps.
    let (lo, hi, t) = (-6.0, -6.0 + cell * replicas as f64, 1.0);
    let mid = 0.5 * (lo + hi);
    let (across, side) = (hi - lo + 4.0 * t, hi - lo - 2.5);
    for (c, w, h) in [
        (Vector::new(mid, lo - t), across, 2.0 * t),
        (Vector::new(mid, hi + t), across, 2.0 * t),
        (Vector::new(lo - t, mid), 2.0 * t, side),
        (Vector::new(hi + t, mid), 2.0 * t, side),
    ] {
        dem.insert_body(
            &mut bodies,
            &mut colliders,
            RigidBodyBuilder::fixed().translation(c),
            DemCollider::new(RoundedPolygon::rectangle(w, h, 0.25)?, 1.0),
        )?;
    }

    let params = dem_integration_parameters(dt);
    let gravity = Vector::ZERO;
    let mut pipeline = PhysicsPipeline::new();
    let mut islands = IslandManager::new();
    let mut broad_phase = BroadPhaseBvh::new();
    let mut narrow_phase = NarrowPhase::new();
    let mut impulse_joints = ImpulseJointSet::new();
    let mut multibody_joints = MultibodyJointSet::new();
    let mut soft_bodies = SoftBodySet::new();
    let mut ccd = CCDSolver::new();

    // RECORDING (feature `rerun`): every grain as one instance of one entity, every
    // 1000 steps, to recordings/squares.rrd.
    #[cfg(feature = "rerun")]
    let mut recorder = rapier_dem::record::rerun::Recorder::create(
        "recordings/squares.rrd",
        "rapier-dem squares",
        &rapier_dem::record::SceneInfo::from_rapier_f64(
            &dem,
            &bodies,
            params.dt,
            "# LAMMPS examples/body/in.squares through Rapier",
        ),
    )?;
    #[cfg(feature = "rerun")]
    recorder.log_rapier_f64(&mut dem, &bodies, gravity, params.dt)?;

    let e0 = dem.energies(&bodies, gravity, params.dt)?;
    println!(
        "squares: {} squares + 4 walls, {steps} steps of dt {dt}",
        grains.len()
    );
    println!("{:>8} {:>12} {:>12} {:>12}", "step", "ke", "pe", "etotal");
    println!(
        "{:>8} {:>12.6} {:>12.6} {:>12.6}",
        0,
        e0.kinetic(),
        e0.pair,
        e0.total()
    );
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
        if n % 1000 == 0 || n == steps {
            recorder.log_rapier_f64(&mut dem, &bodies, gravity, params.dt)?;
        }
        if n % every == 0 || n == steps {
            let e = dem.energies(&bodies, gravity, params.dt)?;
            println!(
                "{n:>8} {:>12.6} {:>12.6} {:>12.6}",
                e.kinetic(),
                e.pair,
                e.total()
            );
        }
    }
    let secs = start.elapsed().as_secs_f64();
    let e = dem.energies(&bodies, gravity, params.dt)?;
    println!(
        "steps {steps}, time {:.3}, energy drift {:.3e}, {:.2} s wall, {:.3e} body-steps/s",
        steps as f64 * dt,
        e.total() - e0.total(),
        secs,
        (grains.len() as u64 * steps) as f64 / secs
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
