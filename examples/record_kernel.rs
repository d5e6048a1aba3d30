//! 32 rounded squares settling in a box of fixed walls, stepped by the kernel `Simulation`.
//!
//! `cargo run --release --features rerun --example record_kernel` writes
//! `recordings/record_kernel.rrd` (open it with `rerun recordings/record_kernel.rrd`, viewer
//! 0.36.3); without the `rerun` feature the example just runs and prints the energies.
//! An optional argument overrides the output path.

use rapier_dem::app::scene::Scene;
use rapier_dem::kernel::Simulation;

/// The scene, built in code as a scene-file JSON document (see `scene-format.md`).
fn scene() -> Result<Scene, Box<dyn std::error::Error>> {
    let square = |x: f64, y: f64, theta: f64, t: i64| {
        serde_json::json!({
            "center": [x, y], "theta": theta,
            "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
            "rounded_radius": 0.1, "mass": 1.0, "type": t
        })
    };
    let wall = |x: f64, y: f64, w: f64, h: f64| {
        serde_json::json!({
            "center": [x, y],
            "vertices": [[-w / 2.0, -h / 2.0], [w / 2.0, -h / 2.0], [w / 2.0, h / 2.0], [-w / 2.0, h / 2.0]],
            "rounded_radius": 0.1, "mass": 1.0, "type": 2, "fixed": true
        })
    };
    let mut bodies = Vec::new();
    for row in 0..4 {
        for col in 0..8 {
            let x = -5.95 + 1.7 * col as f64 + if row % 2 == 1 { 0.4 } else { 0.0 };
            let y = 1.2 + 1.7 * row as f64;
            bodies.push(square(x, y, 0.15 * (row * 8 + col) as f64, 1));
        }
    }
    bodies.push(wall(0.0, -0.5, 16.0, 0.6)); // floor
                                             // The side walls stop 0.5 above the floor: walls do not touch (no wall-wall pair energy).
    bodies.push(wall(-7.7, 5.0, 0.6, 9.6)); // left
    bodies.push(wall(7.7, 5.0, 0.6, 9.6)); // right
    let doc = serde_json::json!({
        "params": {"c_n": 2.0, "c_t": 1.0, "mu": 0.3, "delta_ua": 0.5, "cutoff": 0.05,
                   "k_n": 1000.0, "k_na": 2.0},
        "gravity": [0.0, -2.0],
        "bodies": bodies,
        "steps": 6000, "dt": 0.001, "snapshot_every": 20
    });
    Ok(Scene::from_json(&doc.to_string(), "record_kernel")?)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scene = scene()?;
    let spec = scene.run_spec("record_kernel")?;
    let mut field = scene.force_field(scene.default_skin());
    field.record_contacts = true; // contact points and forces in the recording
    let mut sim = Simulation::new(
        scene.bodies.clone(),
        &scene.states,
        field,
        spec.dt,
        scene.gravity,
        rapier_dem::kernel::RotationRule::Richardson,
    );

    #[cfg(feature = "rerun")]
    let mut rec = {
        let out = std::env::args()
            .nth(1)
            .unwrap_or_else(|| "recordings/record_kernel.rrd".into());
        let info = rapier_dem::app::record::scene_info(
            &scene,
            spec.dt,
            "record_kernel: 32 rounded squares in a box",
        );
        let options = rapier_dem::record::rerun::RecordOptions {
            playback_fps: Some(30.0 * spec.snapshot_every as f64), // 30 frames per second
            ..Default::default()
        };
        rapier_dem::record::rerun::Recorder::create_with(out, "rapier-dem", &info, options)?
    };

    for n in 0..=spec.steps {
        if n > 0 {
            // Contact records only for the force evaluations that are logged.
            sim.field.record_contacts = n % spec.snapshot_every == 0 || n == spec.steps;
            sim.step();
        }
        if n % spec.snapshot_every == 0 || n == spec.steps {
            #[cfg(feature = "rerun")]
            rec.log_simulation(&sim)?;
            if n % (10 * spec.snapshot_every) == 0 || n == spec.steps {
                let (kt, kr) = sim.kinetic_energy_parts();
                let pe = sim.pair_energy();
                println!(
                    "step {n:5}  t = {:6.3}  ke_trans = {kt:.6e}  ke_rot = {kr:.6e}  pe = {pe:.6e}  contacts = {}",
                    sim.time(),
                    sim.pair_forces().contacts.iter().filter(|c| c.applied).count()
                );
            }
        }
    }

    #[cfg(feature = "rerun")]
    {
        let summary = rec.finish()?;
        println!(
            "wrote {} ({} frames, {} bytes, {:.1} µs per frame logging)",
            summary.path,
            summary.frames,
            summary.bytes,
            1e6 * summary.log_seconds / summary.frames.max(1) as f64
        );
    }
    Ok(())
}
