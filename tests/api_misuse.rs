//! Misuse of the public API returns a typed error saying what and where, never a panic:
//! mismatched lengths, bad time steps, coefficients outside the ranges of
//! `docs/scene-format.md` (zeros valid where it says >= 0), friction-history parameters, bad
//! shapes and bodies, out-of-range indices — for the kernel (`Simulation`, `ForceField`,
//! `CoeffTable`, `FrictionHistory`, `RoundedPolygon`, `Body`) and the Rapier stage.
//!
//! Each case is a small program; the unchecked constructors (`Simulation::new`,
//! `ForceField::new`) keep their signatures and document what they do with bad input, their
//! checked twins (`try_new`) are exercised here.

use nalgebra::Vector2;
use rapier_dem::kernel::{
    Body, BodyError, BodyState, CoeffError, CoeffTable, ForceField, FrictionHistory, HistoryError,
    KernelError, Model, PairCoeff, PairStyle, ParamError, Pose, RotationRule, RoundedPolygon,
    ShapeError, Simulation, Twist,
};

fn style() -> PairStyle {
    PairStyle {
        c_n: 0.1,
        c_t: 0.1,
        mu: 0.1,
        delta_ua: 0.5,
        cutoff: 0.1,
    }
}

fn coeff() -> PairCoeff {
    PairCoeff {
        k_n: 100.0,
        k_na: 2.0,
    }
}

fn square() -> Body {
    Body::new(RoundedPolygon::rectangle(1.0, 1.0, 0.1).unwrap(), 1.0).unwrap()
}

fn bodies() -> Vec<Body> {
    vec![square(), square()]
}

fn states() -> Vec<BodyState> {
    vec![
        BodyState::at(Vector2::new(0.0, 0.0), 0.0),
        BodyState::at(Vector2::new(1.15, 0.1), 0.2),
    ]
}

fn field(model: Model) -> ForceField {
    let thetas: Vec<f64> = states().iter().map(|s| s.theta).collect();
    ForceField::try_new(
        model,
        style(),
        CoeffTable::new(1, coeff()),
        &bodies(),
        &thetas,
        0.1,
    )
    .unwrap()
}

fn try_field(style: PairStyle, coeffs: CoeffTable) -> Result<ForceField, KernelError> {
    ForceField::try_new(Model::Fraige, style, coeffs, &bodies(), &[0.0, 0.2], 0.1)
}

fn param_name(e: &KernelError) -> &'static str {
    match e {
        KernelError::Param(ParamError { name, .. }) => name,
        other => panic!("expected KernelError::Param, got {other:?}"),
    }
}

