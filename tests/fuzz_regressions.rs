//! Every input the fuzzers (`tests/fuzz_scene.rs`, `tests/fuzz_run.rs`, `tests/fuzz_stage.rs`)
//! found to break the program's contract, minimised, as a named test: each ran into a panic,
//! a hang or a non-finite output before its fix and must now give exit 0 with finite numbers
//! or exit 2 (the CLI), or `Ok` with finite states or a typed error (the API).
//!
//! The CLI cases need the `cli` feature, the stage cases `f64` (they run in the plugin-only
//! build too), the kernel cases nothing.

#[cfg(feature = "cli")]
#[path = "common/fuzz.rs"]
mod fuzz;
#[cfg(feature = "cli")]
#[path = "common/fuzz_loop.rs"]
mod fuzz_loop;

#[cfg(feature = "f64")]
#[path = "common/rapier_world.rs"]
mod rapier_world;

#[cfg(feature = "cli")]
use fuzz::{check_contract, run_cli, scratch};
use nalgebra::Vector2;
#[cfg(feature = "cli")]
use serde_json::{json, Value};

/// Runs `rapier-dem VERB` on `scene` with every engine given, asserting the contract.
#[cfg(feature = "cli")]
fn cli_ok(name: &str, verb: &str, scene: &Value, engines: &[&str]) -> Vec<Option<Value>> {
    let dir = scratch(&format!("regress-{name}"));
    let mut out = vec![];
    for engine in engines {
        let args: Vec<&str> = if engine.is_empty() {
            vec![]
        } else {
            vec!["--engine", engine]
        };
        let o = run_cli(&dir, verb, &scene.to_string(), &args)
            .unwrap_or_else(|e| panic!("{name} ({engine}): {e}"));
        out.push(check_contract(&o).unwrap_or_else(|e| panic!("{name} ({engine}): {e}")));
    }
    let _ = std::fs::remove_dir_all(&dir);
    out
}

/// fuzz_run: a light pentagon next to a disk larger than the periodic box (its own images
/// overlap it) blows up under the damping (m = 1.8e-4, c_n = 1), and at step 8 it moves by more
/// than a period (velocity 1.3e9). The wrap moved it back by one period only, so its centre
/// stayed 1,000 periods out, the periodic Verlet list made images over the whole span (one
/// image per period between the bodies, each made by one addition per period), and the next
/// step hung with a growing heap (800 MB after a minute), for every engine. Now a body still
/// out of the box after LAMMPS's one-period wrap is wrapped the whole way, and the list's window
/// stops 64 periods beyond the box.
#[cfg(feature = "cli")]
#[test]
fn periodic_blow_up_beyond_a_period_per_step() {
    let scene = json!({
        "bodies": [
            {"center": [-0.012158068884559578, 1.4573003182787532], "mass": 0.0001821769715075893,
             "rounded_radius": 0.26985811355880124,
             "vertices": [[0.16000623658866794, 0.0], [0.049444646311876915, 0.15217497395551666],
                          [-0.12944776460621088, 0.09404930614163935],
                          [-0.1294477646062109, -0.09404930614163931],
                          [0.04944464631187688, -0.15217497395551668]]},
            {"center": [-1.05083198269364, 1.3930836360800536], "mass": 720.3759496308551,
             "rounded_radius": 4.420250700860655, "vertices": [[0.0, 0.0]]}
        ],
        "box": {"hi": [0.7513022625661749, 2.040990715092077],
                "lo": [-0.7513022625661749, -2.040990715092077], "periodic": [true, true]},
        "dt": 8.335424650946335e-06,
        "params": {"c_n": 1.0, "c_t": 1.0, "cutoff": 0.0, "delta_ua": 1.0, "k_n": 1.0,
                   "k_na": 0.0, "mu": 0.0},
        "snapshot_every": 1, "steps": 40
    });
    for out in cli_ok(
        "periodic-blow-up",
        "run",
        &scene,
        &["kernel", "rapier", "rapier-f32"],
    ) {
        // Either the run blew up to a non-finite state (exit 2), or every centre is in the box.
        let Some(v) = out else { continue };
        for s in v["snapshots"].as_array().unwrap() {
            for b in s["bodies"].as_array().unwrap() {
                let x = b["center"][0].as_f64().unwrap();
                let y = b["center"][1].as_f64().unwrap();
                // (f32 rounds the wrapped centre to its precision.)
                let tol = 1e-6;
                assert!(
                    x.abs() <= 0.7513022625661749 + tol && y.abs() <= 2.040990715092077 + tol,
                    "{b}"
                );
            }
        }
    }
}

