//! Fuzzing of the Rapier stage API (plugin only: runs in the `--no-default-features --features
//! f64` build too): sequences of calls as a Rapier user makes them, on a world of up to a few
//! dozen bodies.
//!
//! Each case is a stage (any law, style and coefficients, valid or not, checked or not) and up
//! to 40 operations: `insert_body` (disks, rods, rectangles, regular polygons, hand-made
//! `RoundedPolygon`s that skip every check; any mass and inertia, zero, negative, NaN and
//! infinite included; fixed, kinematic, dynamic, locked axes, a wrong angle), ordinary Rapier
//! bodies with or without a massive collider, `attach`, `register_collider` (parry shapes
//! through `DemCollider::from_shape`, or a grain that does not match), `remove_body`,
//! `unregister` (by body, collider, `DemHandle` or index), a grain's body removed from Rapier
//! behind the stage's back, `set_pair_coeff`, `set_settings`, `set_friction_history`,
//! `set_periodic_box`, user forces, velocity kicks and teleports (some huge), body-type
//! changes, steps (`step`, or by hand with `prepare_step`/`finish_step`) with any dt and
//! gravity, and queries (`evaluate`, `state`, `force`, `energies`, `contacts`, `events`).
//!
//! Invariants: no panic (each case runs under `catch_unwind`), no hang (each case runs on its
//! own thread, which must answer within [`CASE_LIMIT`]), a refused registration changes neither
//! the sets nor the stage, a step that returns `Ok` leaves every grain's state and force
//! finite, a query that returns `Ok` gives finite numbers, and every error is a typed
//! `DemError` with a message.

#![cfg(feature = "f64")]

#[path = "common/fuzz_loop.rs"]
mod fuzz_loop;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use fuzz_loop::{ACCEPTED, REFUSED};
use nalgebra::Vector2;
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::TestCaseError;
use rapier2d_f64::math::Rotation;
use rapier2d_f64::prelude::*;
use rapier_dem::kernel::{
    CoeffTable, FrictionHistory, Model, PairCoeff, PairStyle, PeriodicBox, RoundedPolygon,
};
use rapier_dem::rapier::f64::{dem_integration_parameters, DemCollider, DemHandle, DemStage};
use rapier_dem::rapier::{DemError, DemRotation, DemSettings};

/// How long one case may take (cases take milliseconds).
const CASE_LIMIT: Duration = Duration::from_secs(30);

/// A float: mostly in `lo..hi`, sometimes a special value.
fn num(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        12 => lo..hi,
        1 => prop::sample::select(&[
            0.0, -0.0, -1.0, 1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e308, -1e308,
            1e-308, 5e-324, 1e30, -1e30, 1e-30, 1e39, 3.5e38, f64::MAX, f64::MIN_POSITIVE,
        ][..]),
    ]
}

/// A DEM shape.
#[derive(Debug, Clone)]
enum Shape {
    Disk(f64),
    Rod(f64, f64),
    Rect(f64, f64, f64),
    Regular(usize, f64, f64),
    /// A `RoundedPolygon` made by hand: no check at all (vertices, rounding, enclosing radius).
    Raw(Vec<(f64, f64)>, f64, f64),
}

fn shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        4 => num(0.05, 0.8).prop_map(Shape::Disk),
        2 => (num(0.1, 1.5), num(0.02, 0.3)).prop_map(|(l, r)| Shape::Rod(l, r)),
        3 => (num(0.1, 1.5), num(0.1, 1.5), num(0.0, 0.2)).prop_map(|(w, h, r)| Shape::Rect(w, h, r)),
        3 => (0usize..10, num(0.1, 0.8), num(0.0, 0.2)).prop_map(|(n, c, r)| Shape::Regular(n, c, r)),
        1 => (prop::collection::vec((num(-1.0, 1.0), num(-1.0, 1.0)), 0..6), num(0.0, 0.3), num(0.0, 2.0))
            .prop_map(|(v, r, e)| Shape::Raw(v, r, e)),
    ]
}

impl Shape {
    fn polygon(&self) -> Option<RoundedPolygon> {
        match self {
            Shape::Disk(r) => RoundedPolygon::disk(*r).ok(),
            Shape::Rod(l, r) => RoundedPolygon::rod(*l, *r).ok(),
            Shape::Rect(w, h, r) => RoundedPolygon::rectangle(*w, *h, *r).ok(),
            Shape::Regular(n, c, r) => RoundedPolygon::regular(*n, *c, *r).ok(),
            Shape::Raw(v, r, e) => Some(RoundedPolygon {
                vertices: v.iter().map(|&(x, y)| Vector2::new(x, y)).collect(),
                rounded_radius: *r,
                enclosing_radius: *e,
            }),
        }
    }
}