#[test]
fn simulation_checks_lengths_time_step_and_states() {
    let sim = |b: Vec<Body>, s: &[BodyState], f: ForceField, dt: f64, g: Vector2<f64>| {
        Simulation::try_new(b, s, f, dt, g, RotationRule::Richardson)
    };
    let g = Vector2::new(0.0, -1.0);
    assert!(sim(bodies(), &states(), field(Model::Fraige), 1e-3, g).is_ok());
    // fewer (or more) states than bodies
    let e = sim(bodies(), &states()[..1], field(Model::Fraige), 1e-3, g).unwrap_err();
    assert_eq!(
        e,
        KernelError::Length {
            what: "states",
            expected: 2,
            got: 1
        }
    );
    let three = [states(), vec![BodyState::default()]].concat();
    let e = sim(bodies(), &three, field(Model::Fraige), 1e-3, g).unwrap_err();
    assert!(matches!(
        e,
        KernelError::Length {
            what: "states",
            expected: 2,
            got: 3
        }
    ));
    // a force field built for other bodies
    let one = ForceField::try_new(
        Model::Fraige,
        style(),
        CoeffTable::new(1, coeff()),
        &[square()],
        &[0.0],
        0.1,
    )
    .unwrap();
    let e = sim(bodies(), &states(), one, 1e-3, g).unwrap_err();
    assert!(matches!(
        e,
        KernelError::Length {
            what: "force field bodies",
            expected: 2,
            got: 1
        }
    ));
    // dt must be finite and > 0
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let e = sim(bodies(), &states(), field(Model::Fraige), dt, g).unwrap_err();
        assert!(matches!(e, KernelError::TimeStep(_)), "dt {dt}: {e:?}");
    }
    // gravity and the states must be finite
    let e = sim(
        bodies(),
        &states(),
        field(Model::Fraige),
        1e-3,
        Vector2::new(f64::NAN, 0.0),
    )
    .unwrap_err();
    assert_eq!(param_name(&e), "gravity");
    let mut bad = states();
    bad[1].velocity.y = f64::INFINITY;
    let e = sim(bodies(), &bad, field(Model::Fraige), 1e-3, g).unwrap_err();
    assert_eq!(
        e,
        KernelError::State {
            index: 1,
            source: BodyError::NonFinite("velocity")
        }
    );
    // bodies with fields set by hand
    let mut b = bodies();
    b[1].mass = -1.0;
    let e = sim(b, &states(), field(Model::Fraige), 1e-3, g).unwrap_err();
    assert_eq!(
        e,
        KernelError::Body {
            index: 1,
            source: BodyError::BadMass(-1.0)
        }
    );
    let mut b = bodies();
    b[0].body_type = 0;
    let e = sim(b, &states(), field(Model::Fraige), 1e-3, g).unwrap_err();
    assert!(matches!(
        e,
        KernelError::Body {
            index: 0,
            source: BodyError::BadType(0)
        }
    ));
    // the time step of a running simulation
    let mut s = sim(bodies(), &states(), field(Model::Fraige), 1e-3, g).unwrap();
    assert!(matches!(s.set_dt(-1.0), Err(KernelError::TimeStep(_))));
    assert_eq!(s.dt, 1e-3);
    assert!(s.set_dt(2e-3).is_ok());
    assert_eq!(s.try_state(2), Err(KernelError::Index { index: 2, len: 2 }));
    assert!(s.try_state(1).is_ok());
}

#[test]
fn simulation_new_panics_with_the_reason() {
    // The unchecked constructor keeps its signature and panics (documented) with the error.
    let r = std::panic::catch_unwind(|| {
        Simulation::new(
            bodies(),
            &states()[..1],
            field(Model::Fraige),
            1e-3,
            Vector2::zeros(),
            RotationRule::Richardson,
        )
    });
    let msg = r.err().and_then(|p| p.downcast_ref::<String>().cloned());
    assert!(
        msg.as_deref()
            .is_some_and(|m| m.contains("states") && m.contains("2")),
        "{msg:?}"
    );
}

