//! The corrected Fraige law (`Model::Fraige`): exact balance laws on random scenes, closed-form
//! two-body cases derived from the law's rules (restitution and contact time, the damping zone,
//! cohesive rest overlap, cohesive capture, incline with and without history, rolling), the
//! energy audits and the audit of a 200-grain pile whose energy jumps are traced to the rules
//! of the contact model. `cargo test --release --test fraige_law -- --nocapture` prints every
//! measured value next to its closed form; the tolerances are about 100× the measured errors.

mod common;

use common::Rng;
use nalgebra::Vector2;
use rapier_dem::kernel::{
    Body, BodyState, CoeffTable, ForceField, Model, PairCoeff, PairStyle, Pose, Twist,
};
#[path = "common/validation.rs"]
mod validation;
use validation::{PileConfig, Rule, Slider};

fn style(c_n: f64, c_t: f64, mu: f64, cutoff: f64) -> PairStyle {
    PairStyle {
        c_n,
        c_t,
        mu,
        delta_ua: 0.5,
        cutoff,
    }
}

fn field(bodies: &[Body], states: &[BodyState], st: PairStyle, k_n: f64, k_na: f64) -> ForceField {
    let thetas: Vec<f64> = states.iter().map(|s| s.theta).collect();
    ForceField::new(
        Model::Fraige,
        st,
        CoeffTable::new(1, PairCoeff { k_n, k_na }),
        bodies,
        &thetas,
        0.1,
    )
}

/// |a/b − 1|.
fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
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
            bodies.push(
                Body::new(
                    common::random_shape(&mut rng, (k + round) % 5),
                    rng.range(0.5, 2.0),
                )
                .unwrap(),
            );
            states.push(BodyState {
                center: Vector2::new(
                    (k % 7) as f64 * 0.9 + rng.range(-0.2, 0.2),
                    (k / 7) as f64 * 0.9 + rng.range(-0.2, 0.2),
                ),
                theta: rng.range(-3.0, 3.0),
                velocity: Vector2::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)),
                omega: rng.range(-2.0, 2.0),
            });
        }
        let mut ff = field(&bodies, &states, style(0.5, 0.5, 0.4, 0.1), 100.0, 5.0);
        let poses: Vec<Pose> = states.iter().map(|s| Pose::at(s.center)).collect();
        let twists: Vec<Twist> = states
            .iter()
            .map(|s| Twist {
                velocity: s.velocity,
                omega: s.omega,
            })
            .collect();
        let f = ff.compute(&poses, &twists);
        let mut p = Vector2::zeros();
        let mut l = 0.0;
        let mut scale: f64 = 0.0;
        for ((s, fk), &tk) in states.iter().zip(&f.force).zip(&f.torque) {
            p += fk;
            l += s.center.x * fk.y - s.center.y * fk.x + tk;
            scale = scale.max(fk.norm()).max(tk.abs());
        }
        assert!(scale > 1.0, "round {round}: the packing must interact");
        assert!(
            p.norm() <= 1e-12 * scale * n as f64,
            "round {round}: net force {p:?} (scale {scale})"
        );
        assert!(
            l.abs() <= 1e-12 * scale * n as f64 * 10.0,
            "round {round}: net angular momentum rate {l}"
        );
        assert!(f.force.iter().all(|v| v.x.is_finite() && v.y.is_finite()));
    }
}

#[test]
fn finite_forces_for_any_overlap() {
    // Concentric and fully embedded bodies of every kind.
    let mut rng = Rng(5);
    let bodies: Vec<Body> = (0..5)
        .map(|k| Body::new(common::random_shape(&mut rng, k % 5), 1.0).unwrap())
        .collect();
    let states = vec![BodyState::default(); 5];
    let mut ff = field(&bodies, &states, style(1.0, 1.0, 0.5, 0.1), 100.0, 1.0);
    let f = ff.compute(&[Pose::at(Vector2::zeros()); 5], &[Twist::default(); 5]);
    assert!(f.energy.is_finite());
    assert!(f.force.iter().all(|v| v.x.is_finite() && v.y.is_finite()));
    assert!(f.torque.iter().all(|t| t.is_finite()));
}

/// Restitution and contact time within 1 % (measured: 1.5e-5 to 1.3e-3 for e, 1e-5 to 2.7e-4
/// for t_c; both errors are first order in dt: the damping uses the half-step velocity and
/// switches on and off within a step).
fn check_impact(r: &validation::Impact) {
    let (de, dt) = (
        rel(r.restitution, r.restitution_closed_form),
        rel(r.contact_time, r.contact_time_closed_form),
    );
    eprintln!(
        "{} c_n {} r_c {}: e {:.5} (closed form {:.5}, rel. error {de:.2e}), t_c {:.6} ({:.6}, \
         {dt:.2e}), max |ω| {:.1e}",
        r.case,
        r.c_n,
        r.cutoff,
        r.restitution,
        r.restitution_closed_form,
        r.contact_time,
        r.contact_time_closed_form,
        r.max_omega
    );
    assert!(de <= 1e-2, "restitution {r:?}");
    assert!(dt <= 1e-2, "contact time {r:?}");
}