/// A parry shape for `register_collider`.
#[derive(Debug, Clone)]
enum Parry {
    Ball(f64),
    Cuboid(f64, f64),
    RoundCuboid(f64, f64, f64),
    Capsule(f64, f64),
    Segment(f64),
    Triangle(f64),
    Polyline(Vec<(f64, f64)>),
    HalfSpace,
}

fn parry() -> impl Strategy<Value = Parry> {
    prop_oneof![
        num(0.05, 0.8).prop_map(Parry::Ball),
        (num(0.05, 0.8), num(0.05, 0.8)).prop_map(|(a, b)| Parry::Cuboid(a, b)),
        (num(0.05, 0.8), num(0.05, 0.8), num(0.0, 0.2))
            .prop_map(|(a, b, r)| Parry::RoundCuboid(a, b, r)),
        (num(0.1, 1.0), num(0.02, 0.3)).prop_map(|(l, r)| Parry::Capsule(l, r)),
        num(0.1, 1.0).prop_map(Parry::Segment),
        num(0.1, 1.0).prop_map(Parry::Triangle),
        prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 0..7).prop_map(Parry::Polyline),
        Just(Parry::HalfSpace),
    ]
}

impl Parry {
    /// Dimensions Rapier accepts for a collider of the user's: finite, positive (a border
    /// radius >= 0) and below 1e6.
    fn sane(&self) -> bool {
        let ok = |v: f64| v.is_finite() && v > 0.0 && v < 1e6;
        match self {
            Parry::Ball(r) | Parry::Segment(r) | Parry::Triangle(r) => ok(*r),
            Parry::Cuboid(a, b) => ok(*a) && ok(*b),
            Parry::RoundCuboid(a, b, r) => ok(*a) && ok(*b) && (*r == 0.0 || ok(*r)),
            Parry::Capsule(l, r) => ok(*l) && ok(*r),
            Parry::Polyline(_) | Parry::HalfSpace => true,
        }
    }

    fn shared(&self) -> Option<SharedShape> {
        let v = Vector::new;
        Some(match self {
            Parry::Ball(r) => SharedShape::ball(*r),
            Parry::Cuboid(a, b) => SharedShape::cuboid(*a, *b),
            Parry::RoundCuboid(a, b, r) => SharedShape::round_cuboid(*a, *b, *r),
            Parry::Capsule(l, r) => SharedShape::capsule(v(-0.5 * l, 0.0), v(0.5 * l, 0.1), *r),
            Parry::Segment(l) => SharedShape::segment(v(-0.5 * l, 0.0), v(0.5 * l, 0.2)),
            Parry::Triangle(s) => SharedShape::triangle(v(0.0, 0.0), v(*s, 0.0), v(0.0, *s)),
            Parry::Polyline(p) => {
                SharedShape::convex_polyline(p.iter().map(|&(x, y)| v(x, y)).collect())?
            }
            Parry::HalfSpace => SharedShape::halfspace(Vector::Y),
        })
    }
}

/// Friction history: k_t of `pair_coeff * *` and per type pair overrides.
type HistorySpec = (Option<f64>, Vec<((u32, u32), f64)>);

/// One call a user makes.
#[derive(Debug, Clone)]
enum Op {
    Insert {
        shape: Shape,
        mass: f64,
        izz: Option<f64>,
        ty: u32,
        at: (f64, f64),
        vel: (f64, f64),
        angvel: f64,
        rot: f64,
        angle: Option<f64>,
        kind: u8,
        locked: bool,
    },
    Plain {
        at: (f64, f64),
        ball: Option<(f64, f64)>,
        fixed: bool,
    },
    Attach {
        target: Index,
        shape: Shape,
        mass: f64,
        izz: Option<f64>,
    },
    Register {
        target: Index,
        parry: Parry,
        mass: f64,
        mismatch: Option<Shape>,
    },
    Remove {
        target: Index,
        key: u8,
    },
    Unregister {
        target: Index,
        key: u8,
    },
    RemoveBehindBack {
        target: Index,
    },
    PairCoeff {
        i: u32,
        j: u32,
        k_n: f64,
        k_na: f64,
    },
    Settings {
        rapier_rotation: bool,
        skin: Option<f64>,
        record: bool,
        threads: usize,
        group: Option<u8>,
    },
    History(Option<HistorySpec>),
    Periodic(Option<(f64, f64, f64, f64, bool, bool, bool)>),
    Force {
        target: Index,
        f: (f64, f64),
        t: f64,
    },
    Kick {
        target: Index,
        v: (f64, f64),
        w: f64,
    },
    Teleport {
        target: Index,
        at: (f64, f64),
        rot: Option<f64>,
    },
    BodyType {
        target: Index,
        kind: u8,
    },
    Step {
        n: u8,
        dt: f64,
        gravity: (f64, f64),
        by_hand: bool,
    },
    Query {
        target: Index,
    },
}

