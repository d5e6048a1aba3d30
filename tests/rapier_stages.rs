//! The Rapier plugin over a run: friction springs that survive grains poured in and taken
//! out, several stages in one world, and the events of DEM pairs. Plugin only.
#![cfg(feature = "f64")]

#[path = "common/rapier_world.rs"]
mod rapier_world;

use std::sync::Mutex;

use rapier2d_f64::prelude::*;
use rapier_dem::kernel::{PairCoeff, RoundedPolygon};
use rapier_dem::rapier::f64::{DemCollider, DemEvent, DemHandle, DemStage};
use rapier_dem::rapier::DemSettings;
use rapier_world::{stage, World};

fn disk(r: f64) -> RoundedPolygon {
    RoundedPolygon::disk(r).unwrap()
}

/// Five squares (two layers) on a floor tilted by 0.3 rad, below the friction angle
/// (tan 0.3 = 0.31 < mu = 0.5): without friction they would slide down.
fn pyramid(w: &mut World, dem: &mut DemStage) -> Vec<DemHandle> {
    let theta: f64 = 0.3;
    let (t, n) = (
        Vector::new(theta.cos(), theta.sin()),
        Vector::new(-theta.sin(), theta.cos()),
    );
    dem.insert_body(
        &mut w.bodies,
        &mut w.colliders,
        RigidBodyBuilder::fixed().rotation(theta),
        DemCollider::new(RoundedPolygon::rectangle(20.0, 0.5, 0.05).unwrap(), 1.0),
    )
    .unwrap();
    let square = RoundedPolygon::rectangle(0.8, 0.8, 0.05).unwrap();
    let mut pile = vec![];
    // Surfaces 0.001 apart: the squares settle onto the floor and each other.
    for (layer, along) in [(0.0, -1.0), (0.0, 0.0), (0.0, 1.0), (1.0, -0.5), (1.0, 0.5)] {
        let at = n * (0.3 + 0.451 + 0.902 * layer) + t * (along * 0.902);
        pile.push(
            dem.insert_body(
                &mut w.bodies,
                &mut w.colliders,
                RigidBodyBuilder::dynamic().translation(at).rotation(theta),
                DemCollider::new(square.clone(), 1.0),
            )
            .unwrap(),
        );
    }
    pile
}

/// Grains poured in and taken out far from a pile resting by static friction (one
/// registered before the pile, so that the pile's indices shift down when it goes) change
/// nothing in the pile: every pile grain stays within 1e-12 of the run without them, and the
/// pile's springs equal that run's at every step (none reset). A coefficient change of
/// another type pair midway keeps them too.
#[test]
fn springs_survive_grains_added_and_removed_out_of_reach() {
    let steps = 3000;
    let run = |pour: bool| {
        let mut w = World::new(1e-3, Vector::new(0.0, -10.0));
        let mut dem = stage(20.0, 0.0);
        let early = w.grain(&mut dem, disk(0.4), 1.0, Vector::new(-40.0, 5.0));
        let pile = pyramid(&mut w, &mut dem);
        let mut poured = vec![];
        let mut springs = vec![];
        for n in 0..steps {
            if pour {
                if n % 100 == 50 && n < 1500 {
                    let x = 30.0 + 2.0 * poured.len() as f64;
                    poured.push(w.grain(&mut dem, disk(0.4), 1.0, Vector::new(x, 5.0)));
                }
                if n == 1000 {
                    // Another type pair's coefficients: the pile's springs stay.
                    dem.set_pair_coeff(
                        2,
                        2,
                        PairCoeff {
                            k_n: 5e3,
                            k_na: 1.0,
                        },
                    )
                    .unwrap();
                }
                if n == 1200 {
                    w.remove_grain(&mut dem, early.body).unwrap();
                }
                if n == 1800 || n == 2400 {
                    let h: DemHandle = poured.remove(0);
                    dem.unregister(&mut w.bodies, &mut w.colliders, h).unwrap();
                }
            }
            w.step(&mut dem).unwrap();
            springs.push(dem.springs().springs().to_vec());
        }
        dem.evaluate(&w.bodies).unwrap();
        let states: Vec<_> = pile
            .iter()
            .map(|&h| dem.state(h, &w.bodies, w.gravity, w.params.dt).unwrap())
            .collect();
        (states, springs, dem.len())
    };
    let (alone, springs_alone, n_alone) = run(false);
    let (with, springs_with, n_with) = run(true);
    assert_eq!(n_alone, 7);
    assert_eq!(
        n_with,
        1 + 5 + 15 - 2,
        "the floor, the pile, 15 poured, 2 of them unregistered"
    );
    let mut worst = 0.0f64;
    for (a, b) in alone.iter().zip(&with) {
        worst = worst
            .max((a.center - b.center).norm())
            .max((a.velocity - b.velocity).norm())
            .max((a.theta - b.theta).abs());
    }
    let mut spring_diff = 0.0f64;
    for (n, (a, b)) in springs_alone.iter().zip(&springs_with).enumerate() {
        assert_eq!(a.len(), b.len(), "step {n}: spring count");
        for (s, t) in a.iter().zip(b) {
            assert_eq!((s.ids, s.shift), (t.ids, t.shift), "step {n}");
            spring_diff = spring_diff.max((s.xi - t.xi).norm());
        }
    }
    let held = springs_alone.last().unwrap().len();
    let speed = alone.iter().map(|s| s.velocity.norm()).fold(0.0, f64::max);
    eprintln!("pile vs pile with pouring: state {worst:.2e}, springs {spring_diff:.2e}; {held} springs hold it, largest speed {speed:.2e}");
    assert!(held >= 7, "the pile's contacts hold springs ({held})");
    assert!(speed < 1e-2, "the pile rests ({speed})");
    assert!(
        worst <= 1e-12 && spring_diff <= 1e-12,
        "{worst:e} {spring_diff:e}"
    );
}

