//! Property tests on random scenes: finite output, invariance under a global translation,
//! bitwise determinism, and the Verlet list's reuse being invisible in the results.

mod common;

use common::Rng;
use nalgebra::Vector2;
use rapier_dem::app::run::forces_of;
use rapier_dem::kernel::{
    Body, BodyState, CoeffTable, ForceField, Model, PairCoeff, PairStyle, Pose, RotationRule,
    RoundedPolygon, Simulation, Twist,
};

use common::random_scene;

fn evaluate(
    bodies: &[Body],
    states: &[BodyState],
    style: PairStyle,
    coeffs: &CoeffTable,
    shift: Vector2<f64>,
) -> (Vec<[f64; 3]>, f64) {
    let thetas: Vec<f64> = states.iter().map(|s| s.theta).collect();
    let mut ff = ForceField::new(
        Model::Lammps2025,
        style,
        coeffs.clone(),
        bodies,
        &thetas,
        0.0,
    );
    let poses: Vec<Pose> = states.iter().map(|s| Pose::at(s.center + shift)).collect();
    let twists: Vec<Twist> = states
        .iter()
        .map(|s| Twist {
            velocity: s.velocity,
            omega: s.omega,
        })
        .collect();
    let f = ff.compute(&poses, &twists);
    (
        f.force
            .iter()
            .zip(&f.torque)
            .map(|(f, &t)| [f.x, f.y, t])
            .collect(),
        f.energy,
    )
}

#[test]
fn forces_are_finite_and_nonzero_on_dense_random_scenes() {
    for seed in 0..20 {
        let (b, s, style, c) = random_scene(seed, 60);
        let (f, e) = evaluate(&b, &s, style, &c, Vector2::zeros());
        assert!(e.is_finite());
        assert!(f.iter().flatten().all(|x| x.is_finite()), "seed {seed}");
        assert!(
            f.iter().flatten().any(|x| *x != 0.0),
            "seed {seed}: a dense packing must interact"
        );
    }
}

/// Which interactions got force: the discrete choices of the 2025 law.
fn applied_pattern(
    bodies: &[Body],
    states: &[BodyState],
    style: PairStyle,
    coeffs: &CoeffTable,
    shift: Vector2<f64>,
) -> Vec<(usize, usize, bool)> {
    let thetas: Vec<f64> = states.iter().map(|s| s.theta).collect();
    let mut ff = ForceField::new(
        Model::Lammps2025,
        style,
        coeffs.clone(),
        bodies,
        &thetas,
        0.0,
    );
    ff.record_contacts = true;
    let poses: Vec<Pose> = states.iter().map(|s| Pose::at(s.center + shift)).collect();
    let twists: Vec<Twist> = states
        .iter()
        .map(|s| Twist {
            velocity: s.velocity,
            omega: s.omega,
        })
        .collect();
    ff.compute(&poses, &twists)
        .contacts
        .iter()
        .map(|c| (c.body_a, c.body_b, c.applied))
        .collect()
}

#[test]
fn forces_are_unchanged_by_a_global_translation() {
    // The 2025 law makes discrete choices (which contact pair gets force: the first with
    // δ_a > 0, where δ_a can be a rounding residue when two contacts share a vertex). A
    // translation may flip such a choice (the forces then change by 0.15-0.8 of the largest);
    // everything else must be invariant to 2.5e-11 of the largest force and 1e-12 of the
    // energy, about 100× the rounding measured (2.4e-13 and 1.1e-14).
    let mut clean = 0;
    for seed in 100..120 {
        let (b, s, style, c) = random_scene(seed, 50);
        let shift = Vector2::new(37.25, -12.5);
        let (f0, e0) = evaluate(&b, &s, style, &c, Vector2::zeros());
        let (f1, e1) = evaluate(&b, &s, style, &c, shift);
        let scale = f0.iter().flatten().map(|x| x.abs()).fold(1.0, f64::max);
        let err = f0
            .iter()
            .flatten()
            .zip(f1.iter().flatten())
            .map(|(a, b)| (a - b).abs() / scale)
            .fold(0.0, f64::max);
        let err_e = (e0 - e1).abs() / e0.abs().max(1.0);
        eprintln!("seed {seed}: translation changes forces by {err:.2e}, energy by {err_e:.2e}");
        let same = err <= 2.5e-11 && err_e <= 1e-12;
        if same {
            clean += 1;
        } else {
            assert_ne!(
                applied_pattern(&b, &s, style, &c, Vector2::zeros()),
                applied_pattern(&b, &s, style, &c, shift),
                "seed {seed}: forces changed under translation without a discrete contact choice flipping"
            );
        }
    }
    // Measured: 15 of 20 of these deep-overlap packings have no flipping choice.
    assert!(
        clean >= 10,
        "only {clean} of 20 dense scenes were free of knife-edge contact choices"
    );
}

