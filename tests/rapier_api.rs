//! The Rapier plugin as a Rapier user holds it: grains named by handles, the user's own
//! forces kept, removal, what registration changes given back, atomic registration, shapes
//! from parry. Plugin only (no application layer).
#![cfg(feature = "f64")]

#[path = "common/rapier_world.rs"]
mod rapier_world;

use rapier2d_f64::prelude::*;
use rapier_dem::kernel::{ContactKind, PairCoeff, RoundedPolygon};
use rapier_dem::rapier::f64::{collider_shape, DemCollider, DemContactId, DemStage};
use rapier_dem::rapier::DemError;
use rapier_world::{stage, World};

fn disk(r: f64) -> RoundedPolygon {
    RoundedPolygon::disk(r).unwrap()
}

/// Grains named by handles: the force and state queries equal the index fast path, and
/// stay right when an earlier grain is unregistered (its index shifts, handles do not); a
/// contact carries both handles, the normal, the contact point and the pair's id, which stays
/// the same across that renumbering.
#[test]
fn grains_are_named_by_handles() {
    let mut w = World::new(1e-3, Vector::new(0.0, -10.0));
    let mut dem = stage(20.0, 0.0);
    let floor = w.wall(&mut dem, 10.0, 0.5, Vector::new(0.0, -0.25));
    let far = w.grain(&mut dem, disk(0.3), 1.0, Vector::new(50.0, 50.0));
    // A disk of radius 0.5 overlapping the floor's rounded top (y = 0.05) by 0.01.
    let ball = w.grain(&mut dem, disk(0.5), 1.0, Vector::new(0.0, 0.54));
    for _ in 0..5 {
        w.step(&mut dem).unwrap();
    }
    dem.evaluate(&w.bodies).unwrap();
    let k = dem.index_of_body(ball.body).unwrap();
    assert_eq!(k, 2);
    let f_k = dem.forces().unwrap().force[k];
    let by_index = Vector::new(f_k.x, f_k.y);
    for f in [
        dem.force(ball.body).unwrap(),
        dem.force(ball.collider).unwrap(),
        dem.force(ball).unwrap(),
        dem.force(k).unwrap(),
    ] {
        assert_eq!(f.force, by_index);
    }
    assert!(by_index.y > 50.0, "the floor pushes the ball: {by_index:?}");
    let s_h = dem
        .state(ball.body, &w.bodies, w.gravity, w.params.dt)
        .unwrap();
    let s_k = dem.state(k, &w.bodies, w.gravity, w.params.dt).unwrap();
    assert_eq!(s_h, s_k);

    // The contact: both handles, the normal from the floor toward the ball, the point midway
    // between the surfaces, the pair's id from the grain ids.
    let c: Vec<_> = dem.contacts().filter(|c| c.applied).collect();
    assert_eq!(c.len(), 1, "{c:?}");
    let c = c[0];
    assert_eq!(c.kind, ContactKind::VertexEdge);
    assert_eq!((c.body1, c.body2), (ball.body, floor.body));
    assert_eq!((c.collider1, c.collider2), (ball.collider, floor.collider));
    assert!(
        (c.normal - Vector::new(0.0, 1.0)).length() < 1e-12,
        "{:?}",
        c.normal
    );
    let y = w.bodies[ball.body].translation().y;
    let midway = 0.5 * ((y - 0.5) + 0.05);
    assert!(
        (c.point.y - midway).abs() < 1e-14,
        "{} vs {midway}",
        c.point.y
    );
    assert!((c.point.x - w.bodies[ball.body].translation().x).abs() < 1e-14);
    let id = DemContactId::new(
        dem.grain_id(floor).unwrap(),
        dem.grain_id(ball).unwrap(),
        [0, 0],
    );
    assert_eq!(c.id, id);
    assert!(
        dem.springs().lookup(id.grain1, id.grain2).is_some(),
        "the id is the spring's key"
    );

    // Unregistering the far grain shifts the ball's index; the handles and the id do not move.
    dem.unregister(&mut w.bodies, &mut w.colliders, far.body)
        .unwrap();
    assert_eq!(dem.index_of_body(ball.body), Some(1));
    w.step(&mut dem).unwrap();
    dem.evaluate(&w.bodies).unwrap();
    let f1 = dem.forces().unwrap().force[1];
    assert_eq!(dem.force(ball.body).unwrap().force, Vector::new(f1.x, f1.y));
    let c = dem.contacts().find(|c| c.applied).unwrap();
    assert_eq!(c.id, id, "the pair keeps its id");
    assert_eq!(c.body1, ball.body);

    // Keys that name nothing are typed errors.
    assert!(matches!(dem.force(far.body), Err(DemError::NotAGrain(_))));
    assert!(matches!(dem.force(7usize), Err(DemError::UnknownIndex(7))));
    assert!(matches!(
        dem.state(far.collider, &w.bodies, w.gravity, 1e-3),
        Err(DemError::NotAGrain(_))
    ));
    assert!(!dem.contains(far));
}