fn type_num() -> impl Strategy<Value = u32> {
    prop_oneof![8 => 1u32..4, 1 => Just(0u32), 1 => Just(u32::MAX), 1 => any::<u32>()]
}

fn op() -> impl Strategy<Value = Op> {
    let pos = || (num(-3.0, 3.0), num(-3.0, 3.0));
    prop_oneof![
        10 => (
            shape(),
            num(0.1, 5.0),
            prop::option::weighted(0.2, num(0.01, 2.0)),
            type_num(),
            pos(),
            (num(-2.0, 2.0), num(-2.0, 2.0)),
            num(-3.0, 3.0),
            num(-3.0, 3.0),
            prop::option::weighted(0.2, num(-3.0, 3.0)),
            prop_oneof![6 => Just(0u8), 2 => Just(1u8), 1 => Just(2u8), 1 => Just(3u8)],
            prop::bool::weighted(0.05),
        )
            .prop_map(|(shape, mass, izz, ty, at, vel, angvel, rot, angle, kind, locked)| Op::Insert {
                shape, mass, izz, ty, at, vel, angvel, rot, angle, kind, locked,
            }),
        2 => (pos(), prop::option::of((num(0.05, 0.5), num(0.0, 2.0))), any::<bool>())
            .prop_map(|(at, ball, fixed)| Op::Plain { at, ball, fixed }),
        2 => (any::<Index>(), shape(), num(0.1, 5.0), prop::option::weighted(0.2, num(0.01, 2.0)))
            .prop_map(|(target, shape, mass, izz)| Op::Attach { target, shape, mass, izz }),
        2 => (any::<Index>(), parry(), num(0.1, 5.0), prop::option::weighted(0.2, shape()))
            .prop_map(|(target, parry, mass, mismatch)| Op::Register { target, parry, mass, mismatch }),
        2 => (any::<Index>(), 0u8..4).prop_map(|(target, key)| Op::Remove { target, key }),
        2 => (any::<Index>(), 0u8..4).prop_map(|(target, key)| Op::Unregister { target, key }),
        1 => any::<Index>().prop_map(|target| Op::RemoveBehindBack { target }),
        2 => (type_num(), type_num(), num(1.0, 1e5), num(0.0, 50.0))
            .prop_map(|(i, j, k_n, k_na)| Op::PairCoeff { i, j, k_n, k_na }),
        1 => (
            any::<bool>(),
            prop::option::weighted(0.3, num(0.0, 1.0)),
            any::<bool>(),
            0usize..4,
            prop_oneof![3 => Just(Some(31u8)), 1 => Just(None), 1 => (0u8..40).prop_map(Some)],
        )
            .prop_map(|(rapier_rotation, skin, record, threads, group)| Op::Settings {
                rapier_rotation, skin, record, threads, group,
            }),
        1 => prop::option::of((
            prop::option::of(num(0.0, 1e4)),
            prop::collection::vec(((type_num(), type_num()), num(0.0, 1e4)), 0..3),
        ))
        .prop_map(Op::History),
        1 => prop::option::of((num(1.0, 8.0), num(1.0, 8.0), num(-4.0, 0.0), num(-4.0, 0.0), any::<bool>(), any::<bool>(), any::<bool>()))
            .prop_map(Op::Periodic),
        2 => (any::<Index>(), (num(-50.0, 50.0), num(-50.0, 50.0)), num(-10.0, 10.0))
            .prop_map(|(target, f, t)| Op::Force { target, f, t }),
        2 => (any::<Index>(), (num(-5.0, 5.0), num(-5.0, 5.0)), num(-5.0, 5.0))
            .prop_map(|(target, v, w)| Op::Kick { target, v, w }),
        1 => (any::<Index>(), pos(), prop::option::of(num(-7.0, 7.0)))
            .prop_map(|(target, at, rot)| Op::Teleport { target, at, rot }),
        1 => (any::<Index>(), 0u8..4).prop_map(|(target, kind)| Op::BodyType { target, kind }),
        8 => (
            1u8..20,
            prop_oneof![8 => num(1e-4, 5e-3), 1 => num(-1.0, 1.0)],
            prop_oneof![4 => Just((0.0, -9.81)), 2 => (num(-20.0, 20.0), num(-20.0, 20.0))],
            prop::bool::weighted(0.3),
        )
            .prop_map(|(n, dt, gravity, by_hand)| Op::Step { n, dt, gravity, by_hand }),
        3 => any::<Index>().prop_map(|target| Op::Query { target }),
    ]
}

