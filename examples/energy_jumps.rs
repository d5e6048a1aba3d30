//! Where the soak pile's energy balance drifts: step by step, E = KE + PE + PE_gravity − w_ja
//! − w_diss of the kernel engine, split into the steps where E jumps (|ΔE| > 1e-3, some 1e4
//! times the smooth change of a step) and the rest, and each jump set against the interactions
//! (contact records) that appeared or vanished in that step.
//!
//! ```sh
//! cargo run --release --example energy_jumps -- benches/soak/pile_1000.json 20000
//! ```
//!
//! Measured (README "Fuzzing and soak"): the jumps carry the whole drift, and each is a cohesive
//! vertex–vertex interaction that the law drops or takes back, of energy −½·k_na·(r_c − R)².

use std::collections::BTreeMap;

use rapier_dem::app::scene::Scene;
use rapier_dem::kernel::{ContactKind, ContactRecord, RotationRule, Simulation};

/// A step whose |ΔE| exceeds this is a jump.
const JUMP: f64 = 1e-3;

/// The recorded interactions of every pair, by pair (lower body first).
fn by_pair(sim: &Simulation) -> BTreeMap<(usize, usize), Vec<ContactRecord>> {
    let mut m: BTreeMap<_, Vec<_>> = BTreeMap::new();
    for c in &sim.field.forces().contacts {
        m.entry((c.body_a.min(c.body_b), c.body_a.max(c.body_b)))
            .or_default()
            .push(*c);
    }
    m
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(path), Some(n)) = (args.get(1), args.get(2).and_then(|s| s.parse::<u64>().ok()))
    else {
        eprintln!("usage: energy_jumps SCENE.json STEPS");
        std::process::exit(2);
    };
    let scene = Scene::from_path(path).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    let run = scene.run_spec(path).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    // One coefficient entry (the soak pile's): k_na of types 1–1.
    let (k_na, cutoff) = (scene.coeffs.get(1, 1).k_na, scene.style.cutoff);
    let mut sim = scene.simulation(run.dt, RotationRule::Richardson);
    sim.field.record_contacts = true;
    sim.steps(1);
    let e_start = sim.conserved_energy();
    let mut e = e_start;
    let mut pairs = by_pair(&sim);
    let (mut jumps, mut jump_sum, mut explained, mut vertex_vertex) = (0u64, 0.0, 0u64, 0u64);
    for k in 1..=n {
        sim.steps(1);
        let e_next = sim.conserved_energy();
        let next = by_pair(&sim);
        let de = e_next - e;
        if de.abs() > JUMP {
            jumps += 1;
            jump_sum += de;
            // The zone energy of the interactions that appeared, minus that of those that
            // vanished, in the pairs whose number of interactions changed: if the jump is
            // one dropped (or restored) interaction, ΔE is that change.
            let zone = |c: &ContactRecord| -0.5 * k_na * (cutoff - c.separation).powi(2);
            let mut change = 0.0;
            let mut at_corner = true;
            let keys: std::collections::BTreeSet<_> = pairs.keys().chain(next.keys()).collect();
            for key in keys {
                let (old, new) = (pairs.get(key), next.get(key));
                let (lo, ln) = (old.map_or(0, Vec::len), new.map_or(0, Vec::len));
                if lo == ln {
                    continue;
                }
                // The record in one list and not the other: the farthest from every record of
                // the other list (records move by ~1e-7 per step).
                let (more, less, sign) = if ln > lo {
                    (new.unwrap(), old.map_or(&[][..], Vec::as_slice), 1.0)
                } else {
                    (old.unwrap(), new.map_or(&[][..], Vec::as_slice), -1.0)
                };
                let apart = |c: &ContactRecord| {
                    less.iter()
                        .map(|o| (o.point_a - c.point_a).norm())
                        .fold(f64::INFINITY, f64::min)
                };
                if let Some(c) = more.iter().max_by(|a, b| apart(a).total_cmp(&apart(b))) {
                    change += sign * zone(c);
                    // Its foot point on the other core: at a vertex of it (a vertex–vertex
                    // interaction, taken by the law only when mutual)?
                    let corner = sim
                        .field
                        .world_vertices(c.body_b)
                        .iter()
                        .map(|v| (v - c.point_b).norm())
                        .fold(f64::INFINITY, f64::min);
                    at_corner &= c.separation > 0.0 && corner < 1e-3;
                }
            }
            if ((de - change) / de).abs() < 1e-2 {
                explained += 1;
                if at_corner {
                    vertex_vertex += 1;
                }
            }
            if jumps <= 5 {
                println!("step {k}: dE {de:+.6}, zone energy of the interaction gained or lost {change:+.6}");
            }
        }
        e = e_next;
        pairs = next;
    }
    let drift = e - e_start;
    println!(
        "{n} steps: drift {drift:+.6}; {jumps} jumps |dE| > {JUMP} sum {jump_sum:+.6}, the other steps {:+.6}; {explained} jumps within 1 % of the energy of one interaction gained or lost ({vertex_vertex} of them cohesive, R > 0, with the foot point within 1e-3 of a corner of the other body)",
        drift - jump_sum
    );
    let vv = sim
        .field
        .forces()
        .contacts
        .iter()
        .filter(|c| c.kind == ContactKind::VertexVertex)
        .count();
    println!("vertex-vertex interactions at the end: {vv}");
}
