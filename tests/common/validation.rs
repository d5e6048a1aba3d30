//! Physical validation scenarios of the corrected Fraige law (`Model::Fraige`) against closed
//! forms derived from the law's rules (`src/kernel/develop.rs`).
//!
//! Each function sets up a case with the kernel, runs it and returns the measured numbers with
//! their closed-form predictions and a sampled time series, so that the tests
//! (`tests/fraige_law.rs`) assert them and `examples/validation.rs` plots them.
//!
//! What the law gives, rule by rule, that the closed forms use:
//! - two disks: one interaction along the centre line, f_e + f_c unscaled; damping
//!   −c_n·v_n − c_t·v_t at the contact point once R ≤ EPS·rmin (EPS = 1e-3), which with a
//!   cutoff r_c > 0 is a thin damping zone 0 < R ≤ EPS·rmin *before* the surfaces touch;
//! - face-on polygons: one contact per vertex of the touching face (vertex–vertex when the
//!   corners coincide, counted once), both applied (δ_a = the face length), each with k_n,
//!   c_n, c_t; j_a = max(δ_a/(2·delta_ua), 1) scales the cohesion of contacts only, while a
//!   cohesive-zone interaction (R ≥ EPS·rmin) has unscaled cohesion and no damping;
//! - without history one Coulomb term per pair, −min(μ·Σf_e, c_t·|v_t|)·v̂_t, at the deepest
//!   applied contact, *on top of* the viscous −c_t·v_t of every applied contact;
//! - with history one spring per pair, capped at μ·Σf_e, again on top of the viscous terms.
#![allow(dead_code)]

use std::f64::consts::PI;

use nalgebra::Vector2;
use serde::Serialize;

