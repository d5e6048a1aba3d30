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

use rapier_dem::kernel::law::{normal_force, EPS};
use rapier_dem::kernel::{
    Body, BodyState, CoeffTable, ContactKind, ContactRecord, ForceField, FrictionHistory, Model,
    PairCoeff, PairStyle, RotationRule, RoundedPolygon, Simulation,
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

/// What a step-to-step jump of the conserved energy in the pile audit is traced to: the
/// discontinuities of the contact model, and the kink of the elastic law at R = 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum Rule {
    /// A contact (R < EPS·rmin) of a pair with three or more contacts formed, ended, or
    /// gained or lost its applied status: a third contact gets nothing (neither force nor
    /// energy), so its cohesive-zone energy vanishes or returns.
    ThirdContact,
    /// The choice of the applied contacts of a pair with two contacts changed: two contacts
    /// closer than EPS·rmin along the tangent get only the deepest applied, and both once
    /// they are farther apart.
    AppliedPair,
    /// An interaction switched between vertex–vertex (counted once, only for mutual nearest
    /// vertices) and vertex–edge, or appeared or vanished inside the cutoff by that rule.
    VertexVertexEdge,
    /// An interaction switched between contact (applied: j_a-scaled cohesion, damping) and
    /// cohesive zone (unscaled, undamped) at R = EPS·rmin: energy continuous, the conservative
    /// force too (the j_a excess is tallied in w_ja).
    ContactZone,
    /// An interaction entered or left through the cutoff (R within 1 % of r_c of it): force
    /// and energy are continuous there (both 0 at r_c); its energy is still predicted.
    Cutoff,
    /// An interaction crossed R = 0, the kink of f_e = −k_n·R·[R < 0]: the force is
    /// continuous, its slope jumps by k_n, and the trapezoid rule of one step misses up to
    /// k_n·ΔR²/8 (ΔR the step's change of R), an O(dt²) error per crossing.
    ElasticOnset,
}

impl Rule {
    /// Every rule, in table order.
    pub const ALL: [Rule; 6] = [
        Rule::ThirdContact,
        Rule::AppliedPair,
        Rule::VertexVertexEdge,
        Rule::ContactZone,
        Rule::Cutoff,
        Rule::ElasticOnset,
    ];

