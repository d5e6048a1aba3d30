//! Cost of Rerun recording: µs per logged frame, bytes per body per frame, and the fraction of
//! the run time spent logging every K steps (kernel engine, contacts recorded).
//!
//! `cargo run --release --features rerun --example record_bench [--every K] [--steps S] [SCENE.json ...]`
//! (default: `benches/scenes/squares_32.json pile_1000.json pile_10000.json lattice_10000.json`,
//! K = 10, S = the scene's `steps`). Recordings go to the system temporary directory and are
//! deleted afterwards.

use std::error::Error;
use std::time::Instant;

use rapier_dem::kernel::{RotationRule, Simulation};
use rapier_dem::record::rerun::Recorder;

use rapier_dem::app::scene::Scene;

fn simulation(scene: &Scene, dt: f64, contacts: bool) -> Simulation {
    let mut field = scene.force_field(scene.default_skin());
    field.record_contacts = contacts;
    Simulation::new(
        scene.bodies.clone(),
        &scene.states,
        field,
        dt,
        scene.gravity,
        RotationRule::Richardson,
    )
}

struct Measured {
    frames: u64,
    bytes: u64,
    log_secs: f64,
    total_secs: f64,
    contacts: usize,
}

/// Runs `steps` steps, logging step 0 and every `every` steps (`every` = 0: no recording, and
/// no contact records).
fn run(
    scene: &Scene,
    dt: f64,
    steps: u64,
    every: u64,
    path: &std::path::Path,
) -> Result<Measured, Box<dyn Error>> {
    let mut sim = simulation(scene, dt, every > 0);
    let start = Instant::now();
    let mut rec = if every > 0 {
        let info = rapier_dem::app::record::scene_info(scene, dt, "record_bench");
        let mut r = Recorder::create(path, "rapier-dem-bench", &info)?;
        r.log_simulation(&sim)?;
        Some(r)
    } else {
        None
    };
    let mut contacts = 0;
    for n in 1..=steps {
        // Contact records only for the logged force evaluations.
        sim.field.record_contacts = every > 0 && n % every == 0;
        sim.step();
        if let Some(r) = rec.as_mut() {
            if n % every == 0 {
                contacts += sim
                    .pair_forces()
                    .contacts
                    .iter()
                    .filter(|c| c.applied)
                    .count();
                r.log_simulation(&sim)?;
            }
        }
    }
    let (frames, bytes, log_secs) = match rec {
        Some(r) => {
            let s = r.finish()?;
            (s.frames, s.bytes, s.log_seconds)
        }
        None => (0, 0, 0.0),
    };
    Ok(Measured {
        frames,
        bytes,
        log_secs,
        total_secs: start.elapsed().as_secs_f64(),
        contacts,
    })
}

fn main() -> Result<(), Box<dyn Error>> {
    let mut every = 10u64;
    let mut steps: Option<u64> = None;
    let mut scenes = vec![];
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--every" => every = args.next().ok_or("--every K")?.parse()?,
            "--steps" => steps = Some(args.next().ok_or("--steps S")?.parse()?),
            _ => scenes.push(a),
        }
    }
    if every == 0 {
        return Err("--every must be >= 1".into());
    }
    if scenes.is_empty() {
        scenes = ["squares_32", "pile_1000", "pile_10000", "lattice_10000"]
            .iter()
            .map(|s| format!("benches/scenes/{s}.json"))
            .collect();
    }
    let dir = std::env::temp_dir();
    println!(
        "{:<34} {:>6} {:>6} {:>7} {:>10} {:>10} {:>9} {:>11} {:>11}",
        "scene",
        "bodies",
        "steps",
        "frames",
        "µs/frame",
        "B/body/fr",
        "contacts",
        "log share",
        "overhead"
    );
    for path in &scenes {
        let scene = Scene::from_path(path)?;
        let spec = scene.run_spec(path)?;
        let steps = steps.unwrap_or(spec.steps);
        let n = scene.bodies.len();
        let tag = std::process::id();
        let one = dir.join(format!("record_bench_{tag}_one.rrd"));
        let full = dir.join(format!("record_bench_{tag}_full.rrd"));
        // The fixed part of a file (blueprint, static data, footer): a recording of step 0 only.
        let single = run(&scene, spec.dt, 0, every, &one)?;
        let base = run(&scene, spec.dt, steps, 0, &full)?;
        let m = run(&scene, spec.dt, steps, every, &full)?;
        let per_frame_bytes = (m.bytes.saturating_sub(single.bytes)) as f64
            / (m.frames.saturating_sub(1).max(1)) as f64;
        println!(
            "{:<34} {:>6} {:>6} {:>7} {:>10.1} {:>10.1} {:>9.1} {:>10.1}% {:>10.1}%",
            path,
            n,
            steps,
            m.frames,
            1e6 * m.log_secs / m.frames as f64,
            per_frame_bytes / n as f64,
            m.contacts as f64 / (m.frames.saturating_sub(1).max(1)) as f64,
            100.0 * m.log_secs / m.total_secs,
            100.0 * (m.total_secs - base.total_secs) / m.total_secs,
        );
        let _ = std::fs::remove_file(&one);
        let _ = std::fs::remove_file(&full);
    }
    println!(
        "µs/frame: wall time inside Recorder::log per frame (building Arrow arrays, handing them to \
         Rerun's batcher; encoding and writing run on Rerun's threads).\n\
         B/body/fr: file bytes per body per frame beyond the fixed part (blueprint, static data).\n\
         log share: time inside Recorder::log / run time; overhead: (run time with recording − \
         without, contact records off) / run time with recording, logging every {every} steps."
    );
    Ok(())
}