/// A constant user force on a free grain (no contact, no gravity) is integrated exactly as
/// velocity Verlet integrates a constant force, half-kick start included: x(t) = x0 + ½·a·t²
/// and the synchronised v(t) = a·t at every step (a full first kick would be off by ½·a·dt·t).
/// The user's force stays on the body as they set it.
#[test]
fn a_user_force_is_integrated_like_gravity() {
    let mut w = World::new(1e-2, Vector::ZERO);
    let mut dem = stage(20.0, 0.0);
    let m = 2.0;
    let g = w.grain(&mut dem, disk(0.5), m, Vector::new(1.0, 2.0));
    let force = Vector::new(3.0, -1.5);
    w.bodies[g.body].add_force(force, true);
    w.bodies[g.body].add_torque(0.25, true);
    let izz = dem.body(g).unwrap().izz;
    let mut worst: f64 = 0.0;
    for n in 1..=200 {
        w.step(&mut dem).unwrap();
        assert_eq!(
            w.bodies[g.body].user_force(),
            force,
            "kept as the user set it"
        );
        assert_eq!(w.bodies[g.body].user_torque(), 0.25);
        dem.evaluate(&w.bodies).unwrap();
        let t = n as f64 * 1e-2;
        let s = dem.state(g, &w.bodies, w.gravity, w.params.dt).unwrap();
        let a = force / m;
        let x = Vector::new(1.0, 2.0) + a * (0.5 * t * t);
        worst = worst
            .max((s.center.x - x.x).abs())
            .max((s.center.y - x.y).abs())
            .max((s.velocity.x - a.x * t).abs())
            .max((s.velocity.y - a.y * t).abs())
            .max((s.omega - 0.25 / izz * t).abs());
    }
    eprintln!("constant user force: worst deviation from the closed form {worst:.2e}");
    assert!(worst < 1e-12, "{worst:e}");
}

/// A disk pressed onto a floor by its weight and a constant user force comes to rest at the
/// overlap (m·g + F)/k_n (one contact, no cohesion).
#[test]
fn a_grain_pressed_by_a_user_force_rests_at_the_closed_form_overlap() {
    let (m, g, push, k_n) = (1.0, 10.0, 25.0, 1e4);
    let mut w = World::new(1e-3, Vector::new(0.0, -g));
    let mut dem = stage(100.0, 0.0);
    let _floor = w.wall(&mut dem, 10.0, 0.5, Vector::new(0.0, -0.25));
    let ball = w.grain(&mut dem, disk(0.5), m, Vector::new(0.0, 0.55));
    w.bodies[ball.body].add_force(Vector::new(0.0, -push), true);
    for _ in 0..20_000 {
        w.step(&mut dem).unwrap();
    }
    let y = w.bodies[ball.body].translation().y;
    let overlap = 0.55 - y;
    let expected = (m * g + push) / k_n;
    eprintln!(
        "overlap {overlap:.12} vs (mg + F)/k_n = {expected:.12}: {:.2e}",
        (overlap - expected).abs()
    );
    // The issue asks for 1e-9; measured 1.6e-16.
    assert!(
        (overlap - expected).abs() < 2e-14,
        "{overlap} vs {expected}"
    );
    // Without the user force the overlap is m·g/k_n: the force did act.
    assert!(overlap > 3.0 * m * g / k_n);
}