    /// The README's name of the rule.
    pub fn name(self) -> &'static str {
        match self {
            Rule::ThirdContact => "third contact gets nothing",
            Rule::AppliedPair => "applied-pair switch (two contacts)",
            Rule::VertexVertexEdge => "vertex-vertex <-> vertex-edge",
            Rule::ContactZone => "contact <-> cohesive zone",
            Rule::Cutoff => "through the cutoff",
            Rule::ElasticOnset => "R = 0 crossing (kink of f_e)",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Status {
    /// Cohesive zone (R ≥ EPS·rmin), or a disk–disk interaction: force and energy always.
    Zone,
    /// Applied contact.
    Applied,
    /// Contact that gets nothing.
    Dropped,
}

impl Status {
    fn counted(self) -> bool {
        self != Status::Dropped
    }

    fn contact(self) -> bool {
        self != Status::Zone
    }
}

#[derive(Debug, Clone, Copy)]
struct Interaction {
    kind: ContactKind,
    status: Status,
    sep: f64,
    /// Change of `sep` since the last step (0 for a new interaction).
    dsep: f64,
}

/// An interaction's key: (lower body of the pair, higher body, vertex owner, vertex index),
/// so that a pair's interactions are contiguous once sorted.
type Key = (u32, u32, u32, u32);

/// Interactions of one evaluation, sorted by key.
type Interactions = Vec<(Key, Interaction)>;

fn find(list: &Interactions, key: &Key) -> Option<Interaction> {
    list.binary_search_by(|(k, _)| k.cmp(key))
        .ok()
        .map(|i| list[i].1)
}

/// Contacts (applied or not) of the pair (a, b) in `list`.
fn pair_contacts(list: &Interactions, pair: (u32, u32)) -> usize {
    let lo = list.partition_point(|(k, _)| (k.0, k.1) < pair);
    list[lo..]
        .iter()
        .take_while(|(k, _)| (k.0, k.1) == pair)
        .filter(|(_, i)| i.status.contact())
        .count()
}

/// The largest |change of separation| of the pair's interactions in `list`: the pair's
/// relative normal motion over the step.
fn pair_motion(list: &Interactions, pair: (u32, u32)) -> f64 {
    let lo = list.partition_point(|(k, _)| (k.0, k.1) < pair);
    list[lo..]
        .iter()
        .take_while(|(k, _)| (k.0, k.1) == pair)
        .map(|(_, i)| i.dsep.abs())
        .fold(0.0, f64::max)
}

/// The interactions of the last evaluation (from its contact records) into `out`, with the
/// change of separation since `prev`.
fn interactions(sim: &Simulation, rr: &[f64], prev: &Interactions, out: &mut Interactions) {
    out.clear();
    for c in &sim.pair_forces().contacts {
        let (a, b) = (c.body_a, c.body_b);
        let (lo, hi) = (a.min(b) as u32, a.max(b) as u32);
        let (key, status) = if c.kind == ContactKind::DiskDisk {
            ((lo, hi, lo, 0), Status::Zone)
        } else {
            let v = sim
                .field
                .world_vertices(a)
                .iter()
                .position(|&p| p == c.point_a)
                .expect("a record's point_a is a vertex of its owner");
            let status = if c.separation >= EPS * rr[a].min(rr[b]) {
                Status::Zone
            } else if c.applied {
                Status::Applied
            } else {
                Status::Dropped
            };
            ((lo, hi, a as u32, v as u32), status)
        };
        out.push((
            key,
            Interaction {
                kind: c.kind,
                status,
                sep: c.separation,
                dsep: 0.0,
            },
        ));
    }
    out.sort_unstable_by_key(|(k, _)| *k);
    for (k, i) in out.iter_mut() {
        if let Some(o) = find(prev, k) {
            i.dsep = i.sep - o.sep;
        }
    }
}

/// One change of the contact model in one step.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Event {
    /// Step at whose force evaluation it shows.
    pub step: usize,
    /// The rule.
    pub rule: Rule,
    /// The pair (lower index first).
    pub pair: (usize, usize),
    /// The jump of the pair energy it causes: the interaction's energy e(R) at the step's
    /// separation (extrapolated one step for an interaction that vanished), gained or lost;
    /// 0 for the continuous switches.
    pub energy_jump: f64,
    /// The bound of the step's error that the event brings: k_n·ΔR²/8 for an R = 0 crossing,
    /// the work of the force switched on or off within the step for an energy jump.
    pub error_bound: f64,
}

/// Per-rule statistics of the pile audit.
#[derive(Debug, Clone, Serialize)]
pub struct RuleStats {
    /// The rule.
    pub rule: Rule,
    /// Its name.
    pub name: &'static str,
    /// Events of this rule.
    pub events: usize,
    /// Events whose predicted energy jump is not zero.
    pub energy_events: usize,
    /// Steps whose |ΔE| exceeds the smooth wander (the largest |ΔE| of a step without
    /// events), traced to this rule: the rule of the step's event with the largest predicted
    /// jump (or error bound).
    pub jumps: usize,
    /// Those of them with ΔE > 0.
    pub jumps_up: usize,
    /// Largest |ΔE| of those steps.
    pub max_jump: f64,
    /// Mean |ΔE| of those steps.
    pub mean_jump: f64,
    /// Sum of ΔE of those steps (their net contribution to the drift).
    pub net_jump: f64,
    /// Sum of ΔE over every step with an event of this rule as lead.
    pub net_all: f64,
}

/// Parameters of the pile audit.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PileConfig {
    /// Grains (mixed shapes: disks, triangles, squares, pentagons, hexagons, rods).
    pub grains: usize,
    /// Steps of the damped settling phase (not audited).
    pub settle_steps: usize,
    /// Audited steps.
    pub steps: usize,
    /// Time step.
    pub dt: f64,
    /// Gravity (downward acceleration).
    pub g: f64,
    /// Normal stiffness.
    pub k_n: f64,
    /// Cohesive stiffness.
    pub k_na: f64,
    /// Normal damping of the audited phase.
    pub c_n: f64,
    /// Tangential damping of the audited phase.
    pub c_t: f64,
    /// Friction coefficient of the audited phase (Coulomb, no history).
    pub mu: f64,
    /// Contact-length scale of j_a.
    pub delta_ua: f64,
    /// Cutoff r_c.
    pub cutoff: f64,
    /// Random velocity kick (each component in ±kick, ω in ±2·kick) given to every grain of
    /// the settled pile at the start of the audited phase.
    pub kick: f64,
}