/// The stage a case starts with.
#[derive(Debug, Clone)]
struct StageSpec {
    model: u8,
    style: [f64; 5],
    coeff: [f64; 2],
    checked: bool,
    history: bool,
}

fn stage_spec() -> impl Strategy<Value = StageSpec> {
    (
        0u8..3,
        (
            num(0.0, 10.0),
            num(0.0, 10.0),
            num(0.0, 1.0),
            num(0.05, 2.0),
            num(0.0, 0.2),
        ),
        (num(10.0, 1e5), num(0.0, 50.0)),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(model, s, c, checked, history)| StageSpec {
            model,
            style: [s.0, s.1, s.2, s.3, s.4],
            coeff: [c.0, c.1],
            checked,
            history,
        })
}

#[derive(Debug, Clone)]
struct Case {
    stage: StageSpec,
    ops: Vec<Op>,
}

fn case() -> impl Strategy<Value = Case> {
    (stage_spec(), prop::collection::vec(op(), 1..40)).prop_map(|(stage, ops)| Case { stage, ops })
}

/// The world of a case.
struct World {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    pipeline: PhysicsPipeline,
    /// Every body handle ever made (some removed since).
    handles: Vec<RigidBodyHandle>,
    /// The grains' handles ever registered (some gone since).
    grains: Vec<DemHandle>,
    /// Colliders of ordinary bodies (candidates for `register_collider`).
    plain_colliders: Vec<ColliderHandle>,
    gravity: Vector,
    dt: f64,
}

fn fin2(v: Vector) -> bool {
    v.x.is_finite() && v.y.is_finite()
}

/// Fails unless `r` is `Ok`, or an error with a message.
fn typed<T>(r: &Result<T, DemError>) -> Result<(), String> {
    match r {
        Ok(_) => {
            ACCEPTED.fetch_add(1, Ordering::Relaxed);
            Ok(())
        }
        Err(e) => {
            REFUSED.fetch_add(1, Ordering::Relaxed);
            if e.to_string().is_empty() {
                Err(format!("an error without a message: {e:?}"))
            } else {
                Ok(())
            }
        }
    }
}

impl World {
    fn new() -> Self {
        Self {
            bodies: RigidBodySet::new(),
            colliders: ColliderSet::new(),
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            pipeline: PhysicsPipeline::new(),
            handles: vec![],
            grains: vec![],
            plain_colliders: vec![],
            gravity: Vector::new(0.0, -9.81),
            dt: 1e-3,
        }
    }

    fn sizes(&self, dem: &DemStage) -> (usize, usize, usize) {
        (self.bodies.len(), self.colliders.len(), dem.len())
    }

    /// Every registered grain whose body is in the set has a finite state and force.
    fn check_finite(&self, dem: &DemStage, after: &str) -> Result<(), String> {
        for (k, h) in dem.handles().enumerate() {
            let Some(rb) = self.bodies.get(h.body) else {
                continue;
            };
            // (A fixed grain's velocities are not used: the law takes them as zero.)
            let ok = fin2(rb.translation())
                && rb.rotation().angle().is_finite()
                && (rb.is_fixed() || (fin2(rb.linvel()) && rb.angvel().is_finite()));
            if !ok {
                return Err(format!(
                    "{after}: grain {k} has a non-finite state: {:?} {:?} {:?} {}",
                    rb.translation(),
                    rb.rotation(),
                    rb.linvel(),
                    rb.angvel()
                ));
            }
        }
        if let Some(f) = dem.forces() {
            if !f.force.iter().all(|v| v.x.is_finite() && v.y.is_finite())
                || !f.torque.iter().all(|t| t.is_finite())
                || !f.energy.is_finite()
            {
                return Err(format!("{after}: a non-finite force or energy"));
            }
        }
        let (w_ja, w_diss) = dem.work();
        if !(w_ja.is_finite() && w_diss.is_finite()) {
            return Err(format!("{after}: non-finite work tallies {w_ja} {w_diss}"));
        }
        Ok(())
    }