/// fuzz_run: `dt` = 1e308 with 2 steps: every state stayed finite, but the snapshot time
/// step·dt overflowed and was printed as `null` (exit 0). Refused now: steps × dt must be
/// finite.
#[cfg(feature = "cli")]
#[test]
fn a_run_whose_time_overflows_is_refused() {
    let scene = json!({
        "bodies": [
            {"center": [0.0, 0.0], "fixed": true, "mass": 1.0, "rounded_radius": 0.01,
             "vertices": [[0.1, 0.0], [-0.04999999999999998, 0.08660254037844388],
                          [-0.050000000000000044, -0.08660254037844384]]},
            {"center": [2.0255000918940542, 0.0], "mass": 1.0, "rounded_radius": 1.0,
             "vertices": [[0.0, 0.0]]}
        ],
        "box": {"hi": [0.5, 0.5], "lo": [-0.5, -0.5], "periodic": [false, true]},
        "dt": 1e308,
        "params": {"c_n": 1.0, "c_t": 1.0, "cutoff": 0.0, "delta_ua": 1.0, "k_n": 1.0,
                   "k_na": 0.0, "mu": 0.0},
        "snapshot_every": 1, "steps": 2
    });
    for out in cli_ok(
        "time-overflow",
        "run",
        &scene,
        &["kernel", "rapier", "rapier-f32"],
    ) {
        assert!(out.is_none(), "accepted: {out:?}");
    }
    // One step of 1e308 is a finite time: run (the contract holds, whatever the state does).
    let mut one = scene.clone();
    one["steps"] = json!(1);
    cli_ok(
        "time-one-step",
        "run",
        &one,
        &["kernel", "rapier", "rapier-f32"],
    );
}

/// fuzz_run: c_n = 1e300 and dt = 2.2e-308 with a rod at 7,301 per time unit: every state
/// stayed finite, but the damping work ½·dt·(F(n) + F(n+1))·v overflowed in F(n) + F(n+1) and
/// the kernel engine printed `"w_diss": null` (exit 0). `Simulation::try_steps` now refuses a
/// pair energy or work tally that is not finite (`KernelError::NonFiniteEnergy`, exit 2).
#[cfg(feature = "cli")]
#[test]
fn an_overflowing_work_tally_is_refused() {
    let scene = json!({
        "bodies": [
            {"center": [0.7047042732794615, 0.0], "mass": 1.0,
             "rounded_radius": 0.2360478588517719, "vertices": [[-0.025, -0.0], [0.025, 0.0]]},
            {"center": [0.7383579725243006, 0.0], "mass": 1.0, "rounded_radius": 0.01,
             "velocity": [0.0, 7301.025025056565], "vertices": [[-0.025, -0.0], [0.025, 0.0]]},
            {"center": [0.0, 0.0], "mass": 1.0, "rounded_radius": 1.0, "vertices": [[0.0, 0.0]]}
        ],
        "dt": 2.2250738585072014e-308,
        "params": {"c_n": 1e300, "c_t": 1.0, "cutoff": 0.0, "delta_ua": 1.0, "k_n": 1.0,
                   "k_na": 0.0, "mu": 0.0},
        "snapshot_every": 1, "steps": 1
    });
    let out = cli_ok(
        "work-overflow",
        "run",
        &scene,
        &["kernel", "rapier", "rapier-f32"],
    );
    assert!(
        out[0].is_none(),
        "the kernel engine accepted it: {:?}",
        out[0]
    );
}