impl PileConfig {
    /// The audited pile: 200 grains of size about 1 (unit mass) settled in a 27-wide box under
    /// g = 1 (k_n 1e4, k_na 20, r_c 0.1, delta_ua 0.2 so j_a reaches 2.5; settling with c_n 30,
    /// c_t 10, μ 0.5 for 40,000 steps), then kicked (velocities ±0.5) and audited without
    /// damping or friction for 50,000 steps of dt 1e-4.
    pub fn default_pile() -> Self {
        Self {
            grains: 200,
            settle_steps: 40_000,
            steps: 50_000,
            dt: 1e-4,
            g: 1.0,
            k_n: 1e4,
            k_na: 20.0,
            c_n: 0.0,
            c_t: 0.0,
            mu: 0.0,
            delta_ua: 0.2,
            cutoff: 0.1,
            kick: 0.5,
        }
    }
}

/// A step whose ΔE exceeds the smooth wander.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Jump {
    /// The step.
    pub step: usize,
    /// Its ΔE.
    pub de: f64,
    /// The sum of its events' predicted energy jumps.
    pub predicted: f64,
    /// The rule it is traced to (its event with the largest predicted jump).
    pub rule: Rule,
    /// That event's pair.
    pub pair: (usize, usize),
}

/// Result of the pile audit.
#[derive(Debug, Clone, Serialize)]
pub struct PileAudit {
    /// Parameters.
    pub config: PileConfig,
    /// KE at the end of the settling phase (before the kick).
    pub settled_ke: f64,
    /// E(end) − E(start) of E = KE + PE + gravity PE − w_ja − w_diss over the audited phase.
    pub drift: f64,
    /// The energy scale: the largest KE reached.
    pub scale: f64,
    /// |drift| / scale.
    pub relative_drift: f64,
    /// Sum of ΔE over the steps without any event (the smooth part of the drift).
    pub smooth_drift: f64,
    /// Largest |ΔE| of a step without any event: the smooth per-step wander.
    pub smooth_step: f64,
    /// Sum of the predicted energy jumps over the run.
    pub predicted_total: f64,
    /// Largest |ΔE − the predicted jumps| of a step with events, less its error bounds.
    pub max_residual: f64,
    /// Largest (|ΔE − predicted| − error bounds − smooth_step)/|ΔE| over the jumps: how much
    /// of any jump its rules' predicted energy leaves unexplained.
    pub worst_unexplained: f64,
    /// Jumps whose rules' predicted energy leaves more than 20 % unexplained, of `jumps`.
    pub poorly_explained: usize,
    /// Steps that move E by more than the smooth wander.
    pub jumps: usize,
    /// That jump: (step, ΔE, predicted, error bound).
    pub worst_step: (usize, f64, f64, f64),
    /// Steps with at least one event.
    pub event_steps: usize,
    /// Audited steps.
    pub steps: usize,
    /// Largest numbers of applied contacts and of all contacts of one pair seen.
    pub max_contacts: (usize, usize),
    /// Work of the j_a excess at the end.
    pub w_ja: f64,
    /// Damping and friction work at the end.
    pub w_diss: f64,
    /// Per rule.
    pub rules: Vec<RuleStats>,
    /// The 20 largest jumps.
    pub largest: Vec<Jump>,
    /// Sampled (time, KE, PE, gravity PE, w_ja, w_diss, E − E(0), sum of the predicted jumps
    /// so far).
    pub series: Vec<[f64; 8]>,
}

