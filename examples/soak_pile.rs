//! The soak's pile, `benches/soak/pile_1000.json`: 1,000 grains (a mix of disks and
//! rounded 3- to 6-gons of size about 1) on a close grid in a box of three fixed walls
//! (floor, left, right) under g = (0, −1), with the `fraige` law, cohesive (k_na 20 against
//! k_n 1e4, cutoff 0.1), damped (c_n = c_t = 5), frictional (mu 0.5) and with friction history,
//! settled by the kernel for 100,000 steps of 2e-4 (the kinetic energy falls from 1.5e3 to
//! about 0.04), then written as a scene (the settled states; springs start unloaded) with
//! steps 1,000,000.
//!
//! `cargo run --release --example soak_pile [-- --grains N --settle S --seed K --out FILE]`;
//! then `rapier-dem soak benches/soak/pile_1000.json --engine kernel|rapier`.

use rapier_dem::app::import::scene_json;
use rapier_dem::app::scene::{BodyFile, HistoryFile, ParamsFile, Scene, SceneFile};
use rapier_dem::kernel::RotationRule;

/// The soak's time step.
const DT: f64 = 2e-4;

/// SplitMix64, for the pile.
struct Mix(u64);

impl Mix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// The loose pile: `grains` grains of extent at most 1 (disks of radius
/// 0.45–0.5, rounded 3- to 6-gons of circumradius 0.4–0.45 + 0.05) on a grid of pitch 1.05, 32
/// per row (neighbours start within the cohesion range); random angles, velocities of ±0.1 and
/// spins of ±0.5; a box of three fixed walls; `fraige` with friction history, cohesive.
fn pile_scene_file(grains: usize, seed: u64, disks_only: bool) -> SceneFile {
    let mut rng = Mix(seed ^ 0x5eed_50a4);
    let columns = 32usize;
    let pitch = 1.05;
    let width = columns as f64 * pitch;
    let rows = grains.div_ceil(columns).max(1);
    let mut bodies = Vec::with_capacity(grains + 3);
    let wall = |center: [f64; 2], w: f64, h: f64| BodyFile {
        center,
        theta: None,
        vertices: vec![
            [-0.5 * w, -0.5 * h],
            [0.5 * w, -0.5 * h],
            [0.5 * w, 0.5 * h],
            [-0.5 * w, 0.5 * h],
        ],
        rounded_radius: 0.05,
        mass: 1.0,
        velocity: None,
        omega: None,
        izz: None,
        body_type: None,
        fixed: Some(true),
    };
    let height = rows as f64 * pitch + 2.0;
    // Floor top at y = 0, inner walls at x = 0 and x = width.
    bodies.push(wall([0.5 * width, -0.5], width + 2.0, 1.0));
    bodies.push(wall([-0.5, 0.5 * height], 1.0, height + 2.0));
    bodies.push(wall([width + 0.5, 0.5 * height], 1.0, height + 2.0));
    for k in 0..grains {
        let (i, j) = (k % columns, k / columns);
        let center = [
            (i as f64 + 0.5) * pitch + rng.range(-0.01, 0.01),
            (j as f64 + 0.5) * pitch + 0.03 + rng.range(-0.01, 0.01),
        ];
        let kind = if disks_only {
            0
        } else {
            (rng.next() * 5.0) as usize
        };
        let (vertices, rounded_radius) = match kind {
            0 => (vec![[0.0, 0.0]], rng.range(0.45, 0.5)),
            n => {
                let n = n + 2; // 3- to 6-gons
                let r = rng.range(0.4, 0.45);
                let v = (0..n)
                    .map(|q| {
                        let a = std::f64::consts::TAU * q as f64 / n as f64;
                        [r * a.cos(), r * a.sin()]
                    })
                    .collect();
                (v, 0.05)
            }
        };
        bodies.push(BodyFile {
            center,
            theta: Some(rng.range(-3.0, 3.0)),
            vertices,
            rounded_radius,
            mass: 1.0,
            velocity: Some([rng.range(-0.1, 0.1), rng.range(-0.1, 0.1)]),
            omega: Some(rng.range(-0.5, 0.5)),
            izz: None,
            body_type: None,
            fixed: None,
        });
    }
    SceneFile {
        model: Some("fraige".into()),
        params: ParamsFile {
            c_n: 5.0,
            c_t: 5.0,
            mu: 0.5,
            delta_ua: 0.5,
            cutoff: 0.1,
            k_n: 1e4,
            k_na: 20.0,
        },
        pair_coeff: None,
        gravity: Some([0.0, -1.0]),
        history: Some(HistoryFile { k_t: None }),
        sim_box: None,
        bodies,
        steps: None,
        dt: Some(DT),
        snapshot_every: None,
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut grains = 1000usize;
    let mut settle = 100_000u64;
    let mut seed = 1u64;
    let mut out = String::from("benches/soak/pile_1000.json");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--grains" => grains = value()?.parse()?,
            "--settle" => settle = value()?.parse()?,
            "--seed" => seed = value()?.parse()?,
            "--out" => out = value()?,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let mut file = pile_scene_file(grains, seed, false);
    let scene = Scene::from_file(&file, "soak pile")?;
    let mut sim = scene.simulation(DT, RotationRule::Richardson);
    let t0 = std::time::Instant::now();
    let mut done = 0;
    while done < settle {
        let n = (settle - done).min(10_000);
        sim.try_steps(n)?;
        done += n;
        eprintln!(
            "settle: step {done}: ke {:.4e}, pe {:.4e}, springs {}, {:.0} s",
            sim.kinetic_energy(),
            sim.pair_energy(),
            sim.field.springs().len(),
            t0.elapsed().as_secs_f64()
        );
    }
    for (b, s) in file.bodies.iter_mut().zip(sim.states()) {
        if b.fixed == Some(true) {
            continue;
        }
        b.center = [s.center.x, s.center.y];
        b.theta = Some(s.theta);
        b.velocity = Some([s.velocity.x, s.velocity.y]);
        b.omega = Some(s.omega);
    }
    file.steps = Some(1_000_000);
    file.snapshot_every = Some(1_000_000);
    std::fs::write(&out, format!("{}\n", scene_json(&file)))?;
    eprintln!("wrote {out}: {grains} grains + 3 walls, settled {settle} steps");
    Ok(())
}