/// Two stages in one world, each with its own collision bit: each stage's grains interact
/// by its law; a grain of one stage and a grain of the other meet as ordinary Rapier
/// colliders (Rapier's rigid contact, through the chained hooks), and with the same bit
/// they would not meet at all.
#[test]
fn two_stages_meet_through_rapier_contacts() {
    let settle = |same_bit: bool| {
        let mut w = World::new(1e-3, Vector::new(0.0, -10.0));
        let mut a = stage(20.0, 0.0);
        let mut b = stage(20.0, 0.0);
        b.set_settings(DemSettings {
            dem_group: Some(if same_bit { 31 } else { 30 }),
            ..DemSettings::default()
        })
        .unwrap();
        // Stage b: a floor and a disk on it. Stage a: a disk dropped on b's disk.
        w.wall(&mut b, 10.0, 0.5, Vector::new(0.0, -0.25));
        let lower = w.grain(&mut b, disk(0.5), 1.0, Vector::new(0.0, 0.55));
        let upper = w.grain(&mut a, disk(0.5), 1.0, Vector::new(0.0, 1.8));
        for _ in 0..3000 {
            a.prepare_step(&mut w.bodies, w.gravity).unwrap();
            b.prepare_step(&mut w.bodies, w.gravity).unwrap();
            let b_hooks = b.hooks();
            let hooks = a.hooks_with(&b_hooks);
            w.pipeline.step(
                w.gravity,
                &w.params,
                &mut w.islands,
                &mut w.broad_phase,
                &mut w.narrow_phase,
                &mut w.bodies,
                &mut w.colliders,
                &mut w.impulse_joints,
                &mut w.multibody_joints,
                &mut w.soft_bodies,
                &mut w.ccd,
                &hooks,
                &(),
            );
            a.finish_step(&mut w.bodies, w.params.dt).unwrap();
            b.finish_step(&mut w.bodies, w.params.dt).unwrap();
        }
        a.evaluate(&w.bodies).unwrap();
        let dem_on_upper = a.force(upper).unwrap().force;
        let y = |h: DemHandle| w.bodies[h.body].translation().y;
        (y(upper), y(lower), dem_on_upper)
    };
    let (upper, lower, f) = settle(false);
    eprintln!("two stages: upper disk at {upper:.6}, lower at {lower:.6}");
    // Rapier's contact holds the upper disk on the lower one (rigid: within its allowed
    // penetration of a few hundredths), with no DEM force from the other stage.
    assert!((upper - lower - 1.0).abs() < 5e-3, "{upper} {lower}");
    // The lower disk carries both weights on the DEM floor: overlap 2·m·g/k_n.
    assert!((lower - (0.55 - 2e-3)).abs() < 2e-6, "{lower}");
    assert_eq!(f, Vector::ZERO, "stage a has no pair with b's grains");
    // The same bit: both are DEM grains to Rapier's groups, so no Rapier contact, and neither
    // stage sees the other's grain: the upper disk falls through.
    let (upper, lower, _) = settle(true);
    assert!(upper < lower - 0.5, "{upper} {lower}");
}

/// Collects what Rapier's pipeline and the stage hand to the user's event handler.
#[derive(Default)]
struct Recorder(Mutex<Vec<CollisionEvent>>);