/// The grain shapes of the pile, by index.
fn pile_shape(k: usize) -> RoundedPolygon {
    match k % 6 {
        0 => RoundedPolygon::disk(0.45),
        1 => RoundedPolygon::regular(3, 0.55, 0.08),
        2 => RoundedPolygon::rectangle(0.75, 0.75, 0.08),
        3 => RoundedPolygon::regular(5, 0.48, 0.08),
        4 => RoundedPolygon::regular(6, 0.45, 0.08),
        _ => RoundedPolygon::rod(0.8, 0.15),
    }
    .expect("pile shape")
}

/// The events of one step: every interaction whose kind or status changed, that appeared or
/// vanished inside the cutoff, or that crossed R = 0, classified by rule with its predicted
/// energy jump.
fn step_events(
    step: usize,
    prev: &Interactions,
    now: &Interactions,
    cfg: &PileConfig,
    out: &mut Vec<Event>,
) {
    let law = |sep: f64| normal_force(sep, cfg.k_n, cfg.k_na, cfg.cutoff);
    let energy = |sep: f64| law(sep).2;
    // An interaction whose force appears or vanishes within a step: the trapezoid rule of the
    // step misses up to ½·|f|·|ΔR| of work, |f| the conservative force f_e + f_c, and the
    // predicted jump of an interaction that vanished one step after appearing (its ΔR unknown,
    // so not extrapolated) is off by up to |f|·|ΔR|; ΔR is taken as the pair's largest change
    // of separation.
    let force_bound = |k: &Key, sep: f64, known: bool| {
        let (fe, fc, _) = law(sep);
        let p = (k.0, k.1);
        let dr = pair_motion(prev, p).max(pair_motion(now, p));
        (if known { 0.5 } else { 1.5 }) * (fe + fc).abs() * dr
    };
    // A change of applied status belongs to the third-contact rule if the pair has (or had)
    // three or more contacts, else to the choice of the applied pair.
    let dropped_rule = |k: &Key| {
        let p = (k.0, k.1);
        if pair_contacts(prev, p).max(pair_contacts(now, p)) >= 3 {
            Rule::ThirdContact
        } else {
            Rule::AppliedPair
        }
    };
    let near_cutoff = 0.01 * cfg.cutoff;
    let appear_rule = |k: &Key, i: &Interaction, sep: f64| {
        if i.status == Status::Dropped {
            dropped_rule(k)
        } else if sep > cfg.cutoff - near_cutoff {
            Rule::Cutoff
        } else {
            Rule::VertexVertexEdge
        }
    };
    let mut push = |rule: Rule, k: &Key, energy_jump: f64, error_bound: f64| {
        out.push(Event {
            step,
            rule,
            pair: (k.0 as usize, k.1 as usize),
            energy_jump,
            error_bound,
        });
    };
    let counted = |i: &Interaction| if i.status.counted() { 1.0 } else { 0.0 };
    // Merge the two sorted lists.
    let (mut p, mut q) = (0, 0);
    while p < prev.len() || q < now.len() {
        let order = match (prev.get(p), now.get(q)) {
            (Some(a), Some(b)) => a.0.cmp(&b.0),
            (Some(_), None) => std::cmp::Ordering::Less,
            _ => std::cmp::Ordering::Greater,
        };
        match order {
            std::cmp::Ordering::Equal => {
                let (k, o, n) = (&now[q].0, &prev[p].1, &now[q].1);
                let rule = if o.kind != n.kind {
                    Some(Rule::VertexVertexEdge)
                } else {
                    match (o.status, n.status) {
                        (Status::Zone, Status::Applied) | (Status::Applied, Status::Zone) => {
                            Some(Rule::ContactZone)
                        }
                        (a, b) if a != b => Some(dropped_rule(k)),
                        _ => None,
                    }
                };
                if let Some(rule) = rule {
                    let jump = (counted(n) - counted(o)) * energy(n.sep);
                    let bound = if jump != 0.0 {
                        force_bound(k, n.sep, true)
                    } else {
                        0.0
                    };
                    push(rule, k, jump, bound);
                }
                if (o.sep < 0.0) != (n.sep < 0.0) {
                    push(
                        Rule::ElasticOnset,
                        k,
                        0.0,
                        0.125 * cfg.k_n * n.dsep * n.dsep,
                    );
                }
                p += 1;
                q += 1;
            }
            std::cmp::Ordering::Greater => {
                // Appeared.
                let (k, n) = (&now[q].0, &now[q].1);
                let bound = if n.status.counted() {
                    force_bound(k, n.sep, true)
                } else {
                    0.0
                };
                push(
                    appear_rule(k, n, n.sep),
                    k,
                    counted(n) * energy(n.sep),
                    bound,
                );
                q += 1;
            }
            std::cmp::Ordering::Less => {
                // Vanished: its separation now, extrapolated by one step.
                let (k, o) = (&prev[p].0, &prev[p].1);
                let sep = o.sep + o.dsep;
                let bound = if o.status.counted() {
                    force_bound(k, sep, o.dsep != 0.0)
                } else {
                    0.0
                };
                push(appear_rule(k, o, sep), k, -counted(o) * energy(sep), bound);
                p += 1;
            }
        }
    }
}

