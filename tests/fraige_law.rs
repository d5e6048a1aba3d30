//! The corrected Fraige law: exact balance laws on random scenes and closed-form two-body
//! cases (restitution, contact time, cohesive rest overlap, incline, rolling, energy audit).

mod common;

use common::Rng;
use nalgebra::Vector2;
use rapier_dem::kernel::{
    Body, BodyState, CoeffTable, ForceField, FrictionHistory, Model, PairCoeff, PairStyle, Pose,
    RotationRule, RoundedPolygon, Simulation, Twist,
};

fn shape(rng: &mut Rng, kind: usize) -> RoundedPolygon {
    let rr = rng.range(0.05, 0.3);
    match kind % 5 {
        0 => RoundedPolygon::disk(rng.range(0.2, 0.6)).unwrap(),
        1 => RoundedPolygon::rod(rng.range(0.4, 1.2), rr).unwrap(),
        2 => RoundedPolygon::regular(3 + rng.below(4), rng.range(0.3, 0.6), rr).unwrap(),
        3 => RoundedPolygon::rectangle(rng.range(0.4, 1.0), rng.range(0.4, 1.0), rr).unwrap(),
        _ => {
            let n = 3 + rng.below(5);
            let mut a: Vec<f64> = (0..n).map(|k| (k as f64 + rng.range(0.1, 0.9)) * std::f64::consts::TAU / n as f64).collect();
            a.sort_by(|x, y| x.partial_cmp(y).unwrap());
            RoundedPolygon::new(a.iter().map(|t| Vector2::new(0.5 * t.cos(), 0.4 * t.sin())).collect(), rr).unwrap()
        }
    }
}

fn style(c_n: f64, c_t: f64, mu: f64, cutoff: f64) -> PairStyle {
    PairStyle { c_n, c_t, mu, delta_ua: 0.5, cutoff }
}

fn field(bodies: &[Body], states: &[BodyState], st: PairStyle, k_n: f64, k_na: f64) -> ForceField {
    let thetas: Vec<f64> = states.iter().map(|s| s.theta).collect();
    ForceField::new(Model::Fraige, st, CoeffTable::new(1, PairCoeff { k_n, k_na }), bodies, &thetas, 0.1)
}

#[test]
fn newton_third_law_and_angular_momentum_balance_exactly() {
    // Every shape kind against every other, dense and deep, with damping and friction.
    let mut rng = Rng(2024);
    for round in 0..30 {
        let n = 40;
        let mut bodies = vec![];
        let mut states = vec![];
        for k in 0..n {
            bodies.push(Body::new(shape(&mut rng, k + round), rng.range(0.5, 2.0)).unwrap());
            states.push(BodyState {
                center: Vector2::new((k % 7) as f64 * 0.9 + rng.range(-0.2, 0.2), (k / 7) as f64 * 0.9 + rng.range(-0.2, 0.2)),
                theta: rng.range(-3.0, 3.0),
                velocity: Vector2::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)),
                omega: rng.range(-2.0, 2.0),
            });
        }
        let mut ff = field(&bodies, &states, style(0.5, 0.5, 0.4, 0.1), 100.0, 5.0);
        let poses: Vec<Pose> = states.iter().map(|s| Pose::at(s.center)).collect();
        let twists: Vec<Twist> = states.iter().map(|s| Twist { velocity: s.velocity, omega: s.omega }).collect();
        let f = ff.compute(&poses, &twists);
        let mut p = Vector2::zeros();
        let mut l = 0.0;
        let mut scale: f64 = 0.0;
        for k in 0..n {
            p += f.force[k];
            l += states[k].center.x * f.force[k].y - states[k].center.y * f.force[k].x + f.torque[k];
            scale = scale.max(f.force[k].norm()).max(f.torque[k].abs());
        }
        assert!(scale > 1.0, "round {round}: the packing must interact");
        assert!(p.norm() <= 1e-12 * scale * n as f64, "round {round}: net force {p:?} (scale {scale})");
        assert!(l.abs() <= 1e-12 * scale * n as f64 * 10.0, "round {round}: net angular momentum rate {l}");
        assert!(f.force.iter().all(|v| v.x.is_finite() && v.y.is_finite()));
    }
}

