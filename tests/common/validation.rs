//! Physical validation scenarios of the corrected Fraige law against closed forms.
//!
//! Each function sets up a two-body case with the kernel, runs it and returns the measured
//! numbers with their closed-form predictions and a sampled time series, so that the tests
//! (`tests/fraige_law.rs`) assert them and `examples/validation.rs` plots them.
#![allow(dead_code)]

use std::f64::consts::PI;

use nalgebra::Vector2;
use serde::Serialize;

use rapier_dem::kernel::{
    Body, BodyState, CoeffTable, ForceField, FrictionHistory, Model, PairCoeff, PairStyle,
    RotationRule, RoundedPolygon, Simulation,
};

/// Gravity of the incline scenarios.
pub const G: f64 = 9.81;

fn style(c_n: f64, c_t: f64, mu: f64, cutoff: f64) -> PairStyle {
    PairStyle {
        c_n,
        c_t,
        mu,
        delta_ua: 0.5,
        cutoff,
    }
}

fn simulation(
    bodies: Vec<Body>,
    states: &[BodyState],
    st: PairStyle,
    coeff: PairCoeff,
    history: bool,
    dt: f64,
    gravity: Vector2<f64>,
) -> Simulation {
    let thetas: Vec<f64> = states.iter().map(|s| s.theta).collect();
    let mut field = ForceField::new(
        Model::Fraige,
        st,
        CoeffTable::new(1, coeff),
        &bodies,
        &thetas,
        0.1,
    );
    if history {
        field.history = Some(FrictionHistory::default());
    }
    Simulation::new(bodies, states, field, dt, gravity, RotationRule::Richardson)
}

/// Two bodies on the x axis at ±`x`, the left one moving at +`v`, the right one at −`v`.
fn head_on(x: f64, v: f64) -> Vec<BodyState> {
    let at = |x: f64, v: f64| BodyState {
        center: Vector2::new(x, 0.0),
        velocity: Vector2::new(v, 0.0),
        ..Default::default()
    };
    vec![at(-x, v), at(x, -v)]
}

/// A unit-mass body of `shape`.
fn unit_body(shape: Result<RoundedPolygon, rapier_dem::kernel::ShapeError>) -> Body {
    Body::new(shape.expect("valid shape"), 1.0).expect("valid body")
}

/// Closed-form restitution of a linear spring–dashpot: e = exp(−πη/√(1−η²)),
/// η = c/(2√(k·m*)), and the contact time π/(√(k/m*)·√(1−η²)).
pub fn damped_oscillator(k: f64, c: f64, m_eff: f64) -> (f64, f64) {
    let eta = c / (2.0 * (k * m_eff).sqrt());
    let root = (1.0 - eta * eta).sqrt();
    ((-PI * eta / root).exp(), PI / ((k / m_eff).sqrt() * root))
}

/// Result of a head-on impact.
#[derive(Debug, Clone, Serialize)]
pub struct Impact {
    /// Normal damping used.
    pub c_n: f64,
    /// Measured restitution (−v_rel after / v_rel before).
    pub restitution: f64,
    /// Closed-form restitution.
    pub restitution_closed_form: f64,
    /// Measured contact time.
    pub contact_time: f64,
    /// Closed-form contact time.
    pub contact_time_closed_form: f64,
}

fn run_impact(
    bodies: Vec<Body>,
    states: Vec<BodyState>,
    st: PairStyle,
    k_n: f64,
    dt: f64,
) -> (f64, f64) {
    let mut sim = simulation(
        bodies,
        &states,
        st,
        PairCoeff { k_n, k_na: 0.0 },
        false,
        dt,
        Vector2::zeros(),
    );
    let v0 = sim.state(1).velocity.x - sim.state(0).velocity.x;
    let (mut t_on, mut t_off) = (None, None);
    for _ in 0..2_000_000 {
        sim.step();
        let touching = sim.pair_forces().force[0].norm() > 0.0;
        if touching && t_on.is_none() {
            t_on = Some(sim.time());
        }
        if !touching && t_on.is_some() {
            t_off = Some(sim.time());
            break;
        }
    }
    let v1 = sim.state(1).velocity.x - sim.state(0).velocity.x;
    let tc = match (t_on, t_off) {
        (Some(a), Some(b)) => b - a,
        _ => f64::NAN,
    };
    (-v1 / v0, tc)
}

/// Two unit-mass disks of radius 0.5 meeting head-on at relative speed 1 (k_n = 1e4, no
/// cohesion, cutoff 0): restitution and contact time against the damped oscillator.
pub fn disk_impact(c_n: f64) -> Impact {
    let k_n = 1e4;
    let d = || unit_body(RoundedPolygon::disk(0.5));
    let states = head_on(0.505, 0.5);
    let (e, tc) = run_impact(vec![d(), d()], states, style(c_n, 0.0, 0.0, 0.0), k_n, 1e-5);
    let (e_th, tc_th) = damped_oscillator(k_n, c_n, 0.5);
    Impact {
        c_n,
        restitution: e,
        restitution_closed_form: e_th,
        contact_time: tc,
        contact_time_closed_form: tc_th,
    }
}