/// The pile audit: grains on a loose lattice with random angles and small random velocities
/// fall into a box (floor and two walls, fixed rounded rectangles), pile up, bounce, stick and
/// come apart. Every step records the interactions and compares them with the last step's:
/// each change is an [`Event`] of a [`Rule`] with its predicted energy jump, and each step's
/// ΔE of the conserved energy is compared with the sum of its predicted jumps.
pub fn pile_audit(cfg: PileConfig) -> PileAudit {
    let width = 27.0;
    let mut bodies = vec![
        unit_body(RoundedPolygon::rectangle(width + 2.0, 1.0, 0.1)).fixed(true),
        unit_body(RoundedPolygon::rectangle(1.0, 40.0, 0.1)).fixed(true),
        unit_body(RoundedPolygon::rectangle(1.0, 40.0, 0.1)).fixed(true),
    ];
    let mut states = vec![
        BodyState::at(Vector2::new(0.0, -0.6), 0.0),
        // The walls stand 0.15 above the floor (more than the cutoff, less than a grain).
        BodyState::at(Vector2::new(-0.5 * width - 0.6, 20.25), 0.0),
        BodyState::at(Vector2::new(0.5 * width + 0.6, 20.25), 0.0),
    ];
    let mut seed: u64 = 0x9e3779b97f4a7c15;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let (columns, spacing) = (20, 1.3);
    for k in 0..cfg.grains {
        bodies.push(Body::new(pile_shape(k), 1.0).expect("grain"));
        let (c, r) = (k % columns, k / columns);
        states.push(BodyState {
            center: Vector2::new(
                (c as f64 - 0.5 * (columns - 1) as f64) * spacing + 0.1 * (rnd() - 0.5),
                0.8 + r as f64 * spacing,
            ),
            theta: PI * (2.0 * rnd() - 1.0),
            velocity: Vector2::new(rnd() - 0.5, rnd() - 0.5),
            omega: 2.0 * (rnd() - 0.5),
        });
    }
    let coeff = PairCoeff {
        k_n: cfg.k_n,
        k_na: cfg.k_na,
    };
    let gravity = Vector2::new(0.0, -cfg.g);
    let settle_style = PairStyle {
        c_n: 30.0,
        c_t: 10.0,
        mu: 0.5,
        delta_ua: cfg.delta_ua,
        cutoff: cfg.cutoff,
    };
    let mut settle = simulation(
        bodies.clone(),
        &states,
        settle_style,
        coeff,
        false,
        cfg.dt,
        gravity,
    );
    settle.steps(cfg.settle_steps as u64);
    let settled_ke = settle.kinetic_energy();
    let mut states = settle.states();
    for (s, b) in states.iter_mut().zip(&bodies) {
        if !b.fixed {
            s.velocity += Vector2::new(rnd() - 0.5, rnd() - 0.5) * (2.0 * cfg.kick);
            s.omega += (rnd() - 0.5) * 4.0 * cfg.kick;
        }
    }
    let sim = simulation(
        bodies,
        &states,
        PairStyle {
            c_n: cfg.c_n,
            c_t: cfg.c_t,
            mu: cfg.mu,
            delta_ua: cfg.delta_ua,
            cutoff: cfg.cutoff,
        },
        coeff,
        false,
        cfg.dt,
        gravity,
    );
    traced_audit(sim, cfg, settled_ke)
}