/// CI's fuzz_run (seed 1798067242771916686, round 249, a clock seed then): a huge square and a
/// rod with delta_ua = dt = 1e-300. Every state stayed finite, but the work of the j_a excess
/// overflowed to a non-finite value and the kernel engine printed `"w_ja": null` with exit 0.
/// Refused since `Simulation::try_steps` checks the tallies (as above); every engine exits 2.
#[cfg(feature = "cli")]
#[test]
fn an_overflowing_j_a_work_is_refused() {
    let h = 54345.06900856085;
    let scene = json!({
        "bodies": [
            {"center": [0.0, 0.0], "mass": 0.001214942789495901, "rounded_radius": 0.01,
             "vertices": [[-h, -h], [h, -h], [h, h], [-h, h]]},
            {"center": [0.0, -1.2994913287781606], "mass": 1.0, "rounded_radius": 0.01,
             "vertices": [[-0.6676778094687366, -0.0], [0.6676778094687366, 0.0]]}
        ],
        "dt": 1e-300,
        "params": {"c_n": 1.0, "c_t": 1.0, "cutoff": 0.0, "delta_ua": 1e-300, "k_n": 1.0,
                   "k_na": 0.00988794320688091, "mu": 0.0},
        "snapshot_every": 1, "steps": 1
    });
    let out = cli_ok(
        "ja-work-overflow",
        "run",
        &scene,
        &["kernel", "rapier", "rapier-f32"],
    );
    assert!(
        out.iter().all(Option::is_none),
        "an engine accepted it: {out:?}"
    );
}

/// The same failure through the kernel API: a body given far outside a periodic box (a user's
/// unwrapped pose, 1e300 or 1e6 periods away) costs no more than a body in it, and a
/// simulation whose body jumps by 1e6 periods in one step wraps it back into the box.
#[test]
fn far_poses_in_a_periodic_box_finish() {
    use rapier_dem::kernel::{
        Body, BodyState, CoeffTable, ForceField, Model, PairCoeff, PairStyle, PeriodicBox, Pose,
        RotationRule, RoundedPolygon, Simulation, Twist,
    };
    let style = PairStyle {
        c_n: 0.1,
        c_t: 0.1,
        mu: 0.1,
        delta_ua: 0.5,
        cutoff: 0.1,
    };
    let bodies = vec![
        Body::new(RoundedPolygon::disk(0.5).unwrap(), 1.0).unwrap(),
        Body::new(RoundedPolygon::rectangle(0.8, 0.6, 0.1).unwrap(), 1.0).unwrap(),
    ];
    let pbox =
        PeriodicBox::new(Vector2::new(0.0, 0.0), Vector2::new(3.0, 3.0), [true, true]).unwrap();
    let coeffs = CoeffTable::new(
        1,
        PairCoeff {
            k_n: 100.0,
            k_na: 2.0,
        },
    );
    for far in [1e300, 3e6, -1e12] {
        let mut field = ForceField::new(
            Model::Fraige,
            style,
            coeffs.clone(),
            &bodies,
            &[0.0, 0.0],
            0.1,
        );
        field.set_periodic(Some(pbox));
        let poses = [
            Pose::at(Vector2::new(1.0, 1.0)),
            Pose::at(Vector2::new(far, 1.5)),
        ];
        let t0 = std::time::Instant::now();
        let f = field.compute(&poses, &[Twist::default(); 2]);
        assert!(
            t0.elapsed().as_secs_f64() < 5.0,
            "far = {far}: {:?}",
            t0.elapsed()
        );
        assert!(f.force.iter().all(|v| v.x.is_finite() && v.y.is_finite()));
    }
    // A simulation whose second body jumps 1e6 periods in the first step.
    let field = ForceField::new(Model::Fraige, style, coeffs, &bodies, &[0.0, 0.0], 0.1);
    let mut field = field;
    field.set_periodic(Some(pbox));
    let states = [
        BodyState::at(Vector2::new(1.0, 1.0), 0.0),
        BodyState {
            center: Vector2::new(2.0, 2.0),
            velocity: Vector2::new(3e6 / 1e-3, 0.0),
            ..Default::default()
        },
    ];
    let mut sim = Simulation::try_new(
        bodies,
        &states,
        field,
        1e-3,
        Vector2::zeros(),
        RotationRule::Richardson,
    )
    .unwrap();
    let t0 = std::time::Instant::now();
    sim.try_steps(3).unwrap();
    assert!(t0.elapsed().as_secs_f64() < 5.0, "{:?}", t0.elapsed());
    for s in sim.states() {
        assert!(
            (0.0..3.0).contains(&s.center.x) && (0.0..3.0).contains(&s.center.y),
            "{s:?}"
        );
    }
    assert!(sim.image(1)[0] > 900_000, "{:?}", sim.image(1));
}