/// `remove_body` takes the grain out of the stage and its body and colliders out of Rapier's
/// sets; the other grains keep their handles.
#[test]
fn remove_body_removes_grain_body_and_colliders() {
    let mut w = World::new(1e-3, Vector::new(0.0, -10.0));
    let mut dem = stage(20.0, 1.0);
    let a = w.grain(&mut dem, disk(0.5), 1.0, Vector::new(0.0, 0.0));
    let b = w.grain(&mut dem, disk(0.5), 1.0, Vector::new(0.98, 0.0));
    let c = w.grain(&mut dem, disk(0.5), 1.0, Vector::new(1.96, 0.0));
    w.step(&mut dem).unwrap();
    let (nb, nc) = (w.bodies.len(), w.colliders.len());
    let removed = w.remove_grain(&mut dem, b.collider).unwrap();
    assert!(removed.is_dynamic());
    assert_eq!((w.bodies.len(), w.colliders.len()), (nb - 1, nc - 1));
    assert!(!w.bodies.contains(b.body) && w.colliders.get(b.collider).is_none());
    assert_eq!(dem.len(), 2);
    assert_eq!(dem.index_of_body(c.body), Some(1));
    for _ in 0..10 {
        w.step(&mut dem).unwrap();
    }
    assert!(dem.force(a).is_ok() && dem.force(c).is_ok());
    let again = w.remove_grain(&mut dem, b.body);
    assert!(matches!(again, Err(DemError::NotAGrain(_))));
}

/// Everything registration changes comes back at unregistration: collision groups and
/// memberships, active hooks, the collider's density, the body's additional mass properties,
/// CCD, soft CCD, damping, sleep thresholds; two former grains collide in Rapier again.
#[test]
fn unregister_gives_back_what_registration_changed() {
    let mut w = World::new(1e-3, Vector::ZERO);
    let mut dem = stage(20.0, 0.0);
    let groups = InteractionGroups::new(
        Group::GROUP_2 | Group::GROUP_31,
        Group::ALL,
        InteractionTestMode::And,
    );
    let body = w.bodies.insert(
        RigidBodyBuilder::dynamic()
            .ccd_enabled(true)
            .soft_ccd_prediction(0.3)
            .linear_damping(0.4)
            .angular_damping(0.6)
            .additional_mass(0.7),
    );
    w.bodies[body].activation_mut().normalized_linear_threshold = 0.123;
    let collider = w.colliders.insert_with_parent(
        ColliderBuilder::ball(0.5)
            .density(2.5)
            .collision_groups(groups)
            .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS),
        body,
        &mut w.bodies,
    );
    // Rapier's mass of the body: the collider's 2.5·π·0.5² plus the additional 0.7.
    let before_mass = 2.5 * std::f64::consts::PI * 0.25 + 0.7;
    let grain = DemCollider::from_shape(w.colliders[collider].shared_shape(), 3.0).unwrap();
    dem.register_collider(&mut w.bodies, &mut w.colliders, collider, grain)
        .unwrap();
    assert_eq!(w.bodies[body].mass(), 3.0, "the grain's mass");
    assert_ne!(w.colliders[collider].collision_groups(), groups);
    assert!(!w.bodies[body].is_ccd_enabled());
    w.step(&mut dem).unwrap();
    dem.unregister(&mut w.bodies, &mut w.colliders, body)
        .unwrap();
    let (rb, co) = (&w.bodies[body], &w.colliders[collider]);
    assert_eq!(co.collision_groups(), groups);
    assert_eq!(co.active_hooks(), ActiveHooks::MODIFY_SOLVER_CONTACTS);
    assert_eq!(co.density(), 2.5);
    assert!(rb.is_ccd_enabled());
    assert_eq!(rb.soft_ccd_prediction(), 0.3);
    assert_eq!((rb.linear_damping(), rb.angular_damping()), (0.4, 0.6));
    assert_eq!(rb.activation().normalized_linear_threshold, 0.123);
    assert!(
        (rb.mass() - before_mass).abs() < 1e-12,
        "{} vs {before_mass}",
        rb.mass()
    );

    // A grain whose collider the stage created becomes an ordinary body of the same mass, and
    // two such former grains collide in Rapier again.
    let mut dem = stage(20.0, 0.0);
    let mut w = World::new(1e-3, Vector::ZERO);
    let a = w.grain(&mut dem, disk(0.5), 2.0, Vector::new(0.0, 0.0));
    let b = w.grain(&mut dem, disk(0.5), 2.0, Vector::new(3.0, 0.0));
    for h in [a, b] {
        dem.unregister(&mut w.bodies, &mut w.colliders, h).unwrap();
        assert!((w.bodies[h.body].mass() - 2.0).abs() < 1e-12);
        let default = ColliderBuilder::ball(0.5).build().collision_groups();
        assert_eq!(w.colliders[h.collider].collision_groups(), default);
    }
    w.bodies[a.body].set_linvel(Vector::new(5.0, 0.0), true);
    for _ in 0..1000 {
        w.step(&mut dem).unwrap();
    }
    assert!(
        w.bodies[b.body].linvel().x > 1.0,
        "Rapier's own contact pushed b: {:?}",
        w.bodies[b.body].linvel()
    );
}