#[test]
fn disk_disk_restitution_and_contact_time_match_the_damped_oscillator() {
    // One contact: k_n, c_n, m* = ½; no cutoff, so no damping before the surfaces touch.
    for c_n in [2.0, 10.0, 30.0] {
        check_impact(&validation::disk_impact(c_n, 0.0, 1e-5));
    }
}

#[test]
fn disk_disk_damping_acts_from_r_eps_rmin_before_touching() {
    // With a cutoff the damping acts for R ≤ EPS·rmin = 5e-4, before the elastic force: each
    // pass through that zone costs c_n·ε/m* = 0.03 of relative speed.
    let r = validation::disk_impact(30.0, 0.01, 1e-5);
    check_impact(&r);
    let plain = validation::damped_oscillator(1e4, 30.0, 0.5).0;
    eprintln!(
        "  without the zone the oscillator gives {plain:.5}: the zone takes {:.5}",
        plain - r.restitution
    );
    assert!(plain - r.restitution > 0.04, "the damping zone must show");
}

#[test]
fn face_on_squares_impact_on_two_contacts() {
    // The touching faces' corners are two vertex–vertex contacts, both applied, each with k_n
    // and c_n: the oscillator with 2·k_n and 2·c_n; the squares do not turn.
    for c_n in [2.0, 10.0, 30.0] {
        let r = validation::square_impact(c_n, 0.0, 1e-5);
        check_impact(&r);
        assert!(r.max_omega < 1e-12, "the squares turned: {r:?}");
    }
    // With a cutoff both contacts damp from R = EPS·rmin = 5e-5 on: 2·c_n·ε/m* = 0.006 of
    // relative speed per pass.
    let r = validation::square_impact(30.0, 0.01, 1e-5);
    check_impact(&r);
    let plain = validation::damped_oscillator(2e4, 60.0, 0.5).0;
    eprintln!(
        "  without the zone the oscillator gives {plain:.5}: the zone takes {:.5}",
        plain - r.restitution
    );
    assert!(plain - r.restitution > 0.005, "the damping zone must show");
}

#[test]
fn cohesive_pairs_rest_at_the_predicted_overlap() {
    // −k_n·R = j_a·k_na·(r_c − R) at each contact: R = −j_a·k_na·r_c/(k_n − j_a·k_na).
    // Measured: 1.8e-14 (disks, j_a 1) and 1.5e-13 (face-on squares, j_a 2.5) relative.
    for squares in [false, true] {
        let r = validation::cohesive_rest(squares);
        let err = rel(r.separation, r.separation_closed_form);
        eprintln!(
            "{} (j_a {}): rest separation {:.9e}, closed form {:.9e}, rel. error {err:.1e}",
            r.case, r.j_a, r.separation, r.separation_closed_form
        );
        assert!(err <= 2e-11, "{} rests at {}", r.case, r.separation);
    }
}

#[test]
fn cohesive_capture_below_the_escape_speed_and_escape_above() {
    // Depth ½k_na(r_c/2)² per cohesive-zone interaction (unscaled: j_a only scales contacts),
    // one for disks, two for face-on squares; v_escape = √(2·depth/m*). Escaping, the pair
    // keeps √(v0² − v_escape²) (measured within 7e-9 to 1.2e-7).
    for squares in [false, true] {
        let b = validation::cohesive_capture(squares, 0.99);
        eprintln!(
            "{}: v_escape {:.5}; 0.99 v_escape: bound {}, gap {:.4}",
            b.case, b.v_escape, b.bound, b.gap
        );
        assert!(b.bound, "0.99 v_escape must stay bound: {b:?}");
        for factor in [1.01, 1.1] {
            let e = validation::cohesive_capture(squares, factor);
            let err = rel(e.final_speed, e.final_speed_closed_form);
            eprintln!(
                "{}: {factor} v_escape: bound {}, final speed {:.8} (closed form {:.8}, rel. \
                 error {err:.1e})",
                e.case, e.bound, e.final_speed, e.final_speed_closed_form
            );
            assert!(!e.bound, "{factor} v_escape must escape: {e:?}");
            assert!(err <= 1e-5, "speed at infinity {e:?}");
        }
    }
}