/// The stage cases: a world as `tests/fuzz_stage.rs` builds it.
#[cfg(feature = "f64")]
mod stage {
    use super::rapier_world::World;
    use nalgebra::Vector2;
    use rapier2d_f64::prelude::*;
    use rapier_dem::kernel::{
        CoeffTable, Model, PairCoeff, PairStyle, PeriodicBox, RoundedPolygon,
    };
    use rapier_dem::rapier::f64::{DemCollider, DemHandle, DemStage};
    use rapier_dem::rapier::{DemError, DemSettings};

    /// The fuzzer's minimal stage: the corrected law, no damping, k_n 10.
    fn bare(model: Model, cutoff: f64, k_na: f64) -> DemStage {
        let style = PairStyle {
            c_n: 0.0,
            c_t: 0.0,
            mu: 0.0,
            delta_ua: 0.05,
            cutoff,
        };
        DemStage::with_table(
            model,
            style,
            CoeffTable::new(1, PairCoeff { k_n: 10.0, k_na }),
            DemSettings::default(),
        )
    }

    fn insert(
        w: &mut World,
        dem: &mut DemStage,
        shape: RoundedPolygon,
        at: (f64, f64),
        fixed: bool,
    ) -> DemHandle {
        let b = if fixed {
            RigidBodyBuilder::fixed()
        } else {
            RigidBodyBuilder::dynamic()
        };
        dem.insert_body(
            &mut w.bodies,
            &mut w.colliders,
            b.translation(Vector::new(at.0, at.1)),
            DemCollider::new(shape, 0.1),
        )
        .unwrap()
    }

    fn disk(r: f64) -> RoundedPolygon {
        RoundedPolygon::disk(r).unwrap()
    }

    /// fuzz_stage: a velocity of NaN set by the user before the first step came back from
    /// `state` as `Ok` (before a grain's first step the velocities are Rapier's as given), and
    /// a finite velocity whose kinetic energy overflows gave `energies` an infinite `Ok`. Both
    /// are `DemError::NonFinite` now.
    #[test]
    fn state_and_energies_refuse_non_finite_numbers() {
        let mut w = World::new(1e-4, Vector::new(0.0, -9.81));
        let mut dem = bare(Model::Fraige, 0.0, 0.0);
        let g = insert(&mut w, &mut dem, disk(0.05), (0.0, 0.0), false);
        w.bodies[g.body].set_linvel(Vector::new(0.0, f64::NAN), true);
        assert!(matches!(
            dem.evaluate(&w.bodies),
            Err(DemError::NonFinite {
                what: "velocity",
                ..
            })
        ));
        let s = dem.state(g, &w.bodies, w.gravity, 1e-3);
        assert!(
            matches!(
                s,
                Err(DemError::NonFinite {
                    index: 0,
                    what: "velocity",
                    ..
                })
            ),
            "{s:?}"
        );
        w.bodies[g.body].set_linvel(Vector::new(0.0, 1e200), true);
        let e = dem.energies(&w.bodies, w.gravity, 1e-3);
        assert!(
            matches!(
                e,
                Err(DemError::NonFinite {
                    index: 0,
                    what: "kinetic energy",
                    ..
                })
            ),
            "{e:?}"
        );
    }