    fn pick_grain(&self, i: &Index) -> Option<DemHandle> {
        (!self.grains.is_empty()).then(|| self.grains[i.index(self.grains.len())])
    }

    /// The rigid body of a picked grain, if the set still holds it.
    fn grain_body_mut(&mut self, i: &Index) -> Option<&mut RigidBody> {
        let h = self.pick_grain(i)?;
        self.bodies.get_mut(h.body)
    }

    fn pick_body(&self, i: &Index) -> Option<RigidBodyHandle> {
        (!self.handles.is_empty()).then(|| self.handles[i.index(self.handles.len())])
    }

    fn dem_collider(shape: &Shape, mass: f64, izz: Option<f64>) -> Option<DemCollider> {
        let poly = shape.polygon()?;
        let mut g = DemCollider::new(poly, mass);
        g.izz = izz;
        Some(g)
    }

    fn run(&mut self, dem: &mut DemStage, op: &Op) -> Result<(), String> {
        match op {
            Op::Insert {
                shape,
                mass,
                izz,
                ty,
                at,
                vel,
                angvel,
                rot,
                angle,
                kind,
                locked,
            } => {
                let Some(mut g) = Self::dem_collider(shape, *mass, *izz) else {
                    return Ok(());
                };
                g.body_type = *ty;
                g.angle = *angle;
                let builder = match kind {
                    0 => RigidBodyBuilder::dynamic(),
                    1 => RigidBodyBuilder::fixed(),
                    2 => RigidBodyBuilder::kinematic_position_based(),
                    _ => RigidBodyBuilder::kinematic_velocity_based(),
                };
                let mut builder = builder
                    .translation(Vector::new(at.0, at.1))
                    .rotation(*rot)
                    .linvel(Vector::new(vel.0, vel.1))
                    .angvel(*angvel);
                if *locked {
                    builder = builder.lock_rotations();
                }
                let before = self.sizes(dem);
                let r = dem.insert_body(&mut self.bodies, &mut self.colliders, builder, g);
                typed(&r)?;
                match r {
                    Ok(h) => {
                        self.handles.push(h.body);
                        self.grains.push(h);
                    }
                    Err(e) if self.sizes(dem) != before => {
                        return Err(format!(
                            "a refused insert_body ({e}) changed the sets or the stage"
                        ));
                    }
                    Err(_) => {}
                }
            }
            Op::Plain { at, ball, fixed } => {
                let b = if *fixed {
                    RigidBodyBuilder::fixed()
                } else {
                    RigidBodyBuilder::dynamic()
                };
                let h = self.bodies.insert(b.translation(Vector::new(at.0, at.1)));
                self.handles.push(h);
                if let Some((r, density)) = ball {
                    if r.is_finite() && *r > 0.0 && density.is_finite() && *density >= 0.0 {
                        let c = self.colliders.insert_with_parent(
                            ColliderBuilder::ball(*r).density(*density),
                            h,
                            &mut self.bodies,
                        );
                        self.plain_colliders.push(c);
                    }
                }
            }
            Op::Attach {
                target,
                shape,
                mass,
                izz,
            } => {
                let Some(body) = self.pick_body(target) else {
                    return Ok(());
                };
                let Some(g) = Self::dem_collider(shape, *mass, *izz) else {
                    return Ok(());
                };
                let before = self.sizes(dem);
                let r = dem.attach(&mut self.bodies, &mut self.colliders, body, g);
                typed(&r)?;
                match r {
                    Ok(h) => self.grains.push(h),
                    Err(e) if self.sizes(dem) != before => {
                        return Err(format!(
                            "a refused attach ({e}) changed the sets or the stage"
                        ));
                    }
                    Err(_) => {}
                }
            }
            Op::Register {
                target,
                parry,
                mass,
                mismatch,
            } => {
                let Some(shared) = parry.shared() else {
                    return Ok(());
                };
                let from = DemCollider::from_shape(&shared, *mass);
                typed(&from)?;
                if !parry.sane() {
                    // Rapier itself panics on such a collider of the user's (a negative border
                    // radius, ...): only the conversion is the plugin's.
                    return Ok(());
                }
                // A new collider on a body (ordinary or not), or an existing ordinary one.
                let collider = if self.plain_colliders.is_empty() || target.index(2) == 0 {
                    let Some(body) = self.pick_body(target) else {
                        return Ok(());
                    };
                    if !self.bodies.contains(body) {
                        return Ok(());
                    }
                    let c = self.colliders.insert_with_parent(
                        ColliderBuilder::new(shared.clone()).density(0.0),
                        body,
                        &mut self.bodies,
                    );
                    self.plain_colliders.push(c);
                    c
                } else {
                    self.plain_colliders[target.index(self.plain_colliders.len())]
                };
                let grain = match mismatch {
                    Some(s) => Self::dem_collider(s, *mass, None),
                    None => from.ok(),
                };
                let Some(grain) = grain else { return Ok(()) };
                let before = self.sizes(dem);
                let r =
                    dem.register_collider(&mut self.bodies, &mut self.colliders, collider, grain);
                typed(&r)?;
                match r {
                    Ok(h) => self.grains.push(h),
                    Err(e) if self.sizes(dem) != before => {
                        return Err(format!(
                            "a refused register_collider ({e}) changed the sets or the stage"
                        ));
                    }
                    Err(_) => {}
                }
            }
            Op::Remove { target, key } => {
                let Some(h) = self.pick_grain(target) else {
                    return Ok(());
                };
                let w = self;
                macro_rules! remove {
                    ($k:expr) => {
                        dem.remove_body(
                            $k,
                            &mut w.bodies,
                            &mut w.islands,
                            &mut w.colliders,
                            &mut w.impulse_joints,
                            &mut w.multibody_joints,
                            &mut w.soft_bodies,
                        )
                        .map(|_| ())
                    };
                }
                let r = match key {
                    0 => remove!(h),
                    1 => remove!(h.body),
                    2 => remove!(h.collider),
                    _ => remove!(target.index(dem.len() + 1)),
                };
                typed(&r)?;
            }
            Op::Unregister { target, key } => {
                let Some(h) = self.pick_grain(target) else {
                    return Ok(());
                };
                let (b, c) = (&mut self.bodies, &mut self.colliders);
                let r = match key {
                    0 => dem.unregister(b, c, h),
                    1 => dem.unregister(b, c, h.body),
                    2 => dem.unregister(b, c, h.collider),
                    _ => dem.unregister(b, c, target.index(dem.len() + 1)),
                };
                typed(&r)?;
            }
            Op::RemoveBehindBack { target } => {
                let Some(h) = self.pick_grain(target) else {
                    return Ok(());
                };
                self.bodies.remove(
                    h.body,
                    &mut self.islands,
                    &mut self.colliders,
                    &mut self.impulse_joints,
                    &mut self.multibody_joints,
                    &mut self.soft_bodies,
                    true,
                );
            }
            Op::PairCoeff { i, j, k_n, k_na } => {
                let r = dem.set_pair_coeff(
                    *i,
                    *j,
                    PairCoeff {
                        k_n: *k_n,
                        k_na: *k_na,
                    },
                );
                typed(&r)?;
            }
            Op::Settings {
                rapier_rotation,
                skin,
                record,
                threads,
                group,
            } => {
                let old = *dem.settings();
                let s = DemSettings {
                    rotation: if *rapier_rotation {
                        DemRotation::Rapier
                    } else {
                        DemRotation::Richardson
                    },
                    verlet_skin: *skin,
                    record_contacts: *record,
                    threads: *threads,
                    dem_group: *group,
                };
                let r = dem.set_settings(s);
                typed(&r)?;
                if r.is_err() && *dem.settings() != old {
                    return Err("a refused set_settings changed the settings".into());
                }
            }
            Op::History(h) => {
                let h = h.as_ref().map(|(k_t, per_type)| FrictionHistory {
                    k_t: *k_t,
                    per_type: per_type.clone(),
                });
                let r = dem.set_friction_history(h);
                typed(&r)?;
            }
            Op::Periodic(p) => match p {
                None => dem.set_periodic_box(None),
                Some((lx, ly, x0, y0, px, py, checked)) => {
                    let (lo, hi) = (Vector2::new(*x0, *y0), Vector2::new(x0 + lx, y0 + ly));
                    if *checked {
                        match PeriodicBox::new(lo, hi, [*px, *py]) {
                            Ok(b) => dem.set_periodic_box(Some(b)),
                            Err(e) => {
                                if e.to_string().is_empty() {
                                    return Err("a box error without a message".into());
                                }
                            }
                        }
                    } else {
                        // The fields are public: a box nobody checked.
                        dem.set_periodic_box(Some(PeriodicBox {
                            lo,
                            hi,
                            periodic: [*px, *py],
                        }));
                    }
                }
            },
            Op::Force { target, f, t } => {
                if let Some(rb) = self.grain_body_mut(target) {
                    rb.add_force(Vector::new(f.0, f.1), true);
                    rb.add_torque(*t, true);
                }
            }
            Op::Kick { target, v, w } => {
                if let Some(rb) = self.grain_body_mut(target) {
                    rb.set_linvel(Vector::new(v.0, v.1), true);
                    rb.set_angvel(*w, true);
                }
            }
            Op::Teleport { target, at, rot } => {
                if let Some(rb) = self.grain_body_mut(target) {
                    rb.set_translation(Vector::new(at.0, at.1), true);
                    if let Some(a) = rot {
                        rb.set_rotation(Rotation::new(*a), true);
                    }
                }
            }
            Op::BodyType { target, kind } => {
                if let Some(rb) = self.grain_body_mut(target) {
                    let t = match kind {
                        0 => RigidBodyType::Dynamic,
                        1 => RigidBodyType::Fixed,
                        2 => RigidBodyType::KinematicPositionBased,
                        _ => RigidBodyType::KinematicVelocityBased,
                    };
                    rb.set_body_type(t, true);
                }
            }
            Op::Step {
                n,
                dt,
                gravity,
                by_hand,
            } => {
                self.dt = *dt;
                self.gravity = Vector::new(gravity.0, gravity.1);
                let params = dem_integration_parameters(*dt);
                for s in 0..*n {
                    let r = if *by_hand {
                        dem.prepare_step(&mut self.bodies, self.gravity)
                            .and_then(|()| {
                                // Rapier's own step is only sound with a valid dt.
                                if dt.is_finite() && *dt > 0.0 {
                                    let hooks = dem.hooks();
                                    self.pipeline.step(
                                        self.gravity,
                                        &params,
                                        &mut self.islands,
                                        &mut self.broad_phase,
                                        &mut self.narrow_phase,
                                        &mut self.bodies,
                                        &mut self.colliders,
                                        &mut self.impulse_joints,
                                        &mut self.multibody_joints,
                                        &mut self.soft_bodies,
                                        &mut self.ccd,
                                        &hooks,
                                        &(),
                                    );
                                }
                                dem.finish_step(&mut self.bodies, *dt)
                            })
                    } else {
                        dem.step(
                            &mut self.pipeline,
                            self.gravity,
                            &params,
                            &mut self.islands,
                            &mut self.broad_phase,
                            &mut self.narrow_phase,
                            &mut self.bodies,
                            &mut self.colliders,
                            &mut self.impulse_joints,
                            &mut self.multibody_joints,
                            &mut self.soft_bodies,
                            &mut self.ccd,
                            &(),
                            &(),
                        )
                    };
                    typed(&r)?;
                    if r.is_err() {
                        break;
                    }
                    self.check_finite(dem, &format!("step {s} of {op:?}"))?;
                }
            }
            Op::Query { target } => {
                let r = dem.evaluate(&self.bodies);
                typed(&r)?;
                if r.is_ok() {
                    self.check_finite(dem, "evaluate")?;
                    for c in dem.contacts() {
                        if !(fin2(c.normal_force)
                            && fin2(c.tangential_force)
                            && fin2(c.normal)
                            && fin2(c.point))
                        {
                            return Err(format!("a non-finite contact: {c:?}"));
                        }
                    }
                    let _ = dem.events().len();
                }
                if let Some(h) = self.pick_grain(target) {
                    let s = dem.state(h, &self.bodies, self.gravity, self.dt);
                    typed(&s)?;
                    if let Ok(s) = s {
                        if !(s.center.x.is_finite()
                            && s.center.y.is_finite()
                            && s.theta.is_finite()
                            && s.velocity.x.is_finite()
                            && s.velocity.y.is_finite()
                            && s.omega.is_finite())
                        {
                            return Err(format!("state Ok but not finite: {s:?}"));
                        }
                    }
                    let f = dem.force(h);
                    typed(&f)?;
                    if let Ok(f) = f {
                        if !(fin2(f.force) && f.torque.is_finite()) {
                            return Err(format!("force Ok but not finite: {f:?}"));
                        }
                    }
                }
                let e = dem.energies(&self.bodies, self.gravity, self.dt);
                typed(&e)?;
                if let Ok(e) = e {
                    if !(e.pair.is_finite()
                        && e.translational.is_finite()
                        && e.rotational.is_finite())
                    {
                        return Err(format!("energies Ok but not finite: {e:?}"));
                    }
                }
            }
        }
        Ok(())
    }
}