#[test]
fn forces_and_runs_are_bitwise_deterministic() {
    let (b, s, style, c) = random_scene(7, 80);
    let a = evaluate(&b, &s, style, &c, Vector2::zeros());
    let bb = evaluate(&b, &s, style, &c, Vector2::zeros());
    assert_eq!(format!("{a:?}"), format!("{bb:?}"));
    let run = || {
        let thetas: Vec<f64> = s.iter().map(|x| x.theta).collect();
        let ff = ForceField::new(Model::Lammps2025, style, c.clone(), &b, &thetas, 0.2);
        let mut sim = Simulation::new(
            b.clone(),
            &s,
            ff,
            1e-3,
            Vector2::new(0.0, -1.0),
            RotationRule::Richardson,
        );
        for _ in 0..200 {
            sim.step();
        }
        sim.states()
    };
    let (r1, r2) = (run(), run());
    for (x, y) in r1.iter().zip(&r2) {
        assert_eq!(x.center.x.to_bits(), y.center.x.to_bits());
        assert_eq!(x.theta.to_bits(), y.theta.to_bits());
        assert_eq!(x.omega.to_bits(), y.omega.to_bits());
    }
}

#[test]
fn verlet_reuse_is_invisible_in_trajectories() {
    // Skin 0 rebuilds the list every step; a large skin reuses it for many steps. The set of
    // interacting pairs, their roles and order are the same, so results are bitwise equal.
    let (b, s, style, c) = random_scene(11, 64);
    let thetas: Vec<f64> = s.iter().map(|x| x.theta).collect();
    let mut sims: Vec<Simulation> = [0.0, 0.5]
        .iter()
        .map(|&skin| {
            let ff = ForceField::new(Model::Lammps2025, style, c.clone(), &b, &thetas, skin);
            Simulation::new(
                b.clone(),
                &s,
                ff,
                2e-3,
                Vector2::zeros(),
                RotationRule::Richardson,
            )
        })
        .collect();
    for _ in 0..300 {
        for sim in &mut sims {
            sim.step();
        }
    }
    assert!(sims[1].field.neighbors().builds() < sims[0].field.neighbors().builds() / 4);
    for (x, y) in sims[0].states().iter().zip(&sims[1].states()) {
        assert_eq!(x.center.x.to_bits(), y.center.x.to_bits());
        assert_eq!(x.center.y.to_bits(), y.center.y.to_bits());
        assert_eq!(x.theta.to_bits(), y.theta.to_bits());
    }
}

/// Newton's third law and the angular-momentum balance of the corrected law on dense random
/// packings of every shape kind, with damping and friction (with and without history): the
/// net force and the net torque about the origin, Σ (x × F + τ), relative to the largest
/// force or torque. Measured 8.2e-16 and 2.5e-15 (the rounding of the sums): bounds 100×
/// that, so a law that breaks the balance by a part in 1e13 fails.
const MOMENTUM_BOUNDS: (f64, f64) = (8e-14, 2.5e-13);