#[test]
fn finite_forces_for_any_overlap() {
    // Concentric and fully embedded bodies of every kind.
    let mut rng = Rng(5);
    let bodies: Vec<Body> = (0..5).map(|k| Body::new(shape(&mut rng, k), 1.0).unwrap()).collect();
    let states = vec![BodyState::default(); 5];
    let mut ff = field(&bodies, &states, style(1.0, 1.0, 0.5, 0.1), 100.0, 1.0);
    let f = ff.compute(&vec![Pose::at(Vector2::zeros()); 5], &[Twist::default(); 5]);
    assert!(f.energy.is_finite());
    assert!(f.force.iter().all(|v| v.x.is_finite() && v.y.is_finite()));
    assert!(f.torque.iter().all(|t| t.is_finite()));
}

fn disk_pair(r: f64, gap: f64, v: f64) -> (Vec<Body>, Vec<BodyState>) {
    let d = || Body::new(RoundedPolygon::disk(r).unwrap(), 1.0).unwrap();
    (
        vec![d(), d()],
        vec![
            BodyState { center: Vector2::new(-r - 0.5 * gap, 0.0), velocity: Vector2::new(0.5 * v, 0.0), ..Default::default() },
            BodyState { center: Vector2::new(r + 0.5 * gap, 0.0), velocity: Vector2::new(-0.5 * v, 0.0), ..Default::default() },
        ],
    )
}