#[test]
fn force_field_checks_style_coefficients_bodies_and_lengths() {
    // Zeros are valid where the scene format says >= 0.
    let zeros = PairStyle {
        c_n: 0.0,
        c_t: 0.0,
        mu: 0.0,
        delta_ua: 0.5,
        cutoff: 0.0,
    };
    let k0 = CoeffTable::new(
        1,
        PairCoeff {
            k_n: 1.0,
            k_na: 0.0,
        },
    );
    assert!(try_field(zeros, k0).is_ok());
    for (bad, name) in [
        (
            PairStyle {
                c_n: -1.0,
                ..style()
            },
            "c_n",
        ),
        (
            PairStyle {
                c_t: f64::NAN,
                ..style()
            },
            "c_t",
        ),
        (
            PairStyle {
                mu: -0.1,
                ..style()
            },
            "mu",
        ),
        (
            PairStyle {
                delta_ua: 0.0,
                ..style()
            },
            "delta_ua",
        ),
        (
            PairStyle {
                cutoff: f64::INFINITY,
                ..style()
            },
            "cutoff",
        ),
    ] {
        let e = try_field(bad, CoeffTable::new(1, coeff())).unwrap_err();
        assert_eq!(param_name(&e), name);
    }
    let e = try_field(
        style(),
        CoeffTable::new(
            1,
            PairCoeff {
                k_n: 0.0,
                k_na: 0.0,
            },
        ),
    )
    .unwrap_err();
    assert!(matches!(
        e,
        KernelError::Coeff(CoeffError::Default(ParamError { name: "k_n", .. }))
    ));
    let e = try_field(
        style(),
        CoeffTable::new(
            1,
            PairCoeff {
                k_n: 1.0,
                k_na: -1.0,
            },
        ),
    )
    .unwrap_err();
    assert!(matches!(
        e,
        KernelError::Coeff(CoeffError::Default(ParamError { name: "k_na", .. }))
    ));
    // reference angles: one per body, finite
    let f = |thetas: &[f64], skin: f64, b: &[Body]| {
        ForceField::try_new(
            Model::Lammps2025,
            style(),
            CoeffTable::new(1, coeff()),
            b,
            thetas,
            skin,
        )
    };
    let e = f(&[0.0], 0.1, &bodies()).unwrap_err();
    assert!(matches!(
        e,
        KernelError::Length {
            what: "reference angles",
            expected: 2,
            got: 1
        }
    ));
    let e = f(&[0.0, f64::NAN], 0.1, &bodies()).unwrap_err();
    assert_eq!(
        e,
        KernelError::NotFinite {
            what: "reference angle",
            index: 1
        }
    );
    for skin in [-0.1, f64::NAN] {
        assert!(matches!(
            f(&[0.0, 0.0], skin, &bodies()),
            Err(KernelError::Skin(_))
        ));
    }
    // a shape whose public fields were set by hand
    let mut b = bodies();
    b[1].shape.vertices.clear();
    let e = f(&[0.0, 0.0], 0.1, &b).unwrap_err();
    assert_eq!(
        e,
        KernelError::Body {
            index: 1,
            source: BodyError::Shape(ShapeError::Empty)
        }
    );
    // compute with the wrong number of poses or twists
    let mut ff = field(Model::Lammps2025);
    let poses = [
        Pose::at(Vector2::zeros()),
        Pose::at(Vector2::new(1.15, 0.1)),
    ];
    let twists = [Twist::default(); 2];
    assert!(ff.try_compute(&poses, &twists).is_ok());
    let e = ff.try_compute(&poses[..1], &twists).unwrap_err();
    assert_eq!(
        e,
        KernelError::Length {
            what: "poses",
            expected: 2,
            got: 1
        }
    );
    let e = ff.try_compute(&poses, &[Twist::default(); 3]).unwrap_err();
    assert!(matches!(
        e,
        KernelError::Length {
            what: "twists",
            expected: 2,
            got: 3
        }
    ));
}

#[test]
fn friction_history_parameters() {
    let h = |k_t: Option<f64>, per_type: Vec<((u32, u32), f64)>| FrictionHistory { k_t, per_type };
    // k_t finite and >= 0; 0 is a valid stiffness in itself (the LAMMPS-develop law's)
    assert!(h(Some(0.0), vec![((1, 2), 0.0)]).validate().is_ok());
    assert!(h(None, vec![]).validate().is_ok());
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        let e = h(Some(bad), vec![]).validate().unwrap_err();
        assert!(
            matches!(e, HistoryError::BadStiffness { types: None, .. }),
            "{e:?}"
        );
        let e = h(None, vec![((1, 1), 5.0), ((2, 3), bad)])
            .validate()
            .unwrap_err();
        assert!(
            matches!(
                e,
                HistoryError::BadStiffness {
                    types: Some((2, 3)),
                    ..
                }
            ),
            "{e:?}"
        );
    }
    let e = h(None, vec![((0, 3), 5.0)]).validate().unwrap_err();
    assert_eq!(
        e,
        HistoryError::ZeroType {
            index: 0,
            types: (0, 3)
        }
    );
    // k_t = 0 is valid for every law (the spring never pulls): nothing divides by it.
    let mut ff = field(Model::Fraige);
    assert!(ff
        .set_history(Some(h(Some(0.0), vec![((1, 1), 0.0)])))
        .is_ok());
    assert!(ff.set_history(Some(h(Some(-1.0), vec![]))).is_err());
    assert_eq!(
        ff.history.as_ref().unwrap().k_t,
        Some(0.0),
        "a refused history is not installed"
    );
    assert!(ff.set_history(Some(h(Some(30.0), vec![]))).is_ok());
    // The LAMMPS 2025 law has no history: any valid one is accepted (and ignored).
    assert!(field(Model::Lammps2025)
        .set_history(Some(h(Some(0.0), vec![])))
        .is_ok());
    // A history assigned to the public field directly is checked by Simulation::try_new.
    let mut ff = field(Model::Fraige);
    ff.history = Some(h(Some(-2.0), vec![]));
    let e = Simulation::try_new(
        bodies(),
        &states(),
        ff,
        1e-3,
        Vector2::zeros(),
        RotationRule::Richardson,
    )
    .unwrap_err();
    assert!(matches!(
        e,
        KernelError::History(HistoryError::BadStiffness { .. })
    ));
}