    /// fuzz_stage: two rectangles under the corrected law with δ_ua = 2.2e-308 (the smallest
    /// normal f64): j_a = δ_a/(2·δ_ua) ≈ 1e307, so the applied contacts' cohesive term
    /// j_a·f_c overflowed. The grain forces stayed finite and `evaluate` returned `Ok`, but
    /// `contacts()` reported a normal force of (−inf, inf): the record multiplied the
    /// overflowing scalar f_e + j_a·f_c by n, where the applied force is n·f_e + (n·f_c)·j_a.
    /// The record now uses the applied expression, and an evaluation whose records hold a
    /// non-finite number (here the scalar law) is refused.
    #[test]
    fn a_contact_whose_cohesive_term_overflows_is_an_error() {
        let mut w = World::new(1e-4, Vector::new(0.0, -9.81));
        let style = PairStyle {
            c_n: 0.0,
            c_t: 0.0,
            mu: 0.0,
            delta_ua: f64::MIN_POSITIVE,
            cutoff: 0.11375418343166112,
        };
        let mut dem = DemStage::with_table(
            Model::Fraige,
            style,
            CoeffTable::new(
                1,
                PairCoeff {
                    k_n: 10.0,
                    k_na: 19.711942186420593,
                },
            ),
            DemSettings::default(),
        );
        for (size, at, rot) in [
            (
                (0.3583998627882551, 0.9424727980558862, 0.0925698241170596),
                (-2.4088614891947597, -1.3222545258019072),
                1.901652634874074,
            ),
            (
                (0.9690457083533089, 1.4792260718191557, 0.02640666303313976),
                (-2.824760492045628, -1.3306721543259632),
                2.227319961471673,
            ),
        ] {
            let b = RigidBodyBuilder::dynamic()
                .translation(Vector::new(at.0, at.1))
                .rotation(rot);
            let shape = RoundedPolygon::rectangle(size.0, size.1, size.2).unwrap();
            dem.insert_body(
                &mut w.bodies,
                &mut w.colliders,
                b,
                DemCollider::new(shape, 0.1),
            )
            .unwrap();
        }
        let r = dem.evaluate(&w.bodies);
        assert!(
            matches!(
                r,
                Err(DemError::NonFiniteEnergy {
                    what: "contact force",
                    step: 0
                })
            ),
            "{r:?}"
        );
        // What was applied is what is reported: without records (`record_contacts` off) the
        // forces, 1.7e308, are finite and the evaluation stands.
        let settings = DemSettings {
            record_contacts: false,
            ..DemSettings::default()
        };
        dem.set_settings(settings).unwrap();
        dem.evaluate(&w.bodies).unwrap();
        // Finite, in the overflow regime, and action = −reaction (Newton's third law holds
        // for the pair's sums: the applied contact forces are finite).
        let f = dem.forces().unwrap();
        let (f0, f1) = (f.force[0], f.force[1]);
        assert!(
            f0.x.is_finite() && f0.y.is_finite() && f0.norm() > 1e308,
            "{:?}",
            f.force
        );
        assert_eq!(f0, -f1);
    }

    /// fuzz_stage: a grain spun to 1e308 rad per time unit by the user: the Richardson
    /// rotation update gave a NaN rotation and the step returned `Ok`. A step now checks the
    /// states it leaves.
    #[test]
    fn a_step_that_overflows_the_rotation_is_an_error() {
        let mut w = World::new(1e-4, Vector::new(0.0, -9.81));
        let mut dem = bare(Model::Fraige, 0.0, 0.0);
        insert(&mut w, &mut dem, disk(0.05), (0.0, 0.0), false);
        let g = insert(&mut w, &mut dem, disk(0.05), (0.0, 0.0), false);
        w.bodies[g.body].set_angvel(1e308, true);
        let r = w.step(&mut dem);
        assert!(
            matches!(
                r,
                Err(DemError::NonFinite {
                    index: 1,
                    what: "rotation",
                    ..
                })
            ),
            "{r:?}"
        );
    }