#[test]
fn corrected_law_balances_momentum_to_rounding() {
    let (mut worst_p, mut worst_l) = (0.0f64, 0.0f64);
    for round in 0..30u64 {
        let mut rng = Rng(2024 + round);
        let n = 40;
        let mut bodies = vec![];
        let mut states = vec![];
        for k in 0..n {
            let shape = common::random_shape(&mut rng, (k + round as usize) % 5);
            bodies.push(Body::new(shape, rng.range(0.5, 2.0)).unwrap());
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
        let style = PairStyle {
            c_n: 0.5,
            c_t: 0.5,
            mu: 0.4,
            delta_ua: 0.5,
            cutoff: 0.1,
        };
        let coeffs = CoeffTable::new(
            1,
            PairCoeff {
                k_n: 100.0,
                k_na: 5.0,
            },
        );
        let thetas: Vec<f64> = states.iter().map(|s| s.theta).collect();
        let mut ff =
            ForceField::try_new(Model::Fraige, style, coeffs, &bodies, &thetas, 0.1).unwrap();
        if round % 2 == 1 {
            ff.set_history(Some(rapier_dem::kernel::FrictionHistory::default()))
                .unwrap();
            ff.history_dt = 1e-3;
        }
        let poses: Vec<Pose> = states.iter().map(|s| Pose::at(s.center)).collect();
        let twists: Vec<Twist> = states
            .iter()
            .map(|s| Twist {
                velocity: s.velocity,
                omega: s.omega,
            })
            .collect();
        let f = ff.try_compute(&poses, &twists).unwrap();
        let (mut p, mut l, mut scale) = (Vector2::zeros(), 0.0, 0.0f64);
        for ((s, fk), &tk) in states.iter().zip(&f.force).zip(&f.torque) {
            p += fk;
            l += s.center.x * fk.y - s.center.y * fk.x + tk;
            scale = scale.max(fk.norm()).max(tk.abs());
        }
        assert!(scale > 1.0, "round {round}: the packing must interact");
        worst_p = worst_p.max(p.norm() / scale);
        worst_l = worst_l.max(l.abs() / scale);
    }
    let (bp, bl) = MOMENTUM_BOUNDS;
    eprintln!(
        "corrected law: net force {worst_p:.2e} (bound {bp:e}), net torque {worst_l:.2e} \
         (bound {bl:e}) of the largest load"
    );
    assert!(worst_p <= bp, "net force {worst_p:e}");
    assert!(worst_l <= bl, "net torque {worst_l:e}");
}

#[test]
fn coincident_bodies_give_finite_forces() {
    let sq = || Body::new(RoundedPolygon::rectangle(1.0, 1.0, 0.1).unwrap(), 1.0).unwrap();
    let disk = || Body::new(RoundedPolygon::disk(0.3).unwrap(), 1.0).unwrap();
    let bodies = vec![sq(), sq(), disk(), disk()];
    let states = vec![BodyState::default(); 4];
    let style = PairStyle {
        c_n: 1.0,
        c_t: 1.0,
        mu: 0.5,
        delta_ua: 1.0,
        cutoff: 0.1,
    };
    let coeffs = CoeffTable::new(
        1,
        PairCoeff {
            k_n: 100.0,
            k_na: 1.0,
        },
    );
    let (f, e) = evaluate(&bodies, &states, style, &coeffs, Vector2::zeros());
    assert!(e.is_finite() && f.iter().flatten().all(|x| x.is_finite()));
}

#[test]
fn json_forces_match_the_field() {
    // The CLI path (scene JSON → forces_of) and the library path agree bitwise.
    let text = r#"{"model":"lammps-2025","params":{"c_n":1,"c_t":0.5,"mu":0.2,"delta_ua":1,"cutoff":0.1,"k_n":100,"k_na":2},
      "bodies":[{"center":[0,0],"vertices":[[-1,-1],[1,-1],[1,1],[-1,1]],"rounded_radius":0.1,"mass":1},
                {"center":[2.15,0.3],"theta":0.3,"vertices":[[-1,-1],[1,-1],[1,1],[-1,1]],"rounded_radius":0.1,"mass":1}]}"#;
    let scene = rapier_dem::app::scene::Scene::from_json(text, "inline").unwrap();
    let out = forces_of(&scene);
    let (f, e) = evaluate(
        &scene.bodies,
        &scene.states,
        scene.style,
        &scene.coeffs,
        Vector2::zeros(),
    );
    assert_eq!(out.pe, e);
    assert_eq!(out.bodies[1].tz, f[1][2]);
}

#[test]
#[cfg(feature = "parallel")]
fn results_are_bitwise_identical_for_any_thread_count() {
    // Enough bodies for several work chunks; both laws, friction history on the corrected one.
    // 4,500 bodies: several blocks of the parallel per-body loops as well.
    let (b, s, style, c) = random_scene(31, 4500);
    for model in [Model::Lammps2025, Model::Fraige] {
        let run = |threads: usize| {
            let thetas: Vec<f64> = s.iter().map(|x| x.theta).collect();
            let mut ff = ForceField::new(model, style, c.clone(), &b, &thetas, 0.2);
            ff.set_threads(threads);
            ff.record_contacts = true;
            if model == Model::Fraige {
                ff.history = Some(rapier_dem::kernel::FrictionHistory::default());
            }
            let mut sim = Simulation::new(
                b.clone(),
                &s,
                ff,
                1e-3,
                Vector2::new(0.0, -1.0),
                RotationRule::Richardson,
            );
            if threads == 1 {
                for _ in 0..20 {
                    sim.step();
                }
            } else {
                // `steps(n)` (workers kept awake between steps) equals n single steps.
                sim.steps(13);
                sim.steps(7);
            }
            let contacts = sim.pair_forces().contacts.len();
            let springs = sim.field.springs().len();
            (sim.states(), sim.pair_energy().to_bits(), contacts, springs)
        };
        let (a, e1, c1, h1) = run(1);
        for threads in [2, 3] {
            let (bb, e2, c2, h2) = run(threads);
            assert!(c1 > 1000, "{model:?}: {c1} contacts");
            if model == Model::Fraige {
                assert!(h1 > 100, "springs {h1}");
            }
            assert_eq!((e1, c1, h1), (e2, c2, h2), "{model:?}");
            for (x, y) in a.iter().zip(&bb) {
                assert_eq!(x.center.x.to_bits(), y.center.x.to_bits());
                assert_eq!(x.center.y.to_bits(), y.center.y.to_bits());
                assert_eq!(x.theta.to_bits(), y.theta.to_bits());
                assert_eq!(x.omega.to_bits(), y.omega.to_bits());
            }
        }
    }
}