#[test]
fn coefficient_tables() {
    let d = coeff();
    assert!(matches!(
        CoeffTable::try_new(
            1,
            PairCoeff {
                k_n: -1.0,
                k_na: 0.0
            }
        ),
        Err(CoeffError::Default(_))
    ));
    let mut t = CoeffTable::try_new(3, d).unwrap();
    assert_eq!(t.try_set(0, 1, d), Err(CoeffError::ZeroType { i: 0, j: 1 }));
    assert_eq!(
        t.try_set(2, 4, d),
        Err(CoeffError::UnknownType {
            i: 2,
            j: 4,
            ntypes: 3
        })
    );
    let e = t
        .try_set(
            1,
            2,
            PairCoeff {
                k_n: f64::NAN,
                k_na: 0.0,
            },
        )
        .unwrap_err();
    assert!(matches!(
        e,
        CoeffError::Value {
            i: 1,
            j: 2,
            source: ParamError { name: "k_n", .. }
        }
    ));
    // k_na = 0 is valid
    assert!(t
        .try_set(
            1,
            2,
            PairCoeff {
                k_n: 5.0,
                k_na: 0.0
            }
        )
        .is_ok());
    assert!(!t.set(0, 0, d));
    // no allocation follows the declared type count
    let mut huge = CoeffTable::new(usize::MAX, d);
    assert!(huge.try_set(u32::MAX, u32::MAX, d).is_ok());
    assert!(huge.memory_bytes() < 1024);
}

#[test]
fn shapes_and_bodies() {
    let v = Vector2::new;
    assert_eq!(RoundedPolygon::regular(0, 1.0, 0.1), Err(ShapeError::Empty));
    assert!(matches!(
        RoundedPolygon::regular(1, 1.0, 0.1),
        Err(ShapeError::DiskOffCentre(..))
    ));
    assert!(RoundedPolygon::regular(2, 1.0, 0.1).is_ok());
    assert!(matches!(
        RoundedPolygon::rectangle(0.0, 0.0, 0.1),
        Err(ShapeError::RepeatedVertex(..))
    ));
    assert!(matches!(
        RoundedPolygon::rectangle(f64::NAN, 1.0, 0.1),
        Err(ShapeError::NonFiniteVertex(0))
    ));
    assert!(matches!(
        RoundedPolygon::disk(f64::INFINITY),
        Err(ShapeError::BadRoundedRadius(_))
    ));
    // a zero rounded radius is valid (>= 0)
    assert!(RoundedPolygon::rectangle(1.0, 1.0, 0.0).is_ok());
    // public fields set by hand are caught by validate
    let mut s = RoundedPolygon::rectangle(1.0, 1.0, 0.1).unwrap();
    assert!(s.validate().is_ok());
    s.enclosing_radius = 5.0;
    assert!(matches!(
        s.validate(),
        Err(ShapeError::BadEnclosingRadius { .. })
    ));
    let mut s = RoundedPolygon::rectangle(1.0, 1.0, 0.1).unwrap();
    s.vertices[2] = v(-0.1, -0.1);
    assert!(matches!(s.validate(), Err(ShapeError::NotConvex(_))));
    let sq = RoundedPolygon::rectangle(1.0, 1.0, 0.1).unwrap();
    assert_eq!(Body::new(sq.clone(), 0.0), Err(BodyError::BadMass(0.0)));
    assert!(matches!(
        Body::new(sq.clone(), 1.0)
            .unwrap()
            .with_izz(f64::NAN)
            .validate(),
        Err(BodyError::BadInertia(_))
    ));
    assert_eq!(
        Body::new(sq.clone(), 1.0).unwrap().with_type(0).validate(),
        Err(BodyError::BadType(0))
    );
    let mut b = Body::new(sq, 1.0).unwrap();
    b.shape.rounded_radius = -1.0;
    assert_eq!(
        b.validate(),
        Err(BodyError::Shape(ShapeError::BadRoundedRadius(-1.0)))
    );
    // a disk of radius 0 has no default inertia
    assert!(matches!(
        Body::new(RoundedPolygon::disk(0.0).unwrap(), 1.0),
        Err(BodyError::BadInertia(_))
    ));
}