/// Runs `sim` for `cfg.steps` steps (its law's k_n, k_na and cutoff given in `cfg`, one type
/// of body), recording the interactions every step and tracing every jump of the conserved
/// energy to the events of the contact model (see [`pile_audit`]). `settled_ke` is only
/// reported.
pub fn traced_audit(mut sim: Simulation, cfg: PileConfig, settled_ke: f64) -> PileAudit {
    let rr: Vec<f64> = sim.bodies.iter().map(|b| b.shape.rounded_radius).collect();
    sim.field.record_contacts = true;
    // The records start with the first step's evaluation (the initial one had none).
    sim.step();
    let mut prev = Interactions::new();
    let mut now = Interactions::new();
    interactions(&sim, &rr, &Interactions::new(), &mut prev);
    let e0 = sim.conserved_energy();
    let mut e_prev = e0;
    let mut scale: f64 = 0.0;
    let mut events: Vec<Event> = Vec::new();
    // (step, ΔE, first event) of the steps with events.
    let mut event_steps: Vec<(usize, f64, usize)> = Vec::new();
    let mut series = Vec::new();
    let (mut smooth_drift, mut smooth_step) = (0.0, 0.0f64);
    let mut max_contacts = (0usize, 0usize);
    let mut jumps_so_far = 0.0;
    for step in 1..=cfg.steps {
        sim.step();
        interactions(&sim, &rr, &prev, &mut now);
        let e = sim.conserved_energy();
        let de = e - e_prev;
        e_prev = e;
        scale = scale.max(sim.kinetic_energy());
        let first = events.len();
        step_events(step, &prev, &now, &cfg, &mut events);
        jumps_so_far += events[first..].iter().map(|e| e.energy_jump).sum::<f64>();
        if events.len() > first {
            event_steps.push((step, de, first));
        } else {
            smooth_drift += de;
            smooth_step = smooth_step.max(de.abs());
        }
        // Contacts per pair (a pair's interactions are contiguous).
        let mut k = 0;
        while k < now.len() {
            let pair = (now[k].0 .0, now[k].0 .1);
            let (mut applied, mut all) = (0, 0);
            while k < now.len() && (now[k].0 .0, now[k].0 .1) == pair {
                all += now[k].1.status.contact() as usize;
                applied += (now[k].1.status == Status::Applied) as usize;
                k += 1;
            }
            max_contacts.0 = max_contacts.0.max(applied);
            max_contacts.1 = max_contacts.1.max(all);
        }
        std::mem::swap(&mut prev, &mut now);
        if step % (cfg.steps / 500).max(1) == 0 {
            series.push([
                sim.time(),
                sim.kinetic_energy(),
                sim.pair_energy(),
                sim.gravity_energy(),
                sim.work_ja(),
                sim.work_diss(),
                e - e0,
                jumps_so_far,
            ]);
        }
    }
    let mut rules: Vec<RuleStats> = Rule::ALL
        .iter()
        .map(|&rule| {
            let of_rule = || events.iter().filter(move |e| e.rule == rule);
            RuleStats {
                rule,
                name: rule.name(),
                events: of_rule().count(),
                energy_events: of_rule().filter(|e| e.energy_jump != 0.0).count(),
                jumps: 0,
                jumps_up: 0,
                max_jump: 0.0,
                mean_jump: 0.0,
                net_jump: 0.0,
                net_all: 0.0,
            }
        })
        .collect();
    let mut largest = Vec::new();
    let mut max_residual: f64 = 0.0;
    let mut worst_unexplained: f64 = 0.0;
    let (mut poorly_explained, mut jumps) = (0, 0);
    let mut worst_step = (0, 0.0, 0.0, 0.0);
    let mut predicted_total = 0.0;
    for (k, &(step, de, first)) in event_steps.iter().enumerate() {
        let end = event_steps.get(k + 1).map_or(events.len(), |s| s.2);
        let here = &events[first..end];
        let predicted: f64 = here.iter().map(|e| e.energy_jump).sum();
        let bound: f64 = here.iter().map(|e| e.error_bound).sum();
        predicted_total += predicted;
        max_residual = max_residual.max((de - predicted).abs() - bound);
        // The lead: the event with the largest predicted jump, else the largest error bound,
        // else the first.
        let lead = here
            .iter()
            .max_by(|a, b| {
                (a.energy_jump.abs(), a.error_bound)
                    .partial_cmp(&(b.energy_jump.abs(), b.error_bound))
                    .unwrap()
            })
            .expect("an event step has events");
        let r = rules.iter_mut().find(|r| r.rule == lead.rule).unwrap();
        r.net_all += de;
        if de.abs() > smooth_step {
            let unexplained = ((de - predicted).abs() - bound - smooth_step) / de.abs();
            jumps += 1;
            poorly_explained += (unexplained > 0.2) as usize;
            if unexplained > worst_unexplained {
                worst_unexplained = unexplained;
                worst_step = (step, de, predicted, bound);
            }
            r.jumps += 1;
            r.jumps_up += (de > 0.0) as usize;
            r.max_jump = r.max_jump.max(de.abs());
            r.mean_jump += de.abs();
            r.net_jump += de;
            largest.push(Jump {
                step,
                de,
                predicted,
                rule: lead.rule,
                pair: lead.pair,
            });
        }
    }
    for r in &mut rules {
        if r.jumps > 0 {
            r.mean_jump /= r.jumps as f64;
        }
    }
    largest.sort_by(|a, b| b.de.abs().total_cmp(&a.de.abs()));
    largest.truncate(20);
    let drift = sim.conserved_energy() - e0;
    PileAudit {
        config: cfg,
        settled_ke,
        drift,
        scale,
        relative_drift: drift.abs() / scale,
        smooth_drift,
        smooth_step,
        predicted_total,
        max_residual,
        worst_unexplained,
        poorly_explained,
        jumps,
        worst_step,
        event_steps: event_steps.len(),
        steps: cfg.steps,
        max_contacts,
        w_ja: sim.work_ja(),
        w_diss: sim.work_diss(),
        rules,
        largest,
        series,
    }
}