/// Runs a head-on impact and returns (restitution, contact time).
fn impact(bodies: Vec<Body>, states: Vec<BodyState>, st: PairStyle, k_n: f64, dt: f64) -> (f64, f64) {
    let ff = field(&bodies, &states, st, k_n, 0.0);
    let mut sim = Simulation::new(bodies, &states, ff, dt, Vector2::zeros(), RotationRule::Richardson);
    let v0 = sim.state(1).velocity.x - sim.state(0).velocity.x;
    let (mut t_on, mut t_off) = (None, None);
    for _ in 0..200_000 {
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
    (-v1 / v0, t_off.expect("separated") - t_on.unwrap())
}

#[test]
fn disk_disk_restitution_and_contact_time_match_the_damped_oscillator() {
    let (k_n, m_eff) = (1e4, 0.5);
    for c_n in [2.0, 10.0, 30.0] {
        let (b, s) = disk_pair(0.5, 0.01, 1.0);
        let (e, tc) = impact(b, s, style(c_n, 0.0, 0.0, 0.0), k_n, 1e-5);
        let eta = c_n / (2.0 * (k_n * m_eff).sqrt());
        let e_th = (-std::f64::consts::PI * eta / (1.0 - eta * eta).sqrt()).exp();
        let tc_th = std::f64::consts::PI / ((k_n / m_eff).sqrt() * (1.0 - eta * eta).sqrt());
        eprintln!("c_n {c_n}: e {e:.5} (closed form {e_th:.5}), t_c {tc:.6} ({tc_th:.6})");
        assert!((e - e_th).abs() <= 0.01 * e_th, "restitution {e} vs {e_th}");
        assert!((tc - tc_th).abs() <= 0.01 * tc_th, "contact time {tc} vs {tc_th}");
    }
}

#[test]
fn face_on_square_impact_uses_two_contacts() {
    // Two contacts carry the force: stiffness 2·k_n and damping 2·c_n.
    let (k_n, c_n, m_eff) = (1e4, 10.0, 0.5);
    let sq = || Body::new(RoundedPolygon::rectangle(1.0, 1.0, 0.05).unwrap(), 1.0).unwrap();
    let states = vec![
        BodyState { center: Vector2::new(-0.555, 0.0), velocity: Vector2::new(0.5, 0.0), ..Default::default() },
        BodyState { center: Vector2::new(0.555, 0.0), velocity: Vector2::new(-0.5, 0.0), ..Default::default() },
    ];
    let (e, tc) = impact(vec![sq(), sq()], states, style(c_n, 0.0, 0.0, 0.0), k_n, 1e-5);
    let eta = 2.0 * c_n / (2.0 * (2.0 * k_n * m_eff).sqrt());
    let e_th = (-std::f64::consts::PI * eta / (1.0 - eta * eta).sqrt()).exp();
    let tc_th = std::f64::consts::PI / ((2.0 * k_n / m_eff).sqrt() * (1.0 - eta * eta).sqrt());
    eprintln!("squares: e {e:.5} ({e_th:.5}), t_c {tc:.6} ({tc_th:.6})");
    assert!((e - e_th).abs() <= 0.01 * e_th);
    assert!((tc - tc_th).abs() <= 0.01 * tc_th);
}

#[test]
fn cohesive_pair_rests_at_the_predicted_overlap_and_stays_bound() {
    let (k_n, k_na, rc) = (1000.0, 50.0, 0.1);
    let (b, s) = disk_pair(0.5, 0.05, 0.2);
    let ff = field(&b, &s, style(5.0, 0.0, 0.0, rc), k_n, k_na);
    let mut sim = Simulation::new(b, &s, ff, 1e-4, Vector2::zeros(), RotationRule::Richardson);
    for _ in 0..100_000 {
        sim.step();
    }
    let gap = (sim.state(1).center - sim.state(0).center).norm() - 1.0;
    let expected = -k_na * rc / (k_n - k_na);
    eprintln!("rest overlap {gap:.6e}, closed form {expected:.6e}");
    assert!((gap - expected).abs() <= 0.01 * expected.abs());
}

#[test]
fn cohesive_capture_below_escape_speed_and_escape_above() {
    // No damping: the pair escapes iff KE of relative motion exceeds the well depth between
    // the start (R = r_c/2) and the cutoff. Energy: ½k_na(r_c−R)², so depth = ½k_na(r_c/2)².
    let (k_n, k_na, rc) = (1000.0, 50.0, 0.1);
    let depth: f64 = 0.5 * k_na * (0.5 * rc) * (0.5 * rc);
    let m_eff: f64 = 0.5;
    let v_escape = (2.0 * depth / m_eff).sqrt();
    for (factor, bound) in [(0.9, true), (1.1, false)] {
        let (b, mut s) = disk_pair(0.5, 0.5 * rc, 0.0);
        let v = factor * v_escape;
        s[0].velocity.x = 0.5 * v;
        s[1].velocity.x = -0.5 * v;
        let ff = field(&b, &s, style(0.0, 0.0, 0.0, rc), k_n, k_na);
        let mut sim = Simulation::new(b, &s, ff, 1e-5, Vector2::zeros(), RotationRule::Richardson);
        for _ in 0..100_000 {
            sim.step();
        }
        let gap = (sim.state(1).center - sim.state(0).center).norm() - 1.0;
        assert_eq!(gap <= rc, bound, "factor {factor}: gap {gap}");
    }
}

fn incline_scene(theta: f64, block: RoundedPolygon, mu: f64, c_t: f64) -> (Vec<Body>, Vec<BodyState>, PairStyle) {
    let ramp = Body::new(RoundedPolygon::rectangle(40.0, 1.0, 0.05).unwrap(), 1.0).unwrap().fixed(true);
    let r_b = block.bounding_radius();
    let half = if block.is_disk() { block.rounded_radius } else { 0.5 + block.rounded_radius };
    let b = Body::new(block, 1.0).unwrap();
    let n = Vector2::new(-theta.sin(), theta.cos());
    // block resting on the ramp's top face at about its equilibrium overlap
    let overlap = 9.81 * theta.cos() / 1e5 / if half > 0.5 { 2.0 } else { 1.0 };
    let center = n * (0.5 + 0.05 + half - overlap);
    let _ = r_b;
    (
        vec![ramp, b],
        vec![BodyState { theta, ..Default::default() }, BodyState { center, theta, ..Default::default() }],
        style(20.0, c_t, mu, 0.0),
    )
}

fn slide(theta: f64, mu: f64, history: bool, block: RoundedPolygon, steps: usize) -> (f64, f64, f64) {
    let g = 9.81;
    let (bodies, states, st) = incline_scene(theta, block, mu, 50.0);
    let mut ff = field(&bodies, &states, st, 1e5, 0.0);
    if history {
        ff.history = Some(FrictionHistory::default());
    }
    let mut sim = Simulation::new(bodies, &states, ff, 2e-5, Vector2::new(0.0, -g), RotationRule::Richardson);
    let dir = Vector2::new(theta.cos(), theta.sin());
    let settle = steps / 4;
    for _ in 0..settle {
        sim.step();
    }
    let (s0, v0, t0) = (sim.state(1).center.dot(&dir), sim.state(1).velocity.dot(&dir), sim.time());
    for _ in settle..steps {
        sim.step();
    }
    let (s1, v1, t1) = (sim.state(1).center.dot(&dir), sim.state(1).velocity.dot(&dir), sim.time());
    eprintln!("  s {s0:.6} -> {s1:.6}, v {v0:.6} -> {v1:.6}, omega {:.3e}", sim.state(1).omega);
    ((v1 - v0) / (t1 - t0), v1, sim.state(1).omega)
}

#[test]
fn block_on_incline_holds_below_friction_angle_with_history() {
    let mu: f64 = 0.5;
    let square = || RoundedPolygon::rectangle(1.0, 1.0, 0.05).unwrap();
    // below: holds (no creep)
    let theta = (0.8 * mu).atan();
    let (a, v, _) = slide(theta, mu, true, square(), 40_000);
    eprintln!("history, tan θ = 0.8 mu: a = {a:.3e}, v = {v:.3e}");
    assert!(v.abs() < 1e-3 && a.abs() < 1e-2, "block creeps: v {v}, a {a}");
    // above: slides with a = g (sin θ − mu cos θ)
    let theta = (1.6 * mu).atan();
    let (a, _, _) = slide(theta, mu, true, square(), 40_000);
    let a_th = 9.81 * (theta.sin() - mu * theta.cos());
    eprintln!("history, tan θ = 1.6 mu: a = {a:.5} closed form {a_th:.5}");
    assert!((a + a_th).abs() <= 0.01 * a_th, "a {a} vs -{a_th}");
}

#[test]
fn block_without_history_creeps_at_the_viscous_speed() {
    // Without history friction is −min(mu|f_e|, c_t|v_t|): at rest nothing holds, and the
    // block creeps at v = m g sin θ / c_t (the viscous limit), which is reported here.
    let mu: f64 = 0.5;
    let theta = (0.8 * mu).atan();
    let (_, v, _) = slide(theta, mu, false, RoundedPolygon::rectangle(1.0, 1.0, 0.05).unwrap(), 40_000);
    let v_creep = 9.81 * theta.sin() / 50.0;
    eprintln!("no history: creep speed {v:.5}, viscous prediction {v_creep:.5}");
    assert!((v.abs() - v_creep).abs() <= 0.02 * v_creep, "{v} vs {v_creep}");
}

#[test]
fn disk_rolls_down_an_incline_without_slip() {
    let theta: f64 = 0.3;
    let (a, _, _) = slide(theta, 0.8, true, RoundedPolygon::disk(0.5).unwrap(), 40_000);
    let a_th = 2.0 / 3.0 * 9.81 * theta.sin();
    eprintln!("rolling disk: a = {a:.5}, closed form {a_th:.5}");
    assert!((a.abs() - a_th).abs() <= 0.01 * a_th, "{a} vs {a_th}");
}

/// Runs without damping and returns (secular drift, oscillation amplitude) of
/// KE + PE − w_ja − w_diss, both relative to the largest |energy term|.
fn energy_audit(bodies: Vec<Body>, states: Vec<BodyState>, st: PairStyle, k_n: f64, k_na: f64, dt: f64, steps: usize) -> (f64, f64, f64) {
    let ff = field(&bodies, &states, st, k_n, k_na);
    let mut sim = Simulation::new(bodies, &states, ff, dt, Vector2::zeros(), RotationRule::Richardson);
    let mut series = Vec::with_capacity(steps);
    let mut scale: f64 = 0.0;
    for _ in 0..steps {
        sim.step();
        series.push(sim.conserved_energy());
        scale = scale.max(sim.kinetic_energy().abs()).max(sim.pair_energy().abs());
    }
    let tenth = steps / 10;
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    let drift = (mean(&series[steps - tenth..]) - mean(&series[..tenth])).abs() / scale;
    let last = &series[steps - tenth..];
    let amp = (last.iter().cloned().fold(f64::MIN, f64::max) - last.iter().cloned().fold(f64::MAX, f64::min)) / scale;
    (drift, amp, sim.work_ja())
}

fn bound_squares() -> (Vec<Body>, Vec<BodyState>) {
    let sq = || Body::new(RoundedPolygon::rectangle(1.0, 1.0, 0.05).unwrap(), 1.0).unwrap();
    (
        vec![sq(), sq()],
        vec![
            BodyState { center: Vector2::new(-0.56, 0.0), velocity: Vector2::new(0.05, 0.0), ..Default::default() },
            BodyState { center: Vector2::new(0.56, 0.0), velocity: Vector2::new(-0.05, 0.0), ..Default::default() },
        ],
    )
}

#[test]
fn energy_audit_without_damping_conserves_the_work_corrected_energy() {
    // Two cohesive squares face to face: two contacts 1 apart, j_a = 1/(2·0.2) = 2.5, so the
    // j_a work is non-zero and must be accounted for.
    let st = PairStyle { c_n: 0.0, c_t: 0.0, mu: 0.0, delta_ua: 0.2, cutoff: 0.1 };
    let (b, s) = bound_squares();
    let (drift, amp, w_ja) = energy_audit(b.clone(), s.clone(), st, 1e3, 50.0, 5e-5, 100_000);
    eprintln!("squares: drift {drift:.3e}, amplitude {amp:.3e}, w_ja {w_ja:.3e}");
    assert!(w_ja.abs() > 1e-4, "the j_a work must be exercised: {w_ja}");
    assert!(drift <= 1e-5, "secular drift {drift:e}");
    // The oscillation of the conserved quantity falls as dt².
    let (_, amp_half, _) = energy_audit(b, s, st, 1e3, 50.0, 2.5e-5, 200_000);
    let ratio = amp / amp_half;
    eprintln!("amplitude ratio for dt/2: {ratio:.3}");
    assert!((3.0..5.0).contains(&ratio), "amplitude ratio {ratio}");

    // A cluster of cohesive disks: many contacts forming and breaking at the cutoff.
    let mut rng = Rng(77);
    let bodies: Vec<Body> = (0..12).map(|_| Body::new(RoundedPolygon::disk(0.5).unwrap(), 1.0).unwrap()).collect();
    let states: Vec<BodyState> = (0..12)
        .map(|k| BodyState {
            center: Vector2::new((k % 4) as f64 * 1.02, (k / 4) as f64 * 1.02),
            velocity: Vector2::new(rng.range(-0.05, 0.05), rng.range(-0.05, 0.05)),
            ..Default::default()
        })
        .collect();
    let (drift, amp, _) = energy_audit(bodies, states, st, 1e3, 50.0, 1e-4, 100_000);
    eprintln!("disk cluster: drift {drift:.3e}, amplitude {amp:.3e}");
    assert!(drift <= 1e-5, "disk cluster drift {drift:e}");
}