#[cfg(feature = "f64")]
mod stage {
    use super::*;
    use rapier2d_f64::prelude::*;
    use rapier_dem::rapier::f64::{dem_integration_parameters, DemCollider, DemStage};
    use rapier_dem::rapier::{DemError, DemSettings};

    struct World {
        bodies: RigidBodySet,
        colliders: ColliderSet,
        pipeline: PhysicsPipeline,
        islands: IslandManager,
        broad: BroadPhaseBvh,
        narrow: NarrowPhase,
        joints: ImpulseJointSet,
        multibody: MultibodyJointSet,
        soft: SoftBodySet,
        ccd: CCDSolver,
    }

    fn world() -> World {
        World {
            bodies: RigidBodySet::new(),
            colliders: ColliderSet::new(),
            pipeline: PhysicsPipeline::new(),
            islands: IslandManager::new(),
            broad: BroadPhaseBvh::new(),
            narrow: NarrowPhase::new(),
            joints: ImpulseJointSet::new(),
            multibody: MultibodyJointSet::new(),
            soft: SoftBodySet::new(),
            ccd: CCDSolver::new(),
        }
    }

    fn step(dem: &mut DemStage, w: &mut World, dt: f64, gravity: Vector) -> Result<(), DemError> {
        dem.step(
            &mut w.pipeline,
            gravity,
            &dem_integration_parameters(dt),
            &mut w.islands,
            &mut w.broad,
            &mut w.narrow,
            &mut w.bodies,
            &mut w.colliders,
            &mut w.joints,
            &mut w.multibody,
            &mut w.soft,
            &mut w.ccd,
            &(),
            &(),
        )
    }

    fn grains(dem: &mut DemStage, w: &mut World) {
        for x in [0.0, 1.15] {
            dem.insert_body(
                &mut w.bodies,
                &mut w.colliders,
                RigidBodyBuilder::dynamic().translation(Vector::new(x, 0.0)),
                DemCollider::new(RoundedPolygon::rectangle(1.0, 1.0, 0.1).unwrap(), 1.0),
            )
            .unwrap();
        }
    }