/// Two unit squares (rounded 0.05) meeting face-on: two contacts carry the force, so the
/// closed form uses stiffness 2·k_n and damping 2·c_n.
pub fn square_impact(c_n: f64) -> Impact {
    let k_n = 1e4;
    let sq = || unit_body(RoundedPolygon::rectangle(1.0, 1.0, 0.05));
    let states = head_on(0.555, 0.5);
    let (e, tc) = run_impact(
        vec![sq(), sq()],
        states,
        style(c_n, 0.0, 0.0, 0.0),
        k_n,
        1e-5,
    );
    let (e_th, tc_th) = damped_oscillator(2.0 * k_n, 2.0 * c_n, 0.5);
    Impact {
        c_n,
        restitution: e,
        restitution_closed_form: e_th,
        contact_time: tc,
        contact_time_closed_form: tc_th,
    }
}

/// Result of the cohesive rest-overlap case.
#[derive(Debug, Clone, Serialize)]
pub struct CohesiveRest {
    /// Measured surface separation at rest (negative = overlap).
    pub separation: f64,
    /// Closed form −k_na·r_c/(k_n − k_na).
    pub separation_closed_form: f64,
    /// Sampled (time, separation).
    pub series: Vec<(f64, f64)>,
}

/// Two cohesive disks (k_n 1000, k_na 50, r_c 0.1, damped) settle at the overlap where the
/// repulsion balances the cohesion.
pub fn cohesive_rest() -> CohesiveRest {
    let (k_n, k_na, rc) = (1000.0, 50.0, 0.1);
    let d = || unit_body(RoundedPolygon::disk(0.5));
    let states = head_on(0.525, 0.1);
    let mut sim = simulation(
        vec![d(), d()],
        &states,
        style(5.0, 0.0, 0.0, rc),
        PairCoeff { k_n, k_na },
        false,
        1e-4,
        Vector2::zeros(),
    );
    let gap = |sim: &Simulation| (sim.state(1).center - sim.state(0).center).norm() - 1.0;
    let mut series = vec![(0.0, gap(&sim))];
    for k in 1..=100_000 {
        sim.step();
        if k % 500 == 0 {
            series.push((sim.time(), gap(&sim)));
        }
    }
    CohesiveRest {
        separation: gap(&sim),
        separation_closed_form: -k_na * rc / (k_n - k_na),
        series,
    }
}

/// Whether a cohesive pair starting at R = r_c/2 with relative approach-away speed
/// `factor`·v_escape ends bound (no damping; well depth ½k_na(r_c/2)²).
pub fn cohesive_capture(factor: f64) -> (bool, f64) {
    let (k_n, k_na, rc) = (1000.0, 50.0, 0.1);
    let depth = 0.5 * k_na * (0.5 * rc) * (0.5 * rc);
    let v = factor * (2.0 * depth / 0.5f64).sqrt();
    let d = || unit_body(RoundedPolygon::disk(0.5));
    let states = head_on(0.5 + 0.25 * rc, -0.5 * v);
    let mut sim = simulation(
        vec![d(), d()],
        &states,
        style(0.0, 0.0, 0.0, rc),
        PairCoeff { k_n, k_na },
        false,
        1e-5,
        Vector2::zeros(),
    );
    for _ in 0..100_000 {
        sim.step();
    }
    let gap = (sim.state(1).center - sim.state(0).center).norm() - 1.0;
    (gap <= rc, gap)
}

/// Result of a block or disk on a fixed incline under gravity.
#[derive(Debug, Clone, Serialize)]
pub struct Incline {
    /// Incline angle (rad).
    pub theta: f64,
    /// Friction coefficient.
    pub mu: f64,
    /// Friction history on.
    pub history: bool,
    /// Measured acceleration along the slope, positive down-slope, after settling.
    pub acceleration: f64,
    /// Final speed along the slope, positive down-slope.
    pub speed: f64,
    /// Sampled (time, down-slope displacement, down-slope speed).
    pub series: Vec<(f64, f64, f64)>,
}

/// The shape placed on the incline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Slider {
    /// A unit square, rounded 0.05.
    Square,
    /// A uniform disk of radius 0.5.
    Disk,
}