/// The pile audit as text: totals, then one row per rule (events, jumps above the smooth
/// wander, largest and mean |ΔE|, net ΣΔE).
pub fn pile_report(p: &PileAudit) -> String {
    let mut s = format!(
        "pile audit: {} grains, {} steps of dt {:e}: drift {:+.4e} (relative to the largest KE \
         {:.3e}: {:.3e}); sum of predicted jumps {:+.4e}, drift − predicted {:+.3e}; smooth part \
         {:+.3e} ({:.2e} relative), largest smooth step {:.3e}; {} steps with events; largest \
         residual {:.3e}, worst unexplained fraction of a jump {:.3e}; contacts per pair up to \
         {} applied of {}; w_ja {:+.3e}, w_diss {:+.3e}\n",
        p.config.grains,
        p.steps,
        p.config.dt,
        p.drift,
        p.scale,
        p.relative_drift,
        p.predicted_total,
        p.drift - p.predicted_total,
        p.smooth_drift,
        p.smooth_drift.abs() / p.scale,
        p.smooth_step,
        p.event_steps,
        p.max_residual,
        p.worst_unexplained,
        p.max_contacts.0,
        p.max_contacts.1,
        p.w_ja,
        p.w_diss,
    );
    s += &format!(
        "{:<36} {:>7} {:>7} {:>7} {:>11} {:>11} {:>11}\n",
        "rule", "events", "jumps", "up", "max |dE|", "mean |dE|", "net dE"
    );
    for r in &p.rules {
        s += &format!(
            "{:<36} {:>7} {:>7} {:>7} {:>11.3e} {:>11.3e} {:>+11.3e}\n",
            r.name, r.events, r.jumps, r.jumps_up, r.max_jump, r.mean_jump, r.net_jump
        );
    }
    s += "largest jumps:\n";
    for j in p.largest.iter().take(5) {
        s += &format!(
            "  step {:>6}: dE {:+.4e}, predicted {:+.4e}, {} of pair {:?}\n",
            j.step,
            j.de,
            j.predicted,
            j.rule.name(),
            j.pair
        );
    }
    s
}