    #[test]
    fn stage_constructors_check_their_parameters() {
        let t = |s: PairStyle, c: CoeffTable, settings: DemSettings| {
            DemStage::try_with_table(Model::Fraige, s, c, settings)
        };
        let ok = t(style(), CoeffTable::new(1, coeff()), DemSettings::default());
        assert!(ok.is_ok());
        let e = t(
            PairStyle {
                mu: -1.0,
                ..style()
            },
            CoeffTable::new(1, coeff()),
            DemSettings::default(),
        )
        .unwrap_err();
        assert!(matches!(e, DemError::Param(ParamError { name: "mu", .. })));
        let e = t(
            style(),
            CoeffTable::new(
                1,
                PairCoeff {
                    k_n: 0.0,
                    k_na: 0.0,
                },
            ),
            DemSettings::default(),
        )
        .unwrap_err();
        assert!(matches!(e, DemError::Coeff(CoeffError::Default(_))));
        let settings = DemSettings {
            verlet_skin: Some(-1.0),
            ..DemSettings::default()
        };
        let e = t(style(), CoeffTable::new(1, coeff()), settings).unwrap_err();
        assert!(matches!(
            e,
            DemError::Param(ParamError {
                name: "verlet_skin",
                ..
            })
        ));
        let settings = DemSettings {
            dem_group: Some(40),
            ..DemSettings::default()
        };
        let e = t(style(), CoeffTable::new(1, coeff()), settings).unwrap_err();
        assert_eq!(e, DemError::BadGroup(40));
        // The unchecked constructor: the first step reports the bad parameter.
        let mut dem = DemStage::with_table(
            Model::Fraige,
            PairStyle {
                delta_ua: -1.0,
                ..style()
            },
            CoeffTable::new(1, coeff()),
            DemSettings::default(),
        );
        let mut w = world();
        grains(&mut dem, &mut w);
        let e = step(&mut dem, &mut w, 1e-3, Vector::ZERO).unwrap_err();
        assert!(
            matches!(
                e,
                DemError::Param(ParamError {
                    name: "delta_ua",
                    ..
                })
            ),
            "{e:?}"
        );
        // a bad skin given through set_settings is refused at once, changing nothing
        let mut dem = DemStage::new(style(), coeff()).unwrap();
        let mut w = world();
        grains(&mut dem, &mut w);
        let e = dem
            .set_settings(DemSettings {
                verlet_skin: Some(f64::NAN),
                ..DemSettings::default()
            })
            .unwrap_err();
        assert_eq!(*dem.settings(), DemSettings::default());
        assert!(step(&mut dem, &mut w, 1e-3, Vector::ZERO).is_ok());
        assert!(
            matches!(
                e,
                DemError::Param(ParamError {
                    name: "verlet_skin",
                    ..
                })
            ),
            "{e:?}"
        );
    }

    #[test]
    fn stage_setters_return_typed_errors() {
        let mut dem = DemStage::new(style(), coeff()).unwrap();
        assert_eq!(
            dem.set_pair_coeff(0, 1, coeff()),
            Err(DemError::Coeff(CoeffError::ZeroType { i: 0, j: 1 }))
        );
        let e = dem
            .set_pair_coeff(
                1,
                2,
                PairCoeff {
                    k_n: 1.0,
                    k_na: -2.0,
                },
            )
            .unwrap_err();
        assert!(matches!(
            e,
            DemError::Coeff(CoeffError::Value { i: 1, j: 2, .. })
        ));
        assert_eq!(dem.set_pair_coeff(u32::MAX, 7, coeff()), Ok(()));
        let h = |k_t| FrictionHistory {
            k_t: Some(k_t),
            per_type: vec![],
        };
        let e = dem.set_friction_history(Some(h(-1.0))).unwrap_err();
        assert!(matches!(
            e,
            DemError::History(HistoryError::BadStiffness { .. })
        ));
        assert_eq!(dem.set_friction_history(Some(h(0.0))), Ok(()));
        assert_eq!(dem.set_friction_history(Some(h(20.0))), Ok(()));
        assert_eq!(dem.set_friction_history(None), Ok(()));
        let mut lammps = DemStage::with_model(Model::Lammps2025, style(), coeff()).unwrap();
        assert_eq!(lammps.set_friction_history(Some(h(0.0))), Ok(()));
    }