#[test]
fn block_on_incline_with_history_holds_without_creeping() {
    // tan θ = 0.8 μ: the spring holds. After 20,000 steps of settling, the block's
    // down-slope position stays put to 2.9e-11 over the next 20,000 (body size 1).
    let mu: f64 = 0.5;
    let r = validation::incline(
        (0.8 * mu).atan(),
        mu,
        50.0,
        true,
        Slider::Square,
        40_000,
        20_000,
    );
    eprintln!(
        "history, tan θ = 0.8 μ: displacement after settling {:.2e}, v {:.1e}, a {:.1e}, \
         {} contacts",
        r.creep, r.speed, r.acceleration, r.contacts
    );
    assert_eq!(r.contacts, 2.0);
    assert!(r.creep <= 3e-9, "the block creeps: {:e}", r.creep);
}

#[test]
fn block_on_incline_with_history_slides_with_its_viscous_terms() {
    // tan θ = 1.6 μ: the spring is capped at μ·Σf_e = μ·m·g·cos θ and each of the two applied
    // contacts adds −c_t·v: a = g(sin θ − μ cos θ) − n_c·c_t·v/m (c_t = 1, m = 1).
    // Measured within 3.5e-5 of g(sin θ − μ cos θ) at four speeds.
    let mu: f64 = 0.5;
    let r = validation::incline(
        (1.6 * mu).atan(),
        mu,
        1.0,
        true,
        Slider::Square,
        40_000,
        10_000,
    );
    assert_eq!(r.contacts, 2.0);
    let a0 = validation::sliding_acceleration(&r, 0.0);
    let n = r.series.len();
    for k in [n / 4, n / 2, 3 * n / 4, n - 3] {
        let (v, a) = validation::acceleration_at(&r, k, 2);
        let a_th = validation::sliding_acceleration(&r, v);
        let err = (a - a_th).abs() / a0;
        eprintln!(
            "history, tan θ = 1.6 μ: t {:.3}, v {v:.5}: a {a:.6}, closed form {a_th:.6} \
             (g(sin θ − μ cos θ) = {a0:.5}; error {err:.1e} of it)",
            r.series[k].0
        );
        assert!(
            err <= 3e-3,
            "sliding acceleration at v = {v}: {a} vs {a_th}"
        );
    }
    // The viscous terms matter: at the end they take more than half of the Coulomb value.
    assert!(validation::sliding_acceleration(&r, r.speed) < 0.5 * a0);
}

#[test]
fn block_without_history_creeps_at_the_viscous_speed() {
    // Without history nothing holds at rest: c_t·v of each of the n_c = 2 contacts plus the
    // pair's Coulomb term min(μ·Σf_e, c_t·v) = c_t·v balance m·g·sin θ:
    // v = m·g·sin θ/((n_c + 1)·c_t). Measured within 1.9e-13.
    let mu: f64 = 0.5;
    let r = validation::incline(
        (0.8 * mu).atan(),
        mu,
        50.0,
        false,
        Slider::Square,
        40_000,
        20_000,
    );
    let v = validation::creep_speed(&r);
    let err = rel(r.speed, v);
    eprintln!(
        "no history, tan θ = 0.8 μ: creep speed {:.8}, closed form {v:.8} (rel. error {err:.1e})",
        r.speed
    );
    assert_eq!(r.contacts, 2.0);
    assert!(err <= 2e-11, "creep speed {} vs {v}", r.speed);
}

#[test]
fn disk_rolls_down_an_incline_without_slip() {
    // a = g·sin θ/(1 + izz/(m·r_c²)) with the contact point's lever r_c = r + R/2 (midway
    // between the rounded surfaces; R the overlap). Measured within 7.7e-11; with r = ½
    // instead of r_c the closed form is off by 6.2e-5.
    let theta: f64 = 0.3;
    let r = validation::incline(theta, 0.8, 50.0, true, Slider::Disk, 40_000, 10_000);
    let lever = 0.5 + 0.5 * r.separation;
    let a_th = validation::rolling_acceleration(theta, lever);
    let a_r = validation::rolling_acceleration(theta, 0.5);
    let err = rel(r.acceleration, a_th);
    let slip = (r.speed - r.omega.abs() * lever).abs();
    eprintln!(
        "rolling disk, θ = {theta}: a = {:.9}, closed form {a_th:.9} (rel. error {err:.1e}); \
         with r = ½: {a_r:.9} ({:.1e}); slip speed {slip:.1e}",
        r.acceleration,
        rel(r.acceleration, a_r)
    );
    assert_eq!(r.contacts, 1.0);
    assert!(
        err <= 1e-8,
        "rolling acceleration {} vs {a_th}",
        r.acceleration
    );
    assert!(slip <= 1e-6 * r.speed, "the disk slips at {slip}");
}

