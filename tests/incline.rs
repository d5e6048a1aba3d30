//! A block held by friction history on an incline below the friction angle does not creep:
//! its displacement down the slope after it has settled is bounded at about 100× what is
//! measured, far below what a creeping block covers (the same block without history creeps at
//! a viscous speed, 4.9e-3 over the measured quarter).
//!
//! The case of the README's validation table (tan θ = 0.8·mu, mu = 0.5, k_n 1e5, c_n 20,
//! c_t 50, dt 2e-5, 40,000 steps), set up here on its own.

use nalgebra::Vector2;
use rapier_dem::kernel::{
    Body, BodyState, CoeffTable, ForceField, FrictionHistory, Model, PairCoeff, PairStyle,
    RotationRule, RoundedPolygon, Simulation,
};

const G: f64 = 9.81;

/// Down-slope displacement of the block over the last quarter of the run (the first three
/// quarters let the tangential springs' oscillation decay), the largest down-slope speed over
/// that quarter, the final speed, and the displacement over the whole run.
struct Hold {
    creep: f64,
    speed: f64,
    last: f64,
    total: f64,
}

fn incline(history: bool, steps: usize) -> Hold {
    let mu: f64 = 0.5;
    let theta = (0.8 * mu).atan();
    let k_n = 1e5;
    let ramp = Body::new(RoundedPolygon::rectangle(40.0, 1.0, 0.05).unwrap(), 1.0)
        .unwrap()
        .fixed(true);
    let block = Body::new(RoundedPolygon::rectangle(1.0, 1.0, 0.05).unwrap(), 1.0).unwrap();
    let normal = Vector2::new(-theta.sin(), theta.cos());
    // At the equilibrium overlap of the two face contacts, so the block does not bounce.
    let overlap = G * theta.cos() / k_n / 2.0;
    let states = vec![
        BodyState {
            theta,
            ..Default::default()
        },
        BodyState {
            center: normal * (1.1 - overlap),
            theta,
            ..Default::default()
        },
    ];
    let style = PairStyle {
        c_n: 20.0,
        c_t: 50.0,
        mu,
        delta_ua: 0.5,
        cutoff: 0.0,
    };
    let bodies = vec![ramp, block];
    let thetas: Vec<f64> = states.iter().map(|s| s.theta).collect();
    let mut field = ForceField::try_new(
        Model::Fraige,
        style,
        CoeffTable::new(1, PairCoeff { k_n, k_na: 0.0 }),
        &bodies,
        &thetas,
        0.1,
    )
    .unwrap();
    if history {
        field.set_history(Some(FrictionHistory::default())).unwrap();
    }
    let mut sim = Simulation::try_new(
        bodies,
        &states,
        field,
        2e-5,
        Vector2::new(0.0, -G),
        RotationRule::Richardson,
    )
    .unwrap();
    let down = Vector2::new(-theta.cos(), -theta.sin());
    let along = |sim: &Simulation| (sim.state(1).center - states[1].center).dot(&down);
    let settle = 3 * steps / 4;
    sim.try_steps(settle as u64).unwrap();
    let settled = along(&sim);
    let mut speed = 0.0f64;
    for _ in settle..steps {
        sim.step();
        speed = speed.max(sim.state(1).velocity.dot(&down).abs());
    }
    sim.check_finite().unwrap();
    Hold {
        creep: along(&sim) - settled,
        speed,
        last: sim.state(1).velocity.dot(&down),
        total: along(&sim),
    }
}

/// Down-slope displacement over the last 10,000 steps (0.2 time units), measured 7.1e-15
/// (the corrected law of today: the develop law with the corrections of `fraige`).
const HOLD_CREEP: f64 = 1e-12;
/// The largest down-slope speed over them, measured 3.6e-12.
const HOLD_SPEED: f64 = 4e-10;

#[test]
fn block_on_incline_with_history_does_not_creep() {
    let held = incline(true, 40_000);
    eprintln!(
        "history, tan θ = 0.8 mu: displacement over the last quarter {:.2e} (bound \
         {HOLD_CREEP:e}), largest speed {:.2e} (bound {HOLD_SPEED:e}), final speed {:.1e}, \
         whole run {:.2e} (the springs' elastic settling)",
        held.creep, held.speed, held.last, held.total
    );
    assert!(
        held.creep.abs() <= HOLD_CREEP,
        "the block creeps: {:e}",
        held.creep
    );
    assert!(
        held.speed <= HOLD_SPEED,
        "the block moves: {:e}",
        held.speed
    );
    // The settling itself is the tangential springs' stretch under m·g·sin θ: tiny.
    assert!(held.total.abs() < 1e-3, "{:e}", held.total);
    // Without history the same block creeps at the viscous speed: the bound tells them apart.
    let free = incline(false, 40_000);
    eprintln!(
        "no history: displacement over the last quarter {:.3e}, speed {:.4}",
        free.creep, free.speed
    );
    assert!(free.creep > 1e6 * HOLD_CREEP, "{:e}", free.creep);
}