    #[test]
    fn stage_steps_and_states_check_their_arguments() {
        let mut dem = DemStage::new(style(), coeff()).unwrap();
        let mut w = world();
        grains(&mut dem, &mut w);
        for dt in [0.0, -1e-3, f64::NAN] {
            assert!(matches!(
                step(&mut dem, &mut w, dt, Vector::ZERO),
                Err(DemError::BadTimeStep(_))
            ));
        }
        let e = step(&mut dem, &mut w, 1e-3, Vector::new(0.0, f64::NAN)).unwrap_err();
        assert!(
            matches!(
                e,
                DemError::Param(ParamError {
                    name: "gravity",
                    ..
                })
            ),
            "{e:?}"
        );
        step(&mut dem, &mut w, 1e-3, Vector::ZERO).unwrap();
        dem.evaluate(&w.bodies).unwrap();
        assert_eq!(
            dem.state(2, &w.bodies, Vector::ZERO, 1e-3),
            Err(DemError::UnknownIndex(2))
        );
        assert!(matches!(
            dem.state(0, &w.bodies, Vector::ZERO, f64::NAN),
            Err(DemError::BadTimeStep(_))
        ));
        assert!(dem.state(1, &w.bodies, Vector::ZERO, 1e-3).is_ok());
        assert!(matches!(
            dem.energies(&w.bodies, Vector::ZERO, -1.0),
            Err(DemError::BadTimeStep(_))
        ));
        dem.prepare_step(&mut w.bodies, Vector::ZERO).unwrap();
        assert!(matches!(
            dem.finish_step(&mut w.bodies, f64::INFINITY),
            Err(DemError::BadTimeStep(_))
        ));
        // bad grains are refused before anything is inserted
        let n = w.bodies.len();
        let sq = RoundedPolygon::rectangle(1.0, 1.0, 0.1).unwrap();
        for (grain, what) in [
            (DemCollider::new(sq.clone(), f64::NAN), "mass"),
            (DemCollider::new(sq.clone(), 1.0).izz(-1.0), "izz"),
            (DemCollider::new(sq.clone(), 1.0).body_type(0), "type"),
        ] {
            let e = dem
                .insert_body(
                    &mut w.bodies,
                    &mut w.colliders,
                    RigidBodyBuilder::dynamic(),
                    grain,
                )
                .unwrap_err();
            assert!(matches!(e, DemError::Body(_)), "{what}: {e:?}");
        }
        let e = dem
            .insert_body(
                &mut w.bodies,
                &mut w.colliders,
                RigidBodyBuilder::dynamic().linvel(Vector::new(f64::NAN, 0.0)),
                DemCollider::new(sq, 1.0),
            )
            .unwrap_err();
        assert_eq!(
            e,
            DemError::NonFiniteInput {
                index: 2,
                what: "velocity"
            }
        );
        assert_eq!(w.bodies.len(), n);
    }
}

/// Runs `f` on a thread; fails if it takes longer than `secs` (it takes milliseconds).
fn quick<T: Send + 'static>(what: &str, secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(std::time::Duration::from_secs(secs))
        .unwrap_or_else(|_| panic!("{what} did not return in {secs} s"))
}

#[test]
fn size_arguments_cost_what_they_hold() {
    // A vertex count is not an allocation request: refused above the documented limit.
    assert_eq!(
        RoundedPolygon::regular(usize::MAX, 1.0, 0.1),
        Err(ShapeError::TooManyVertices(usize::MAX))
    );
    assert!(RoundedPolygon::regular(RoundedPolygon::MAX_VERTICES + 1, 1.0, 0.1).is_err());
    // A polygon of 100,000 vertices is checked in O(n log n), not O(n²).
    let s = quick("regular(100_000)", 10, || {
        RoundedPolygon::regular(100_000, 1.0, 0.01)
    });
    assert!(s.is_ok(), "{:?}", s.err());
    let mut v = RoundedPolygon::regular(1000, 1.0, 0.0).unwrap().vertices;
    v[700] = v[300];
    assert_eq!(
        RoundedPolygon::new(v, 0.1),
        Err(ShapeError::RepeatedVertex(300, 700))
    );
    // A thread count is not a request for that many threads.
    quick("set_threads(usize::MAX)", 10, || {
        let mut ff = field(Model::Lammps2025);
        ff.set_threads(usize::MAX);
        assert!(ff.threads() <= ForceField::MAX_THREADS);
    });
    // 200,000 explicit type pairs, each sorting before the last, are set in O(k log k).
    quick("200,000 pair coefficients", 10, || {
        let entries = (0..200_000u32).map(|k| ((200_000 - k, 200_001 + k), coeff()));
        let t = CoeffTable::with_entries(usize::MAX, coeff(), entries).unwrap();
        assert_eq!(t.entries().count(), 200_000);
    });
}