/// Distance from `p` to the segment a–b.
fn point_segment(p: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    let w = b - a;
    let t = if w.norm_squared() > 0.0 {
        ((p - a).dot(&w) / w.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + w * t - p).norm()
}

/// Smallest distance between the centerline boundaries (vertices and edges) of two bodies.
fn boundary_distance(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> f64 {
    let edges = |v: &[Vector2<f64>]| -> Vec<(Vector2<f64>, Vector2<f64>)> {
        match v.len() {
            1 => vec![(v[0], v[0])],
            2 => vec![(v[0], v[1])],
            n => (0..n).map(|k| (v[k], v[(k + 1) % n])).collect(),
        }
    };
    let mut d = f64::INFINITY;
    for &(p, q) in &edges(b) {
        for &x in a {
            d = d.min(point_segment(x, p, q));
        }
    }
    for &(p, q) in &edges(a) {
        for &x in b {
            d = d.min(point_segment(x, p, q));
        }
    }
    d
}

/// A pair routine's view of a placed shape (vertices `v`, edges `e`, centre `c`).
fn pair_body<'a>(
    v: &'a [Vector2<f64>],
    e: &'a [rapier_dem::kernel::contact::EdgeGeom],
    c: Vector2<f64>,
    s: &rapier_dem::kernel::RoundedPolygon,
) -> rapier_dem::kernel::pair::PairBody<'a> {
    let er = v.iter().map(|p| (p - c).norm()).fold(0.0, f64::max);
    rapier_dem::kernel::pair::PairBody {
        index: 0,
        center: c,
        verts: v,
        edges: &e[..if v.len() < 3 { v.len() - 1 } else { v.len() }],
        rr: s.rounded_radius,
        er: if v.len() == 1 { s.rounded_radius } else { er },
        velocity: Vector2::zeros(),
        omega: 0.0,
    }
}

#[test]
fn separating_axis_shortcut_only_skips_pairs_out_of_reach() {
    use rapier_dem::kernel::contact::EdgeGeom;
    // Random shapes at random distances and angles: whenever the centre-line test says
    // "separated", the brute-force boundary distance exceeds the clearance (so no law can
    // find a feature in reach), and the test does fire on most far pairs.
    let mut rng = Rng(77);
    let (mut fired, mut far) = (0, 0);
    for _ in 0..20_000 {
        let (ka, kb) = (rng.below(6), rng.below(6));
        let sa = common::random_shape(&mut rng, ka);
        let sb = common::random_shape(&mut rng, kb);
        let place = |s: &rapier_dem::kernel::RoundedPolygon, c: Vector2<f64>, th: f64| {
            let (sn, cs) = th.sin_cos();
            let v: Vec<_> = s
                .vertices
                .iter()
                .map(|p| c + Vector2::new(cs * p.x - sn * p.y, sn * p.x + cs * p.y))
                .collect();
            let e: Vec<_> = (0..v.len())
                .map(|k| EdgeGeom::new(v[k], v[(k + 1) % v.len()]))
                .collect();
            (v, e)
        };
        let ca = Vector2::new(rng.range(-5.0, 5.0), rng.range(-5.0, 5.0));
        let dir = rng.range(-3.2, 3.2);
        let dist = rng.range(0.0, 3.0);
        let cb = ca + Vector2::new(dir.cos(), dir.sin()) * dist;
        let (va, ea) = place(&sa, ca, rng.range(-3.2, 3.2));
        let (vb, eb) = place(&sb, cb, rng.range(-3.2, 3.2));
        let (a, b) = (pair_body(&va, &ea, ca, &sa), pair_body(&vb, &eb, cb, &sb));
        let clearance = sa.rounded_radius + sb.rounded_radius + 0.1;
        let d = boundary_distance(&va, &vb);
        let separated = a.separated_from(&b, (cb - ca).norm(), clearance);
        if separated {
            fired += 1;
            assert!(
                d > clearance,
                "skipped a pair at distance {d} <= {clearance}"
            );
        }
        if d > 1.5 * clearance {
            far += 1;
        }
    }
    assert!(far > 1000, "{far}");
    assert!(
        fired * 2 > far,
        "the shortcut fired on {fired} of {far} far pairs"
    );
}