/// A body on a fixed ramp (k_n 1e5, c_n 20, c_t 50, dt 2e-5, `steps` steps; the first
/// quarter settles, the acceleration is measured over the rest).
pub fn incline(theta: f64, mu: f64, history: bool, slider: Slider, steps: usize) -> Incline {
    let k_n = 1e5;
    let ramp = unit_body(RoundedPolygon::rectangle(40.0, 1.0, 0.05)).fixed(true);
    let (shape, half, contacts) = match slider {
        Slider::Square => (
            RoundedPolygon::rectangle(1.0, 1.0, 0.05).expect("square"),
            0.55,
            2.0,
        ),
        Slider::Disk => (RoundedPolygon::disk(0.5).expect("disk"), 0.5, 1.0),
    };
    let block = Body::new(shape, 1.0).expect("body");
    let normal = Vector2::new(-theta.sin(), theta.cos());
    // Start at the equilibrium overlap, so the block does not bounce.
    let overlap = G * theta.cos() / k_n / contacts;
    let states = vec![
        BodyState {
            theta,
            ..Default::default()
        },
        BodyState {
            center: normal * (0.55 + half - overlap),
            theta,
            ..Default::default()
        },
    ];
    let mut sim = simulation(
        vec![ramp, block],
        &states,
        style(20.0, 50.0, mu, 0.0),
        PairCoeff { k_n, k_na: 0.0 },
        history,
        2e-5,
        Vector2::new(0.0, -G),
    );
    let down = Vector2::new(-theta.cos(), -theta.sin());
    let sample = |sim: &Simulation| {
        let s = sim.state(1);
        (
            sim.time(),
            (s.center - states[1].center).dot(&down),
            s.velocity.dot(&down),
        )
    };
    let mut series = vec![sample(&sim)];
    let settle = steps / 4;
    let mut at_settle = sample(&sim);
    for k in 1..=steps {
        sim.step();
        if k == settle {
            at_settle = sample(&sim);
        }
        if k % (steps / 200).max(1) == 0 {
            series.push(sample(&sim));
        }
    }
    let end = sample(&sim);
    Incline {
        theta,
        mu,
        history,
        acceleration: (end.2 - at_settle.2) / (end.0 - at_settle.0),
        speed: end.2,
        series,
    }
}

/// Result of an energy audit without damping.
#[derive(Debug, Clone, Serialize)]
pub struct EnergyAudit {
    /// Time step.
    pub dt: f64,
    /// |mean over the last 10 % − mean over the first 10 %| of KE + PE − w_ja − w_diss,
    /// relative to the largest |KE| or |PE| seen.
    pub drift: f64,
    /// Peak-to-peak of the conserved quantity over the last 10 %, relative likewise.
    pub amplitude: f64,
    /// Work of the j_a excess at the end.
    pub work_ja: f64,
    /// Sampled (time, KE, PE, w_ja, conserved).
    pub series: Vec<(f64, f64, f64, f64, f64)>,
}

/// Two cohesive squares bound face to face (two contacts 1 apart, delta_ua 0.2, so
/// j_a = 2.5), no damping and no friction, for `steps` steps of `dt`.
pub fn energy_audit_squares(dt: f64, steps: usize) -> EnergyAudit {
    let sq = || unit_body(RoundedPolygon::rectangle(1.0, 1.0, 0.05));
    let states = head_on(0.56, 0.05);
    let st = PairStyle {
        c_n: 0.0,
        c_t: 0.0,
        mu: 0.0,
        delta_ua: 0.2,
        cutoff: 0.1,
    };
    let sim = simulation(
        vec![sq(), sq()],
        &states,
        st,
        PairCoeff {
            k_n: 1e3,
            k_na: 50.0,
        },
        false,
        dt,
        Vector2::zeros(),
    );
    audit(sim, dt, steps)
}

/// A cluster of 12 cohesive disks (contacts forming and breaking at the cutoff), no damping.
pub fn energy_audit_disks(dt: f64, steps: usize) -> EnergyAudit {
    let bodies: Vec<Body> = (0..12)
        .map(|_| unit_body(RoundedPolygon::disk(0.5)))
        .collect();
    // Small deterministic velocities.
    let states: Vec<BodyState> = (0..12)
        .map(|k| {
            let a = 2.399963 * k as f64;
            BodyState {
                center: Vector2::new((k % 4) as f64 * 1.02, (k / 4) as f64 * 1.02),
                velocity: Vector2::new(0.04 * a.cos(), 0.04 * a.sin()),
                ..Default::default()
            }
        })
        .collect();
    let st = PairStyle {
        c_n: 0.0,
        c_t: 0.0,
        mu: 0.0,
        delta_ua: 0.2,
        cutoff: 0.1,
    };
    let sim = simulation(
        bodies,
        &states,
        st,
        PairCoeff {
            k_n: 1e3,
            k_na: 50.0,
        },
        false,
        dt,
        Vector2::zeros(),
    );
    audit(sim, dt, steps)
}

fn audit(mut sim: Simulation, dt: f64, steps: usize) -> EnergyAudit {
    let mut conserved = Vec::with_capacity(steps);
    let mut series = vec![];
    let mut scale: f64 = 0.0;
    for k in 0..steps {
        sim.step();
        let e = sim.conserved_energy();
        conserved.push(e);
        scale = scale
            .max(sim.kinetic_energy().abs())
            .max(sim.pair_energy().abs());
        if k % (steps / 500).max(1) == 0 {
            series.push((
                sim.time(),
                sim.kinetic_energy(),
                sim.pair_energy(),
                sim.work_ja(),
                e,
            ));
        }
    }
    let tenth = (steps / 10).max(1);
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    let last = &conserved[steps - tenth..];
    let hi = last.iter().cloned().fold(f64::MIN, f64::max);
    let lo = last.iter().cloned().fold(f64::MAX, f64::min);
    EnergyAudit {
        dt,
        drift: (mean(last) - mean(&conserved[..tenth])).abs() / scale,
        amplitude: (hi - lo) / scale,
        work_ja: sim.work_ja(),
        series,
    }
}