#[test]
fn energy_audit_without_damping_conserves_the_work_corrected_energy() {
    // KE + PE − w_ja − w_diss over 1e5 steps, no damping: drift ≤ 1e-5 of the largest KE or
    // PE, and a wander that falls as dt².
    // Two cohesive squares in contact, j_a = 2.5 (the j_a work swings both ways): smooth.
    let r = validation::energy_audit_squares(5e-5, 100_000, false);
    let half = validation::energy_audit_squares(2.5e-5, 200_000, false);
    let ratio = r.amplitude / half.amplitude;
    eprintln!(
        "{}: drift {:.2e}, amplitude {:.2e} (dt/2: {:.2e}, ratio {ratio:.3}), |w_ja| up to {:.3}",
        r.case, r.drift, r.amplitude, half.amplitude, r.work_ja_swing
    );
    assert!(r.drift <= 1e-7, "secular drift {:e}", r.drift);
    assert!(
        r.work_ja_swing > 0.1,
        "w_ja never moved: {}",
        r.work_ja_swing
    );
    assert!((3.9..4.1).contains(&ratio), "amplitude ratio {ratio}");
    // The same squares bouncing through R = EPS·rmin (cohesion k_na ↔ j_a·k_na, tallied in
    // w_ja) and R = 0 (the kink of f_e): no jump, an O(dt²) error per crossing.
    let s = validation::energy_audit_squares(5e-5, 100_000, true);
    let s2 = validation::energy_audit_squares(2.5e-5, 200_000, true);
    eprintln!(
        "{}: drift {:.2e} (dt/2: {:.2e}), amplitude {:.2e} (dt/2: {:.2e}), |w_ja| up to {:.3}",
        s.case, s.drift, s2.drift, s.amplitude, s2.amplitude, s.work_ja_swing
    );
    assert!(s.drift <= 1e-5, "secular drift {:e}", s.drift);
    assert!(
        s2.amplitude < 0.5 * s.amplitude,
        "the wander must fall with dt"
    );
    // Cohesive disks whose interactions form and break at the cutoff.
    let d = validation::energy_audit_disks(5e-5, 100_000);
    let d2 = validation::energy_audit_disks(2.5e-5, 200_000);
    let ratio = d.amplitude / d2.amplitude;
    eprintln!(
        "{}: drift {:.2e}, amplitude {:.2e} (dt/2: ratio {ratio:.3})",
        d.case, d.drift, d.amplitude
    );
    assert!(d.drift <= 1e-5, "disk cluster drift {:e}", d.drift);
    assert!((3.5..5.0).contains(&ratio), "amplitude ratio {ratio}");
}

#[test]
fn pile_audit_traces_every_energy_jump_to_a_rule_of_the_contact_model() {
    let p = validation::pile_audit(PileConfig::default_pile());
    eprintln!("{}", validation::pile_report(&p));
    let rule = |r: Rule| p.rules.iter().find(|s| s.rule == r).unwrap();
    // The smooth part (steps without any event) conserves E to 7.8e-7 of the largest KE.
    assert!(
        p.smooth_drift.abs() <= 1e-4 * p.scale,
        "smooth drift {:e}",
        p.smooth_drift
    );
    // The drift is the sum of the jumps the rules predict (measured: to 4.9e-4, 1.1e-4 of it).
    assert!(
        (p.drift - p.predicted_total).abs() <= 5e-2,
        "drift {} vs predicted jumps {}",
        p.drift,
        p.predicted_total
    );
    // Every jump above the smooth wander is explained by its rules' energy, up to the work
    // of the force switched on or off within the step: all but one in a thousand to within
    // 20 % (measured: 1 of 2,000 jumps off by 69 %, a small one, −1.9e-3 predicted −3.3e-3;
    // the others within 6.3 %), and none by more than its own size.
    eprintln!(
        "{} of {} jumps explained to worse than 20 %; worst {} (step, dE, predicted, bound: {:?})",
        p.poorly_explained, p.jumps, p.worst_unexplained, p.worst_step
    );
    assert!(
        p.jumps > 1000 && p.poorly_explained * 1000 <= p.jumps,
        "{} of {}",
        p.poorly_explained,
        p.jumps
    );
    assert!(
        p.worst_unexplained <= 1.0,
        "a jump is not explained: {}",
        p.worst_unexplained
    );
    // The continuous switches make no jumps beyond the O(dt²) kink errors (measured: at most
    // 1.8e-4, against 0.1 = ½k_na·r_c² for one cohesive interaction switched).
    for r in [Rule::ContactZone, Rule::Cutoff, Rule::ElasticOnset] {
        assert!(
            rule(r).max_jump <= 2e-3,
            "{:?} jumps by {}",
            r,
            rule(r).max_jump
        );
    }
    // The run exercises every rule but the applied-pair switch of two contacts, which the
    // symmetric contact length of `fraige` leaves to faces sliding apart
    // (`tests/fraige_corrections.rs`; 22 events here with LAMMPS develop's one-sided δ_a).
    for r in Rule::ALL.into_iter().filter(|&r| r != Rule::AppliedPair) {
        assert!(rule(r).events > 0, "no event of {r:?}");
    }
}