    /// fuzz_stage: a fixed grain of rounded radius 1e30 in a periodic box (y, 6.9 long): the
    /// periodic Verlet list looped over 1e29 periods (a hang). A box below 1/64 of the
    /// interaction reach is refused at the evaluation now (as scene files refuse it), a box
    /// whose public fields make no box too, and the list's images stop at 131 periods.
    #[test]
    fn a_periodic_box_far_below_the_reach_is_refused() {
        let mut w = World::new(1e-3, Vector::new(0.0, -9.81));
        let mut dem = bare(Model::Lammps2025, 0.066, 45.0);
        insert(&mut w, &mut dem, disk(0.6), (1.45, -2.08), false);
        insert(
            &mut w,
            &mut dem,
            RoundedPolygon::rod(1.47, 1e30).unwrap(),
            (2.3, -1.0),
            true,
        );
        let pbox = PeriodicBox::new(
            Vector2::new(-0.36, -0.43),
            Vector2::new(5.2, 6.46),
            [false, true],
        )
        .unwrap();
        dem.set_periodic_box(Some(pbox));
        let t0 = std::time::Instant::now();
        let r = w.step(&mut dem);
        assert!(matches!(r, Err(DemError::Param(_))), "{r:?}");
        assert!(t0.elapsed().as_secs_f64() < 5.0);
        // Unchecked fields: hi < lo, NaN.
        for (lo, hi) in [((0.0, 0.0), (-1.0, 2.0)), ((f64::NAN, 0.0), (1.0, 1.0))] {
            dem.set_periodic_box(Some(PeriodicBox {
                lo: Vector2::new(lo.0, lo.1),
                hi: Vector2::new(hi.0, hi.1),
                periodic: [true, true],
            }));
            let r = dem.evaluate(&w.bodies);
            assert!(matches!(r, Err(DemError::Param(_))), "{r:?}");
        }
        // The kernel's own list, without the stage's check, finishes.
        use rapier_dem::kernel::{Body, ForceField, Pose, Twist};
        let bodies = vec![
            Body::new(disk(0.6), 1.0).unwrap(),
            Body::new(RoundedPolygon::rod(1.47, 1e30).unwrap(), 1.0).unwrap(),
        ];
        let mut field = ForceField::new(
            Model::Lammps2025,
            *dem.style(),
            CoeffTable::new(
                1,
                PairCoeff {
                    k_n: 10.0,
                    k_na: 45.0,
                },
            ),
            &bodies,
            &[0.0, 0.0],
            0.1,
        );
        field.set_periodic(Some(pbox));
        let t0 = std::time::Instant::now();
        field.compute(
            &[
                Pose::at(Vector2::new(1.45, -0.08)),
                Pose::at(Vector2::new(2.3, 1.0)),
            ],
            &[Twist::default(); 2],
        );
        assert!(t0.elapsed().as_secs_f64() < 5.0, "{:?}", t0.elapsed());
    }

    /// fuzz_stage: two touching disks stepped once, then both removed: the next step
    /// panicked (index out of bounds) on the pair list of the grains that were gone, because
    /// an empty field was never rebuilt. `invalidate` drops the pairs now.
    #[test]
    fn a_step_after_every_grain_is_removed() {
        let mut w = World::new(1e-4, Vector::new(0.0, -9.81));
        let mut dem = bare(Model::Fraige, 0.0, 0.0);
        let a = insert(
            &mut w,
            &mut dem,
            disk(0.05),
            (1.8064187320286027, 0.0),
            false,
        );
        insert(
            &mut w,
            &mut dem,
            disk(0.3171389288338861),
            (2.083045791111341, 0.0),
            false,
        );
        w.step(&mut dem).unwrap();
        assert_eq!(dem.candidate_pairs().len(), 1);
        w.remove_grain(&mut dem, a).unwrap();
        w.remove_grain(&mut dem, 0usize).unwrap();
        w.step(&mut dem).unwrap();
        assert!(dem.is_empty() && dem.candidate_pairs().is_empty());
        assert_eq!(dem.forces().map(|f| f.force.len()), Some(0));
    }