/// Refused registrations change nothing in the sets or the stage: a wrong angle, another
/// collider with mass on the body, a collider off the body origin, a collider of another
/// shape, locked axes.
#[test]
fn refused_registrations_change_nothing() {
    let mut w = World::new(1e-3, Vector::ZERO);
    let mut dem = stage(20.0, 0.0);
    let sq = RoundedPolygon::rectangle(1.0, 1.0, 0.1).unwrap();
    let count = |w: &World, dem: &DemStage| (w.bodies.len(), w.colliders.len(), dem.len());
    let before = count(&w, &dem);
    let e = dem
        .insert_body(
            &mut w.bodies,
            &mut w.colliders,
            RigidBodyBuilder::dynamic().rotation(0.5),
            DemCollider::new(sq.clone(), 1.0).angle(1.0),
        )
        .unwrap_err();
    assert!(matches!(e, DemError::AngleMismatch { .. }), "{e}");
    let e = dem
        .insert_body(
            &mut w.bodies,
            &mut w.colliders,
            RigidBodyBuilder::dynamic().lock_rotations(),
            DemCollider::new(sq.clone(), 1.0),
        )
        .unwrap_err();
    assert_eq!(e, DemError::LockedAxes);
    assert_eq!(count(&w, &dem), before);

    // attach to a body that already has a collider with mass.
    let body = w.bodies.insert(RigidBodyBuilder::dynamic());
    w.colliders
        .insert_with_parent(ColliderBuilder::ball(0.2).density(1.0), body, &mut w.bodies);
    let before = count(&w, &dem);
    let e = dem
        .attach(
            &mut w.bodies,
            &mut w.colliders,
            body,
            DemCollider::new(sq.clone(), 1.0),
        )
        .unwrap_err();
    assert!(matches!(e, DemError::MassiveCollider { .. }), "{e}");
    assert_eq!(count(&w, &dem), before);

    // register_collider: off the body origin, then another shape.
    let body = w.bodies.insert(RigidBodyBuilder::dynamic());
    let off = w.colliders.insert_with_parent(
        ColliderBuilder::new(collider_shape(&sq).unwrap()).translation(Vector::new(0.3, 0.0)),
        body,
        &mut w.bodies,
    );
    let before = count(&w, &dem);
    let e = dem
        .register_collider(
            &mut w.bodies,
            &mut w.colliders,
            off,
            DemCollider::new(sq.clone(), 1.0),
        )
        .unwrap_err();
    assert!(
        matches!(&e, DemError::ShapeMismatch { detail, .. } if detail.contains("centroid")),
        "{e}"
    );
    let other = w.colliders.insert_with_parent(
        ColliderBuilder::cuboid(0.5, 0.7),
        w.bodies.insert(RigidBodyBuilder::dynamic()),
        &mut w.bodies,
    );
    let before2 = count(&w, &dem);
    let e = dem
        .register_collider(
            &mut w.bodies,
            &mut w.colliders,
            other,
            DemCollider::new(sq.clone(), 1.0),
        )
        .unwrap_err();
    assert!(matches!(e, DemError::ShapeMismatch { .. }), "{e}");
    assert_eq!(count(&w, &dem).2, before.2);
    assert_eq!(count(&w, &dem), before2);
    assert_eq!(w.colliders[other].density(), 1.0, "untouched");
    // The same collider with a matching grain is accepted.
    let grain = DemCollider::from_shape(w.colliders[other].shared_shape(), 1.0).unwrap();
    dem.register_collider(&mut w.bodies, &mut w.colliders, other, grain)
        .unwrap();
    assert_eq!(dem.len(), before.2 + 1);
}

