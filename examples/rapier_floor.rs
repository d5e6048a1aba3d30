//! What Rapier's own step costs per body on a DEM scene, without the DEM stage: the floor
//! under the Rapier engine (see BENCHMARKS.md, "The Rapier engine").
//!
//! The scene's grains become Rapier bodies exactly as `rapier-dem bench --engine rapier`
//! builds them (DEM collision group, so no grain pair reaches Rapier's narrow phase), then
//! `PhysicsPipeline::step` runs with nothing else, with a force written into every grain
//! between steps (as the stage does), and with the rotation written back as well (as the
//! stage's Richardson rule does).
//!
//! `cargo run --release --example rapier_floor -- benches/scenes/pile_10000.json [STEPS]`

use std::error::Error;
use std::time::Instant;

use rapier2d_f64::prelude::Vector;
use rapier_dem::app::rapier_f64::SceneWorld;
use rapier_dem::app::scene::Scene;
use rapier_dem::rapier::DemSettings;

/// What is written into every body between two steps.
#[derive(Clone, Copy, Debug)]
enum Touch {
    Nothing,
    Force,
    ForceAndRotation,
}

fn main() -> Result<(), Box<dyn Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: rapier_floor SCENE.json [STEPS]")?;
    let steps: usize = match args.next() {
        Some(s) => s.parse()?,
        None => 200,
    };
    let scene = Scene::from_path(&path)?;
    for touch in [Touch::Nothing, Touch::Force, Touch::ForceAndRotation] {
        let mut w = SceneWorld::new(&scene, 1e-4, DemSettings::default())?;
        let handles: Vec<_> = w.bodies.iter().map(|(h, _)| h).collect();
        let t0 = Instant::now();
        for _ in 0..steps {
            if !matches!(touch, Touch::Nothing) {
                for &h in &handles {
                    let Some(rb) = w.bodies.get_mut(h) else {
                        continue;
                    };
                    rb.reset_forces(false);
                    rb.add_force(Vector::new(0.0, 1e-3), false);
                    if matches!(touch, Touch::ForceAndRotation) {
                        let r = *rb.rotation();
                        rb.set_rotation(r, false);
                    }
                }
            }
            w.pipeline.step(
                w.gravity,
                &w.params,
                &mut w.islands,
                &mut w.broad_phase,
                &mut w.narrow_phase,
                &mut w.bodies,
                &mut w.colliders,
                &mut w.impulse_joints,
                &mut w.multibody_joints,
                &mut w.soft_bodies,
                &mut w.ccd,
                &(),
                &(),
            );
        }
        let secs = t0.elapsed().as_secs_f64();
        println!(
            "{touch:?}: Rapier's step {:.3} us per body-step ({} bodies, {steps} steps)",
            1e6 * secs / (steps * handles.len()) as f64,
            handles.len()
        );
    }
    Ok(())
}