use rapier_dem::kernel::law::EPS;
use rapier_dem::kernel::{
    Body, BodyState, CoeffTable, ContactRecord, ForceField, FrictionHistory, Model, PairCoeff,
    PairStyle, RotationRule, RoundedPolygon, Simulation,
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

/// Unit disk of radius ½.
fn disk() -> Body {
    unit_body(RoundedPolygon::disk(0.5))
}

/// Unit square, core 1 × 1, rounded 0.05.
fn square() -> Body {
    unit_body(RoundedPolygon::rectangle(1.0, 1.0, 0.05))
}

/// Surface separation of two bodies on the x axis whose surfaces touch at centre distance
/// `touch` (disks: 1; squares: core 1 + 2 × 0.05).
fn x_gap(sim: &Simulation, touch: f64) -> f64 {
    (sim.state(1).center - sim.state(0).center).norm() - touch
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
    /// What collides.
    pub case: &'static str,
    /// Normal damping coefficient of one contact.
    pub c_n: f64,
    /// Cutoff r_c (> 0: the damping zone 0 < R ≤ EPS·rmin acts before touching).
    pub cutoff: f64,
    /// Contacts carrying the force (stiffness n·k_n, damping n·c_n).
    pub contacts: f64,
    /// Measured restitution (−v_rel after / v_rel before).
    pub restitution: f64,
    /// Closed-form restitution.
    pub restitution_closed_form: f64,
    /// Measured contact time (R < 0, crossings interpolated).
    pub contact_time: f64,
    /// Closed-form contact time.
    pub contact_time_closed_form: f64,
    /// Largest |ω| of either body during the impact (face-on squares must not turn).
    pub max_omega: f64,
}

/// Runs a head-on impact of two unit-mass bodies at relative speed `v0` and returns
/// (restitution, contact time, largest |ω|). The contact time is the time with R < 0, its
/// two crossings of R = 0 interpolated linearly between steps.
fn run_impact(mut sim: Simulation, touch: f64, reach: f64) -> (f64, f64, f64) {
    let v0 = sim.state(1).velocity.x - sim.state(0).velocity.x;
    let (mut t_on, mut t_off) = (None, None);
    let mut prev = (sim.time(), x_gap(&sim, touch));
    let mut max_omega: f64 = 0.0;
    for _ in 0..2_000_000 {
        sim.step();
        let now = (sim.time(), x_gap(&sim, touch));
        max_omega = max_omega
            .max(sim.state(0).omega.abs())
            .max(sim.state(1).omega.abs());
        let cross = || prev.0 + (now.0 - prev.0) * prev.1 / (prev.1 - now.1);
        if prev.1 >= 0.0 && now.1 < 0.0 {
            t_on = Some(cross());
        }
        if prev.1 < 0.0 && now.1 >= 0.0 {
            t_off = Some(cross());
        }
        prev = now;
        // Out of every interaction (the damping zone included): the speed is final.
        if t_off.is_some() && now.1 > reach {
            break;
        }
    }
    let v1 = sim.state(1).velocity.x - sim.state(0).velocity.x;
    let tc = match (t_on, t_off) {
        (Some(a), Some(b)) => b - a,
        _ => f64::NAN,
    };
    (-v1 / v0, tc, max_omega)
}

/// Restitution with the damping zone: the relative motion m*·R'' = −c·R' over the zone
/// 0 < R ≤ ε loses c·ε/m* of relative speed on the way in and again on the way out, and the
/// oscillator in between returns e·(its entry speed): e_eff = (e·(v0 − cε/m*) − cε/m*)/v0.
pub fn restitution_with_zone(e: f64, c: f64, eps_zone: f64, m_eff: f64, v0: f64) -> f64 {
    let loss = c * eps_zone / m_eff;
    (e * (v0 - loss) - loss) / v0
}

/// Two unit-mass disks of radius ½ meeting head-on at relative speed 1 (k_n = 1e4, no
/// cohesion): restitution and contact time against the damped oscillator (k_n, c_n, m* = ½).
/// With `cutoff` > 0 the damping acts from R = EPS·rmin = 5e-4 on, before the surfaces touch
/// ([`restitution_with_zone`]).
pub fn disk_impact(c_n: f64, cutoff: f64, dt: f64) -> Impact {
    let k_n = 1e4;
    let sim = simulation(
        vec![disk(), disk()],
        &head_on(0.505, 0.5),
        style(c_n, 0.0, 0.0, cutoff),
        PairCoeff { k_n, k_na: 0.0 },
        false,
        dt,
        Vector2::zeros(),
    );
    let (e, tc, max_omega) = run_impact(sim, 1.0, cutoff.max(1e-3));
    let (e_th, tc_th) = damped_oscillator(k_n, c_n, 0.5);
    let zone = if cutoff > 0.0 { EPS * 0.5 } else { 0.0 };
    Impact {
        case: "disk-disk",
        c_n,
        cutoff,
        contacts: 1.0,
        restitution: e,
        restitution_closed_form: restitution_with_zone(e_th, c_n, zone, 0.5, 1.0),
        contact_time: tc,
        contact_time_closed_form: tc_th,
        max_omega,
    }
}

/// Two unit squares (rounded 0.05) meeting face-on at relative speed 1: the corner pairs of
/// the touching faces are two vertex–vertex contacts 1 apart, both applied, each with k_n and
/// c_n, so the closed form is the oscillator with 2·k_n and 2·c_n (m* = ½). With `cutoff` > 0
/// both contacts damp from R = EPS·rmin = 5e-5 on ([`restitution_with_zone`] with 2·c_n).
pub fn square_impact(c_n: f64, cutoff: f64, dt: f64) -> Impact {
    let k_n = 1e4;
    let sim = simulation(
        vec![square(), square()],
        &head_on(0.555, 0.5),
        style(c_n, 0.0, 0.0, cutoff),
        PairCoeff { k_n, k_na: 0.0 },
        false,
        dt,
        Vector2::zeros(),
    );
    let (e, tc, max_omega) = run_impact(sim, 1.1, cutoff.max(1e-3));
    let (e_th, tc_th) = damped_oscillator(2.0 * k_n, 2.0 * c_n, 0.5);
    let zone = if cutoff > 0.0 { EPS * 0.05 } else { 0.0 };
    Impact {
        case: "squares face-on",
        c_n,
        cutoff,
        contacts: 2.0,
        restitution: e,
        restitution_closed_form: restitution_with_zone(e_th, 2.0 * c_n, zone, 0.5, 1.0),
        contact_time: tc,
        contact_time_closed_form: tc_th,
        max_omega,
    }
}

/// Result of a cohesive rest-overlap case.
#[derive(Debug, Clone, Serialize)]
pub struct CohesiveRest {
    /// What rests.
    pub case: &'static str,
    /// The cohesion factor of the applied contacts (1 for disks).
    pub j_a: f64,
    /// Measured surface separation at rest (negative = overlap).
    pub separation: f64,
    /// Closed form −j_a·k_na·r_c/(k_n − j_a·k_na).
    pub separation_closed_form: f64,
    /// Sampled (time, separation).
    pub series: Vec<(f64, f64)>,
}

/// A cohesive pair (k_n 1000, k_na 50, r_c 0.1, c_n 5) approaching slowly settles where the
/// elastic repulsion −k_n·R balances the cohesion j_a·k_na·(r_c − R) of each contact:
/// R = −j_a·k_na·r_c/(k_n − j_a·k_na). Disks: j_a = 1 (disk–disk cohesion is unscaled).
/// Face-on squares with delta_ua = 0.2: two contacts 1 apart, j_a = 1/(2·0.2) = 2.5.
pub fn cohesive_rest(squares: bool) -> CohesiveRest {
    let (k_n, k_na, rc) = (1000.0, 50.0, 0.1);
    let (bodies, states, touch, j_a, delta_ua) = if squares {
        (vec![square(), square()], head_on(0.575, 0.1), 1.1, 2.5, 0.2)
    } else {
        (vec![disk(), disk()], head_on(0.525, 0.1), 1.0, 1.0, 0.5)
    };
    let mut sim = simulation(
        bodies,
        &states,
        PairStyle {
            c_n: 5.0,
            c_t: 0.0,
            mu: 0.0,
            delta_ua,
            cutoff: rc,
        },
        PairCoeff { k_n, k_na },
        false,
        1e-4,
        Vector2::zeros(),
    );
    let mut series = vec![(0.0, x_gap(&sim, touch))];
    for k in 1..=100_000 {
        sim.step();
        if k % 500 == 0 {
            series.push((sim.time(), x_gap(&sim, touch)));
        }
    }
    CohesiveRest {
        case: if squares {
            "squares face-on"
        } else {
            "disk-disk"
        },
        j_a,
        separation: x_gap(&sim, touch),
        separation_closed_form: -j_a * k_na * rc / (k_n - j_a * k_na),
        series,
    }
}

/// Result of a cohesive capture run.
#[derive(Debug, Clone, Serialize)]
pub struct Capture {
    /// What separates.
    pub case: &'static str,
    /// Initial relative speed / escape speed.
    pub factor: f64,
    /// Escape speed √(2·depth/m*).
    pub v_escape: f64,
    /// Ended within the cutoff.
    pub bound: bool,
    /// Final separation.
    pub gap: f64,
    /// Final relative speed (escaped: the speed at infinity).
    pub final_speed: f64,
    /// Closed form of the speed at infinity √(v0² − v_escape²) (NaN when bound).
    pub final_speed_closed_form: f64,
}

/// A cohesive pair (k_n 1000, k_na 50, r_c 0.1, no damping) starting at R = r_c/2 and
/// separating at `factor`·v_escape. Disks: one interaction, depth ½k_na(r_c/2)². Face-on
/// squares (delta_ua 0.2): two cohesive-zone vertex–vertex interactions with unscaled
/// cohesion (j_a only scales contacts), depth 2·½k_na(r_c/2)². v_escape = √(2·depth/m*),
/// m* = ½; escaping, the pair keeps √(v0² − v_escape²).
pub fn cohesive_capture(squares: bool, factor: f64) -> Capture {
    let (k_na, rc) = (50.0, 0.1);
    let (n, touch) = if squares { (2.0, 1.1) } else { (1.0, 1.0) };
    let depth = n * 0.5 * k_na * (0.5 * rc) * (0.5 * rc);
    let v_escape = (2.0 * depth / 0.5f64).sqrt();
    let v = factor * v_escape;
    let bodies = if squares {
        vec![square(), square()]
    } else {
        vec![disk(), disk()]
    };
    let mut sim = simulation(
        bodies,
        &head_on(0.5 * touch + 0.25 * rc, -0.5 * v),
        PairStyle {
            c_n: 0.0,
            c_t: 0.0,
            mu: 0.0,
            delta_ua: 0.2,
            cutoff: rc,
        },
        PairCoeff { k_n: 1000.0, k_na },
        false,
        1e-5,
        Vector2::zeros(),
    );
    for _ in 0..100_000 {
        sim.step();
    }
    let gap = x_gap(&sim, touch);
    let final_speed = (sim.state(1).velocity.x - sim.state(0).velocity.x).abs();
    Capture {
        case: if squares {
            "squares face-on"
        } else {
            "disk-disk"
        },
        factor,
        v_escape,
        bound: gap <= rc,
        gap,
        final_speed,
        final_speed_closed_form: (v * v - v_escape * v_escape).sqrt(),
    }
}

/// The shape placed on the incline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Slider {
    /// A unit square, rounded 0.05: two applied contacts (its bottom corners).
    Square,
    /// A uniform disk of radius 0.5: one contact.
    Disk,
}

