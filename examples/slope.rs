//! A cohesionless pile of rounded polygons on a slope, with the corrected Fraige law and its
//! friction history: below the friction angle (tan θ < mu) the pile settles and holds instead
//! of creeping; run with `--no-history` to watch the same pile creep down (without history the
//! friction is viscous and cannot hold anything at rest).
//!
//! `cargo run --release --features rerun --example slope [-- --no-history]` writes
//! `recordings/slope.rrd`; without the `rerun` feature it just runs and prints the pile's mean
//! down-slope speed and the conserved energy KE + PE + PE_gravity − w_ja − w_diss.

use rapier_dem::app::scene::Scene;
use rapier_dem::kernel::{RotationRule, Simulation};

fn scene(history: bool) -> Result<Scene, Box<dyn std::error::Error>> {
    let mu: f64 = 0.5;
    let theta = (0.6 * mu).atan(); // well below the friction angle
    let (c, s) = (theta.cos(), theta.sin());
    let along = |u: f64, v: f64| [u * c - v * s, u * s + v * c]; // slope frame -> space
    let mut bodies = vec![serde_json::json!({
        "center": [0.0, 0.0], "theta": theta,
        "vertices": [[-15.0, -0.3], [15.0, -0.3], [15.0, 0.3], [-15.0, 0.3]],
        "rounded_radius": 0.05, "mass": 1.0, "fixed": true
    })];
    for row in 0..5 {
        for col in 0..12 {
            let k = row * 12 + col;
            let n = 3 + k % 4; // triangles to hexagons
            let r = 0.35;
            let verts: Vec<[f64; 2]> = (0..n)
                .map(|q| {
                    let a = std::f64::consts::TAU * q as f64 / n as f64;
                    [r * a.cos(), r * a.sin()]
                })
                .collect();
            let u = -5.0 + 0.85 * col as f64 + 0.4 * (row % 2) as f64;
            let v = 0.3 + 0.05 + 0.45 + 0.85 * row as f64;
            // a face down on the slope (the face between vertices 0 and 1 has its normal at π/n)
            let face_down = theta - std::f64::consts::FRAC_PI_2 - std::f64::consts::PI / n as f64;
            bodies.push(serde_json::json!({
                "center": along(u, v), "theta": face_down,
                "vertices": verts, "rounded_radius": 0.05, "mass": 1.0
            }));
        }
    }
    let mut doc = serde_json::json!({
        "model": "fraige",
        "params": {"c_n": 60.0, "c_t": 10.0, "mu": mu, "delta_ua": 0.5, "cutoff": 0.0,
                   "k_n": 5000.0, "k_na": 0.0},
        "gravity": [0.0, -9.81],
        "bodies": bodies,
        "steps": 40000, "dt": 2e-4, "snapshot_every": 100
    });
    if history {
        doc["history"] = serde_json::json!({});
    }
    Ok(Scene::from_json(&doc.to_string(), "slope")?)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let history = !std::env::args().any(|a| a == "--no-history");
    let scene = scene(history)?;
    let spec = scene.run_spec("slope")?;
    let mut field = scene.force_field(scene.default_skin());
    field.record_contacts = true;
    let mut sim = Simulation::new(
        scene.bodies.clone(),
        &scene.states,
        field,
        spec.dt,
        scene.gravity,
        RotationRule::Richardson,
    );
    let theta = scene.states[0].theta;
    let down = nalgebra::Vector2::new(-theta.cos(), -theta.sin());

    #[cfg(feature = "rerun")]
    let mut rec = {
        let out = if history {
            "recordings/slope.rrd"
        } else {
            "recordings/slope_no_history.rrd"
        };
        let title = if history {
            "slope: a pile on a slope below the friction angle, friction history on"
        } else {
            "slope: the same pile without friction history (creeps)"
        };
        let info = rapier_dem::app::record::scene_info(&scene, spec.dt, title);
        rapier_dem::record::rerun::Recorder::create(out, "rapier-dem", &info)?
    };

    let started = std::time::Instant::now();
    for n in 0..=spec.steps {
        if n > 0 {
            sim.step();
        }
        if n % spec.snapshot_every == 0 {
            #[cfg(feature = "rerun")]
            rec.log_simulation(&sim)?;
            if n % (50 * spec.snapshot_every) == 0 || n == spec.steps {
                let mobile = sim.bodies.iter().filter(|b| !b.fixed).count() as f64;
                let speed: f64 = sim
                    .states()
                    .iter()
                    .zip(&sim.bodies)
                    .filter(|(_, b)| !b.fixed)
                    .map(|(s, _)| s.velocity.dot(&down))
                    .sum::<f64>()
                    / mobile;
                println!(
                    "step {n:6}  t {:5.2}  mean down-slope speed {speed:+.3e}  KE+PE+PE_grav-w_ja-w_diss {:.6}  w_diss {:.4}",
                    sim.time(),
                    sim.conserved_energy(),
                    sim.work_diss()
                );
            }
        }
    }
    println!(
        "{} steps of {} bodies in {:.2} s ({} friction history)",
        spec.steps,
        sim.bodies.len(),
        started.elapsed().as_secs_f64(),
        if history { "with" } else { "without" }
    );
    #[cfg(feature = "rerun")]
    {
        let summary = rec.finish()?;
        println!("wrote {} ({} frames)", summary.path, summary.frames);
    }
    Ok(())
}