/// A pair of types without its own coefficients uses the stage's default (the coefficients
/// given to `DemStage::new`, LAMMPS's `pair_coeff * *`), whatever other pairs were given.
#[test]
fn a_type_pair_without_coefficients_uses_the_default() {
    let force_between = |t_a: u32, t_b: u32| {
        let mut w = World::new(1e-3, Vector::ZERO);
        let mut dem = stage(0.0, 0.0);
        dem.set_pair_coeff(
            2,
            2,
            PairCoeff {
                k_n: 5e4,
                k_na: 0.0,
            },
        )
        .unwrap();
        for (t, x) in [(t_a, 0.0), (t_b, 0.98)] {
            dem.insert_body(
                &mut w.bodies,
                &mut w.colliders,
                RigidBodyBuilder::dynamic().translation(Vector::new(x, 0.0)),
                DemCollider::new(disk(0.5), 1.0).body_type(t),
            )
            .unwrap();
        }
        dem.evaluate(&w.bodies).unwrap();
        dem.force(0usize).unwrap().force.x
    };
    let default = force_between(1, 1);
    assert!((default - -1e4 * 0.02).abs() < 1e-9, "{default}");
    assert_eq!(force_between(1, 3), default);
    assert_eq!(force_between(2, 3), default, "not type 2's");
    assert!((force_between(2, 2) - -5e4 * 0.02).abs() < 1e-9);
    let mut dem = stage(0.0, 0.0);
    assert!(matches!(
        dem.set_pair_coeff(
            0,
            1,
            PairCoeff {
                k_n: 1.0,
                k_na: 0.0
            }
        ),
        Err(DemError::Coeff(_))
    ));
    assert!(dem
        .set_pair_coeff(
            1,
            2,
            PairCoeff {
                k_n: -1.0,
                k_na: 0.0
            }
        )
        .is_err());
}

/// A parry shape and the rounded polygon it should become: vertices, radius, centroid.
type ShapeCase = (SharedShape, Vec<[f64; 2]>, f64, [f64; 2]);