/// Result of a block or disk on a fixed incline under gravity.
#[derive(Debug, Clone, Serialize)]
pub struct Incline {
    /// Incline angle (rad).
    pub theta: f64,
    /// Friction coefficient.
    pub mu: f64,
    /// Tangential damping of each contact.
    pub c_t: f64,
    /// Friction history on.
    pub history: bool,
    /// The slider.
    pub slider: Slider,
    /// Applied contacts with the ramp.
    pub contacts: f64,
    /// Time step.
    pub dt: f64,
    /// Steps before `settle` (excluded from the measurements).
    pub settle_steps: usize,
    /// Measured mean acceleration along the slope after settling, positive down-slope.
    pub acceleration: f64,
    /// Final speed along the slope, positive down-slope.
    pub speed: f64,
    /// Largest |down-slope displacement − its value at settling| after settling.
    pub creep: f64,
    /// Final surface separation of the contact(s) (from the record; negative = overlap).
    pub separation: f64,
    /// Final ω.
    pub omega: f64,
    /// Sampled (time, down-slope displacement, down-slope speed, ω).
    pub series: Vec<(f64, f64, f64, f64)>,
}

/// A body on a fixed ramp of angle `theta` (the ramp a 40 × 1 rectangle rounded 0.05; k_n
/// 1e5, c_n 20, dt 2e-5, g = 9.81, unit mass; `steps` steps, the first `settle` of which are
/// not measured). It starts at its equilibrium overlap, at rest.
pub fn incline(
    theta: f64,
    mu: f64,
    c_t: f64,
    history: bool,
    slider: Slider,
    steps: usize,
    settle: usize,
) -> Incline {
    let k_n = 1e5;
    let dt = 2e-5;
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
        style(20.0, c_t, mu, 0.0),
        PairCoeff { k_n, k_na: 0.0 },
        history,
        dt,
        Vector2::new(0.0, -G),
    );
    sim.field.record_contacts = true;
    let down = Vector2::new(-theta.cos(), -theta.sin());
    let sample = |sim: &Simulation| {
        let s = sim.state(1);
        (
            sim.time(),
            (s.center - states[1].center).dot(&down),
            s.velocity.dot(&down),
            s.omega,
        )
    };
    let mut series = vec![sample(&sim)];
    let mut at_settle = sample(&sim);
    let mut creep: f64 = 0.0;
    for k in 1..=steps {
        sim.step();
        let now = sample(&sim);
        if k == settle {
            at_settle = now;
        }
        if k >= settle {
            creep = creep.max((now.1 - at_settle.1).abs());
        }
        if k % (steps / 400).max(1) == 0 {
            series.push(now);
        }
    }
    let end = sample(&sim);
    let applied: Vec<&ContactRecord> = sim
        .pair_forces()
        .contacts
        .iter()
        .filter(|c| c.applied)
        .collect();
    let separation =
        applied.iter().map(|c| c.separation).sum::<f64>() / applied.len().max(1) as f64;
    Incline {
        theta,
        mu,
        c_t,
        history,
        slider,
        contacts: applied.len() as f64,
        dt,
        settle_steps: settle,
        acceleration: (end.2 - at_settle.2) / (end.0 - at_settle.0),
        speed: end.2,
        creep,
        separation,
        omega: end.3,
        series,
    }
}