impl EventHandler for Recorder {
    fn handle_collision_event(
        &self,
        _bodies: &RigidBodySet,
        _colliders: &ColliderSet,
        event: CollisionEvent,
        _pair: Option<&ContactPair>,
    ) {
        self.0.lock().unwrap().push(event);
    }
    fn handle_contact_force_event(
        &self,
        _dt: f64,
        _bodies: &RigidBodySet,
        _colliders: &ColliderSet,
        _pair: &ContactPair,
        _magnitude: f64,
    ) {
    }
    fn handle_soft_body_tear_event(&self, _soft: &SoftBodySet, _event: &SoftBodyTearEvent) {}
}

/// A disk dropped on a DEM floor bounces off it and lands again: the user's event handler
/// gets Started, Stopped, Started for the pair; force events pass the threshold while it
/// rests, `started` on the first step above it only; removing the disk ends the pair with the
/// `REMOVED` flag. Without `ActiveEvents` on either collider there are none.
#[test]
fn dem_pairs_produce_contact_events() {
    let mut w = World::new(1e-3, Vector::new(0.0, -10.0));
    // Damped to a restitution of about 0.7: a few bounces.
    let mut dem = stage(20.0, 0.0);
    let floor = w.wall(&mut dem, 10.0, 0.5, Vector::new(0.0, -0.25));
    let ball = dem
        .insert_body(
            &mut w.bodies,
            &mut w.colliders,
            RigidBodyBuilder::dynamic().translation(Vector::new(0.0, 1.0)),
            DemCollider::new(disk(0.5), 1.0),
        )
        .unwrap();
    let quiet = w.grain(&mut dem, disk(0.5), 1.0, Vector::new(5.0, 0.6));
    let co = &mut w.colliders[ball.collider];
    co.set_active_events(ActiveEvents::COLLISION_EVENTS | ActiveEvents::CONTACT_FORCE_EVENTS);
    // Half the weight of the resting disk (10): crossed at each landing, and held at rest.
    co.set_contact_force_event_threshold(5.0);
    let handler = Recorder::default();
    // The force event of each step, if any.
    let mut forces: Vec<Option<(f64, bool)>> = vec![];
    for _ in 0..4000 {
        w.step_with(&mut dem, &handler).unwrap();
        let mut this = None;
        for e in dem.events() {
            if let DemEvent::Force {
                pair,
                total_force_magnitude,
                started,
                ..
            } = *e
            {
                assert_eq!((pair.body1, pair.body2), (floor.body, ball.body));
                assert!(this.is_none(), "one force event per pair and step");
                this = Some((total_force_magnitude, started));
            }
        }
        forces.push(this);
    }
    let got = handler.0.lock().unwrap().clone();
    let kinds: Vec<&str> = got
        .iter()
        .map(|e| match e {
            CollisionEvent::Started(a, b, _) => {
                assert_eq!((*a, *b), (floor.collider, ball.collider));
                "started"
            }
            CollisionEvent::Stopped(..) => "stopped",
        })
        .collect();
    eprintln!(
        "events: {kinds:?}; {} force events",
        forces.iter().flatten().count()
    );
    assert!(kinds.len() >= 3, "it bounces and lands again: {kinds:?}");
    assert!(kinds.iter().step_by(2).all(|k| *k == "started"));
    assert!(kinds.iter().skip(1).step_by(2).all(|k| *k == "stopped"));
    // `started` exactly when the step before had no force event; above the threshold only.
    for (n, f) in forces.iter().enumerate() {
        if let Some((m, started)) = *f {
            assert!(m > 5.0, "step {n}: {m}");
            assert_eq!(started, n == 0 || forces[n - 1].is_none(), "step {n}");
        }
    }
    // At rest: an event every step, its force the disk's weight.
    for f in &forces[3500..] {
        let (m, started) = f.expect("resting above the threshold");
        assert!(!started && (m - 10.0).abs() < 1e-6, "{m}");
    }
    let landings = forces
        .iter()
        .filter(|f| f.is_some_and(|(_, started)| started))
        .count();
    assert!(landings >= 2, "{landings}");
    // The quiet disk rests on the floor too, but neither of its colliders asked for events.
    assert!(got
        .iter()
        .all(|e| e.collider1() != quiet.collider && e.collider2() != quiet.collider));
    // Removal ends the pair.
    handler.0.lock().unwrap().clear();
    w.remove_grain(&mut dem, ball.body).unwrap();
    w.step_with(&mut dem, &handler).unwrap();
    let got = handler.0.lock().unwrap().clone();
    assert_eq!(got.len(), 1, "{got:?}");
    assert!(got[0].stopped() && got[0].removed(), "{got:?}");
}