fn make_stage(s: &StageSpec) -> Option<DemStage> {
    let model = [Model::Fraige, Model::LammpsDevelop, Model::Lammps2025][s.model as usize % 3];
    let style = PairStyle {
        c_n: s.style[0],
        c_t: s.style[1],
        mu: s.style[2],
        delta_ua: s.style[3],
        cutoff: s.style[4],
    };
    let coeff = PairCoeff {
        k_n: s.coeff[0],
        k_na: s.coeff[1],
    };
    let mut dem = if s.checked {
        let r = DemStage::try_with_table(
            model,
            style,
            CoeffTable::new(1, coeff),
            DemSettings::default(),
        );
        typed(&r).ok()?;
        r.ok()?
    } else {
        // Unchecked: the first evaluation refuses bad parameters.
        DemStage::with_table(
            model,
            style,
            CoeffTable::new(1, coeff),
            DemSettings::default(),
        )
    };
    if s.history {
        let _ = dem.set_friction_history(Some(FrictionHistory::default()));
    }
    Some(dem)
}

/// Runs a case: `Err` on a broken invariant (or a panic, with its message). `at` is the
/// operation running (for the report of a hang).
fn run_case(case: &Case, at: &AtomicUsize) -> Result<(), String> {
    let Some(mut dem) = make_stage(&case.stage) else {
        return Ok(());
    };
    let mut w = World::new();
    for (k, op) in case.ops.iter().enumerate() {
        at.store(k, Ordering::Relaxed);
        let r = catch_unwind(AssertUnwindSafe(|| w.run(&mut dem, op)));
        match r {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(format!("op {k}: {e}")),
            Err(p) => {
                let msg = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                return Err(format!("op {k} ({op:?}) panicked: {msg}"));
            }
        }
    }
    Ok(())
}