/// The measured acceleration of a sliding run at sample `k` (central difference over ±`h`
/// samples) with the speed there: (v, a).
pub fn acceleration_at(r: &Incline, k: usize, h: usize) -> (f64, f64) {
    let (a, b) = (r.series[k - h], r.series[k + h]);
    ((r.series[k].2), (b.2 - a.2) / (b.0 - a.0))
}

/// Sliding with history: the spring is capped at μ·Σf_e = μ·m·g·cos θ and every applied
/// contact adds −c_t·v: a = g(sin θ − μ cos θ) − n_c·c_t·v/m (m = 1).
pub fn sliding_acceleration(r: &Incline, v: f64) -> f64 {
    G * (r.theta.sin() - r.mu * r.theta.cos()) - r.contacts * r.c_t * v
}

/// Creep without history below tan θ = μ: the viscous −c_t·v of each of the n_c applied
/// contacts plus the pair's Coulomb term −min(μ·Σf_e, c_t·v) (= −c_t·v while c_t·v < μ·Σf_e)
/// balance gravity: v = m·g·sin θ/((n_c + 1)·c_t).
pub fn creep_speed(r: &Incline) -> f64 {
    G * r.theta.sin() / ((r.contacts + 1.0) * r.c_t)
}

/// Rolling without slip: the contact point, midway between the rounded surfaces, is at
/// r_c = r + R/2 from the disk's centre (R < 0 the overlap), so
/// a = g·sin θ/(1 + izz/(m·r_c²)) with izz = ½·m·r² (r = the rounded radius ½).
pub fn rolling_acceleration(theta: f64, lever: f64) -> f64 {
    let (r, m) = (0.5, 1.0);
    let izz = 0.5 * m * r * r;
    G * theta.sin() / (1.0 + izz / (m * lever * lever))
}