/// Grains from the shapes Rapier users have: each parry shape converts to its rounded
/// polygon, re-centred on its centroid; the conversion back (`collider_shape`) gives the same
/// polygon; unsupported shapes are typed errors.
#[test]
fn grains_from_parry_shapes() {
    let v = |x: f64, y: f64| Vector::new(x, y);
    // (shape, expected vertices, rounded radius, centroid)
    let cases: Vec<ShapeCase> = vec![
        (SharedShape::ball(0.4), vec![[0.0, 0.0]], 0.4, [0.0, 0.0]),
        (
            SharedShape::cuboid(0.5, 0.25),
            vec![[-0.5, -0.25], [0.5, -0.25], [0.5, 0.25], [-0.5, 0.25]],
            0.0,
            [0.0, 0.0],
        ),
        (
            SharedShape::round_cuboid(0.5, 0.25, 0.1),
            vec![[-0.5, -0.25], [0.5, -0.25], [0.5, 0.25], [-0.5, 0.25]],
            0.1,
            [0.0, 0.0],
        ),
        (
            SharedShape::capsule(v(1.0, 1.0), v(2.0, 1.0), 0.2),
            vec![[-0.5, 0.0], [0.5, 0.0]],
            0.2,
            [1.5, 1.0],
        ),
        (
            SharedShape::segment(v(-1.0, 0.0), v(1.0, 2.0)),
            vec![[-1.0, -1.0], [1.0, 1.0]],
            0.0,
            [0.0, 1.0],
        ),
        (
            SharedShape::convex_polyline(vec![v(0.0, 0.0), v(3.0, 0.0), v(0.0, 3.0)]).unwrap(),
            vec![[-1.0, -1.0], [2.0, -1.0], [-1.0, 2.0]],
            0.0,
            [1.0, 1.0],
        ),
        (
            SharedShape::round_convex_polyline(vec![v(0.0, 0.0), v(3.0, 0.0), v(0.0, 3.0)], 0.05)
                .unwrap(),
            vec![[-1.0, -1.0], [2.0, -1.0], [-1.0, 2.0]],
            0.05,
            [1.0, 1.0],
        ),
        (
            SharedShape::triangle(v(0.0, 0.0), v(3.0, 0.0), v(0.0, 3.0)),
            vec![[-1.0, -1.0], [2.0, -1.0], [-1.0, 2.0]],
            0.0,
            [1.0, 1.0],
        ),
    ];
    for (shape, vertices, rounded, centroid) in cases {
        let g = DemCollider::from_shape(&shape, 2.0).unwrap();
        let name = format!("{:?}", shape.shape_type());
        assert_eq!(g.shape.vertices.len(), vertices.len(), "{name}");
        for (p, q) in g.shape.vertices.iter().zip(&vertices) {
            assert!(
                (p.x - q[0]).abs() < 1e-12 && (p.y - q[1]).abs() < 1e-12,
                "{name}: {p:?} vs {q:?}"
            );
        }
        assert_eq!(g.shape.rounded_radius, rounded, "{name}");
        assert!(
            (g.centroid.x - centroid[0]).abs() < 1e-12
                && (g.centroid.y - centroid[1]).abs() < 1e-12,
            "{name}"
        );
        assert_eq!((g.mass, g.body_type), (2.0, 1));
        // Back through the one conversion: the same polygon.
        let again = DemCollider::from_shape(&collider_shape(&g.shape).unwrap(), 2.0).unwrap();
        assert_eq!(again.shape.vertices, g.shape.vertices, "{name}");
        assert_eq!(again.shape.rounded_radius, g.shape.rounded_radius);
        assert_eq!(again.centroid.norm(), 0.0);
    }
    for unsupported in [
        SharedShape::halfspace(Vector::Y),
        SharedShape::compound(vec![(Pose::IDENTITY, SharedShape::ball(1.0))]),
    ] {
        assert!(matches!(
            DemCollider::from_shape(&unsupported, 1.0),
            Err(DemError::UnsupportedShape(_))
        ));
    }
    // A 2,000-gon keeps every vertex through the conversion (parry's default constructor
    // would drop nearly collinear ones).
    let many = RoundedPolygon::regular(2000, 1.0, 0.01).unwrap();
    let back = DemCollider::from_shape(&collider_shape(&many).unwrap(), 1.0).unwrap();
    assert_eq!(back.shape.vertices.len(), 2000);
}

/// A grain made from a parry shape steps exactly as the same rounded polygon given directly.
#[test]
fn a_grain_from_a_parry_shape_steps_as_the_polygon() {
    let run = |grain: DemCollider| {
        let mut w = World::new(1e-3, Vector::new(0.0, -10.0));
        let mut dem = stage(20.0, 1.0);
        w.wall(&mut dem, 10.0, 0.5, Vector::new(0.0, -0.25));
        let h = dem
            .insert_body(
                &mut w.bodies,
                &mut w.colliders,
                RigidBodyBuilder::dynamic()
                    .translation(Vector::new(0.1, 0.6))
                    .rotation(0.3),
                grain,
            )
            .unwrap();
        for _ in 0..500 {
            w.step(&mut dem).unwrap();
        }
        dem.evaluate(&w.bodies).unwrap();
        dem.state(h, &w.bodies, w.gravity, w.params.dt).unwrap()
    };
    let from_parry =
        run(DemCollider::from_shape(&SharedShape::round_cuboid(0.4, 0.2, 0.05), 1.5).unwrap());
    let direct = run(DemCollider::new(
        RoundedPolygon::rectangle(0.8, 0.4, 0.05).unwrap(),
        1.5,
    ));
    assert_eq!(from_parry, direct);
    assert!(from_parry.center.y < 0.5, "it landed");
}