/// Runs a case on its own thread; a case that does not answer within [`CASE_LIMIT`] is a
/// hang: the case is printed and the process exits (its thread cannot be stopped).
fn watched(case: Case) -> Result<(), TestCaseError> {
    let (tx, rx) = std::sync::mpsc::channel();
    let c = case.clone();
    let at = Arc::new(AtomicUsize::new(0));
    let at2 = at.clone();
    std::thread::Builder::new()
        .name("fuzz-case".into())
        .spawn(move || {
            let _ = tx.send(run_case(&c, &at2));
        })
        .unwrap();
    match rx.recv_timeout(CASE_LIMIT) {
        Ok(r) => r.map_err(TestCaseError::fail),
        Err(_) => {
            let k = at.load(Ordering::Relaxed);
            let text = format!("hung in op {k}: {:?}\n{case:#?}", case.ops[k]);
            let file = fuzz_loop::failure_dir().join("fuzz_stage-hang.txt");
            let _ = std::fs::write(&file, &text);
            eprintln!("fuzz_stage: a case did not finish in {CASE_LIMIT:?} (hang; written to {}):\n{text}", file.display());
            if std::env::var_os("RAPIER_DEM_FUZZ_HANG_WAIT").is_some() {
                // Time to attach a debugger to the hung thread (`gdb -p PID`).
                eprintln!(
                    "fuzz_stage: waiting (RAPIER_DEM_FUZZ_HANG_WAIT), pid {}",
                    std::process::id()
                );
                std::thread::sleep(Duration::from_secs(3600));
            }
            std::process::exit(3);
        }
    }
}

#[test]
fn fuzz_stage_api_sequences() {
    // The cases' panics are caught and reported with their case; keep their messages (and
    // proptest's shrinking attempts) off stderr.
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if std::thread::current().name() != Some("fuzz-case") {
            default(info)
        }
    }));
    let n = fuzz_loop::fuzz("fuzz_stage", case(), 64, |c| format!("{c:#?}"), watched);
    assert!(n > 0);
}