/// Result of an energy audit.
#[derive(Debug, Clone, Serialize)]
pub struct EnergyAudit {
    /// What is audited.
    pub case: &'static str,
    /// Time step.
    pub dt: f64,
    /// |mean over the last 10 % − mean over the first 10 %| of KE + PE − w_ja − w_diss,
    /// relative to the largest |KE| or |PE| seen.
    pub drift: f64,
    /// Peak-to-peak of the conserved quantity over the whole run, relative likewise.
    pub amplitude: f64,
    /// Largest |w_ja| seen (the j_a work must swing).
    pub work_ja_swing: f64,
    /// Sampled (time, KE, PE, w_ja, conserved).
    pub series: Vec<(f64, f64, f64, f64, f64)>,
}

/// Two cohesive squares bound face to face (two contacts 1 apart, delta_ua 0.2, so
/// j_a = 2.5), no damping and no friction, for `steps` steps of `dt`. Without `switching`
/// they start in contact at R = −0.02, at rest, and oscillate about the rest overlap −0.0143
/// without leaving contact: the force is smooth and the j_a excess does work (w_ja) both
/// ways. With `switching` they start at R = 0.02 approaching at 0.1 and cross R = EPS·rmin
/// twice per oscillation: their cohesion jumps from k_na to j_a·k_na and back (tallied in
/// w_ja) and f_e has its kink at R = 0.
pub fn energy_audit_squares(dt: f64, steps: usize, switching: bool) -> EnergyAudit {
    let (states, case) = if switching {
        (
            head_on(0.56, 0.05),
            "squares face-on, j_a 2.5, through R = EPS·rmin",
        )
    } else {
        (head_on(0.54, 0.0), "squares face-on, j_a 2.5, in contact")
    };
    let sim = simulation(
        vec![square(), square()],
        &states,
        PairStyle {
            c_n: 0.0,
            c_t: 0.0,
            mu: 0.0,
            delta_ua: 0.2,
            cutoff: 0.1,
        },
        PairCoeff {
            k_n: 1e3,
            k_na: 50.0,
        },
        false,
        dt,
        Vector2::zeros(),
    );
    audit(case, sim, steps)
}

/// A cluster of 12 cohesive disks (interactions forming and breaking at the cutoff), no
/// damping.
pub fn energy_audit_disks(dt: f64, steps: usize) -> EnergyAudit {
    let bodies: Vec<Body> = (0..12).map(|_| disk()).collect();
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
    let sim = simulation(
        bodies,
        &states,
        PairStyle {
            c_n: 0.0,
            c_t: 0.0,
            mu: 0.0,
            delta_ua: 0.2,
            cutoff: 0.1,
        },
        PairCoeff {
            k_n: 1e3,
            k_na: 50.0,
        },
        false,
        dt,
        Vector2::zeros(),
    );
    audit("12 cohesive disks", sim, steps)
}

fn audit(case: &'static str, mut sim: Simulation, steps: usize) -> EnergyAudit {
    let mut conserved = Vec::with_capacity(steps);
    let mut series = vec![];
    let mut scale: f64 = 0.0;
    let mut swing: f64 = 0.0;
    for k in 0..steps {
        sim.step();
        let e = sim.conserved_energy();
        conserved.push(e);
        scale = scale
            .max(sim.kinetic_energy().abs())
            .max(sim.pair_energy().abs());
        swing = swing.max(sim.work_ja().abs());
        if k % (steps / 250).max(1) == 0 {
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
    let hi = conserved.iter().cloned().fold(f64::MIN, f64::max);
    let lo = conserved.iter().cloned().fold(f64::MAX, f64::min);
    EnergyAudit {
        case,
        dt: sim.dt,
        drift: (mean(&conserved[steps - tenth..]) - mean(&conserved[..tenth])).abs() / scale,
        amplitude: (hi - lo) / scale,
        work_ja_swing: swing,
        series,
    }
}
