//! The corrected Fraige law: exact balance laws on random scenes and closed-form two-body
//! cases (restitution, contact time, cohesive rest overlap, incline, rolling, energy audit).

mod common;

use common::Rng;
use nalgebra::Vector2;
use rapier_dem::kernel::{
    Body, BodyState, CoeffTable, ForceField, Model, PairCoeff, PairStyle, Pose, Twist,
};
#[path = "common/validation.rs"]
mod validation;
use validation::Slider;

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

#[test]
fn disk_disk_restitution_and_contact_time_match_the_damped_oscillator() {
    for c_n in [2.0, 10.0, 30.0] {
        let r = validation::disk_impact(c_n);
        eprintln!("{r:?}");
        assert!(
            (r.restitution - r.restitution_closed_form).abs() <= 0.01 * r.restitution_closed_form
        );
        assert!(
            (r.contact_time - r.contact_time_closed_form).abs()
                <= 0.01 * r.contact_time_closed_form
        );
    }
}

#[test]
fn face_on_square_impact_uses_two_contacts() {
    // Two contacts carry the force: stiffness 2·k_n and damping 2·c_n.
    let r = validation::square_impact(10.0);
    eprintln!("{r:?}");
    assert!((r.restitution - r.restitution_closed_form).abs() <= 0.01 * r.restitution_closed_form);
    assert!(
        (r.contact_time - r.contact_time_closed_form).abs() <= 0.01 * r.contact_time_closed_form
    );
}

#[test]
fn cohesive_pair_rests_at_the_predicted_overlap() {
    let r = validation::cohesive_rest();
    eprintln!(
        "rest separation {:.6e}, closed form {:.6e}",
        r.separation, r.separation_closed_form
    );
    assert!(r.separation < 0.0);
    assert!(
        (r.separation - r.separation_closed_form).abs() <= 0.01 * r.separation_closed_form.abs()
    );
}

#[test]
fn cohesive_capture_below_escape_speed_and_escape_above() {
    let (bound, gap) = validation::cohesive_capture(0.9);
    assert!(bound, "0.9 v_escape must stay bound (gap {gap})");
    let (bound, gap) = validation::cohesive_capture(1.1);
    assert!(!bound, "1.1 v_escape must escape (gap {gap})");
}

#[test]
fn block_on_incline_holds_below_friction_angle_with_history() {
    let mu: f64 = 0.5;
    let r = validation::incline((0.8 * mu).atan(), mu, true, Slider::Square, 40_000);
    eprintln!(
        "history, tan θ = 0.8 mu: a = {:.3e}, v = {:.3e}",
        r.acceleration, r.speed
    );
    assert!(
        r.speed.abs() < 1e-3 && r.acceleration.abs() < 1e-2,
        "block creeps: {r:?}"
    );
    let theta = (1.6 * mu).atan();
    let r = validation::incline(theta, mu, true, Slider::Square, 40_000);
    let a_th = validation::G * (theta.sin() - mu * theta.cos());
    eprintln!(
        "history, tan θ = 1.6 mu: a = {:.5}, closed form {a_th:.5}",
        r.acceleration
    );
    assert!((r.acceleration - a_th).abs() <= 0.01 * a_th);
}

#[test]
fn block_without_history_creeps_at_the_viscous_speed() {
    // Without history friction is −min(mu|f_e|, c_t|v_t|): at rest nothing holds, and the
    // block creeps at v = m g sin θ / c_t (c_t = 50), which is reported here.
    let mu: f64 = 0.5;
    let theta = (0.8 * mu).atan();
    let r = validation::incline(theta, mu, false, Slider::Square, 40_000);
    let v_creep = validation::G * theta.sin() / 50.0;
    eprintln!(
        "no history: creep speed {:.5}, viscous prediction {v_creep:.5}",
        r.speed
    );
    assert!((r.speed - v_creep).abs() <= 0.02 * v_creep);
}

#[test]
fn disk_rolls_down_an_incline_without_slip() {
    let theta: f64 = 0.3;
    let r = validation::incline(theta, 0.8, true, Slider::Disk, 40_000);
    let a_th = 2.0 / 3.0 * validation::G * theta.sin();
    eprintln!(
        "rolling disk: a = {:.5}, closed form {a_th:.5}",
        r.acceleration
    );
    assert!((r.acceleration - a_th).abs() <= 0.01 * a_th);
}

#[test]
fn energy_audit_without_damping_conserves_the_work_corrected_energy() {
    let r = validation::energy_audit_squares(5e-5, 100_000);
    eprintln!(
        "squares: drift {:.3e}, amplitude {:.3e}, w_ja {:.3e}",
        r.drift, r.amplitude, r.work_ja
    );
    assert!(r.drift <= 1e-5, "secular drift {:e}", r.drift);
    // The j_a work must be exercised: it swings by O(1) with each oscillation.
    let swing = r.series.iter().map(|s| s.3).fold(0.0f64, f64::max);
    assert!(swing > 0.1, "w_ja never moved: {swing}");
    // The oscillation of the conserved quantity falls as dt².
    let half = validation::energy_audit_squares(2.5e-5, 200_000);
    let ratio = r.amplitude / half.amplitude;
    eprintln!("amplitude ratio for dt/2: {ratio:.3}");
    assert!((3.0..5.0).contains(&ratio), "amplitude ratio {ratio}");
    let d = validation::energy_audit_disks(5e-5, 100_000);
    eprintln!(
        "disk cluster: drift {:.3e}, amplitude {:.3e}",
        d.drift, d.amplitude
    );
    assert!(d.drift <= 1e-5, "disk cluster drift {:e}", d.drift);
}