    /// fuzz_stage: `k_na` = f64::MAX (in range: finite and >= 0) and a grain of rounded radius
    /// 1e30 overlapping the others: the forces stayed finite but the pair energy overflowed,
    /// and the step returned `Ok` with an infinite energy. `DemError::NonFiniteEnergy` now.
    #[test]
    fn an_overflowing_pair_energy_is_an_error() {
        let mut w = World::new(1e-4, Vector::new(0.0, -9.81));
        let mut dem = bare(Model::Lammps2025, 0.1554731753739586, f64::MAX);
        insert(&mut w, &mut dem, disk(0.05), (0.0, 0.0), false);
        insert(
            &mut w,
            &mut dem,
            disk(0.05),
            (2.250094449571849, 0.0),
            false,
        );
        insert(
            &mut w,
            &mut dem,
            RoundedPolygon::rod(0.1, 1e30).unwrap(),
            (0.0, -2.83),
            true,
        );
        let r = w.step(&mut dem);
        assert!(
            matches!(
                r,
                Err(DemError::NonFiniteEnergy {
                    what: "pair energy",
                    ..
                })
            ),
            "{r:?}"
        );
        assert!(dem.pair_energy().is_finite());
    }

    /// fuzz_stage: a grain at x = 1e308 in a box periodic in y touches its own image: the
    /// contact point, midway between the surfaces, overflowed to infinity. The midpoint is
    /// taken in halves when the sum overflows.
    #[test]
    fn a_contact_point_near_the_largest_coordinate_is_finite() {
        let mut w = World::new(1e-4, Vector::new(0.0, -9.81));
        let mut dem = bare(Model::Fraige, 0.1860550329097684, 0.0);
        let pbox = PeriodicBox::new(
            Vector2::new(0.0, 0.0),
            Vector2::new(1.0, 1.9224523312982935),
            [false, true],
        )
        .unwrap();
        dem.set_periodic_box(Some(pbox));
        let rect =
            RoundedPolygon::rectangle(0.4966030879647052, 1.4101294937280535, 0.13980472251451936)
                .unwrap();
        dem.insert_body(
            &mut w.bodies,
            &mut w.colliders,
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(1e308, 0.0))
                .rotation(0.22971342640173334),
            DemCollider::new(rect, 0.1),
        )
        .unwrap();
        dem.evaluate(&w.bodies).unwrap();
        let contacts: Vec<_> = dem.contacts().collect();
        assert!(!contacts.is_empty());
        for c in contacts {
            assert!(c.point.x.is_finite() && c.point.y.is_finite(), "{c:?}");
            assert!((c.point.x / 1e308 - 1.0).abs() < 1e-2, "{c:?}");
        }
    }

    /// fuzz_stage: `set_settings` with the default skin (`verlet_skin: None`) on a grain of
    /// length 1e308, whose default skin is not finite: refused, but the settings had already
    /// changed. A refused change changes nothing now.
    #[test]
    fn a_refused_set_settings_changes_nothing() {
        let mut w = World::new(1e-4, Vector::new(0.0, -9.81));
        let mut dem = bare(Model::Fraige, 0.0, 0.0);
        let first = DemSettings {
            verlet_skin: Some(0.0),
            record_contacts: false,
            threads: 0,
            ..DemSettings::default()
        };
        dem.set_settings(first).unwrap();
        let rod = RoundedPolygon::rod(1e308, 0.02).unwrap();
        dem.insert_body(
            &mut w.bodies,
            &mut w.colliders,
            RigidBodyBuilder::dynamic(),
            DemCollider::new(rod, 0.1).izz(0.01),
        )
        .unwrap();
        w.step(&mut dem).unwrap();
        let r = dem.set_settings(DemSettings {
            verlet_skin: None,
            ..first
        });
        assert!(r.is_err(), "{r:?}");
        assert_eq!(*dem.settings(), first);
    }
}
