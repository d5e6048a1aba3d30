//! The Rapier plugin against the kernel: trajectories, forces, candidate pairs, walls,
//! interaction with ordinary Rapier bodies, joints.
#![cfg(all(feature = "f64", feature = "f32"))]

use rapier_dem::app::run::{run_kernel, RunOutput};
use rapier_dem::app::scene::{RunSpec, Scene};
use rapier_dem::kernel::{
    Body, CoeffTable, ForceField, PairCoeff, PairStyle, Pose, RotationRule, RoundedPolygon, Twist,
};
use rapier_dem::rapier::{DemError, DemRotation, DemSettings};
use serde_json::{json, Value};

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// Body-frame vertices of shape kind `k` (disk, rod, triangle, square, hexagon), size ~`s`.
fn shape_vertices(k: usize, s: f64) -> Vec<[f64; 2]> {
    let regular = |n: usize, r: f64, phase: f64| -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let a = phase + std::f64::consts::TAU * i as f64 / n as f64;
                [r * a.cos(), r * a.sin()]
            })
            .collect()
    };
    match k % 5 {
        0 => vec![[0.0, 0.0]],
        1 => vec![[-s, 0.0], [s, 0.0]],
        2 => regular(3, s, 0.1),
        3 => vec![[-s, -s], [s, -s], [s, s], [-s, s]],
        _ => regular(6, s, 0.0),
    }
}

/// A dense cohesive packing of `nx × ny` mixed grains with random jitter, angles and
/// velocities, inside a box of four fixed DEM walls.
fn dense_scene(nx: usize, ny: usize, seed: u64, gravity: f64, steps: u64) -> Value {
    let mut rng = Rng(seed);
    let spacing = 1.2;
    let mut bodies = vec![];
    for iy in 0..ny {
        for ix in 0..nx {
            let k = (ix + 3 * iy) % 5;
            let rr = if k == 0 { 0.45 } else { 0.1 };
            bodies.push(json!({
                "center": [ix as f64 * spacing + rng.range(-0.08, 0.08),
                           iy as f64 * spacing + rng.range(-0.08, 0.08)],
                "theta": rng.range(-3.0, 3.0),
                "vertices": shape_vertices(k, 0.4),
                "rounded_radius": rr,
                "mass": rng.range(0.8, 1.5),
                "velocity": [rng.range(-0.5, 0.5), rng.range(-0.5, 0.5)],
                "omega": rng.range(-2.0, 2.0),
                "type": 1 + (ix + iy) % 2,
            }));
        }
    }
    let (w, h) = (nx as f64 * spacing, ny as f64 * spacing);
    let wall = |cx: f64, cy: f64, hx: f64, hy: f64| {
        json!({"center": [cx, cy], "vertices": [[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]],
               "rounded_radius": 0.1, "mass": 1.0, "fixed": true})
    };
    bodies.push(wall(0.5 * w - 0.6, -1.0, 0.5 * w + 1.0, 0.2));
    bodies.push(wall(0.5 * w - 0.6, h + 0.2, 0.5 * w + 1.0, 0.2));
    bodies.push(wall(-1.2, 0.5 * h - 0.6, 0.2, 0.5 * h + 0.6));
    bodies.push(wall(w + 0.2, 0.5 * h - 0.6, 0.2, 0.5 * h + 0.6));
    json!({
        "params": {"c_n": 0.1, "c_t": 0.1, "mu": 0.1, "delta_ua": 0.5, "cutoff": 0.1,
                   "k_n": 100.0, "k_na": 2.0},
        "pair_coeff": [{"types": [1, 2], "k_n": 80.0, "k_na": 1.0}],
        "gravity": [0.0, gravity],
        "bodies": bodies,
        "steps": steps, "dt": 0.001, "snapshot_every": 50
    })
}

fn scene_of(v: &Value) -> Scene {
    Scene::from_json(&v.to_string(), "test").expect("valid scene")
}

/// Largest difference in centre and angle between two runs; also velocities when `vel`.
fn max_dev(a: &RunOutput, b: &RunOutput, vel: bool) -> f64 {
    assert_eq!(a.snapshots.len(), b.snapshots.len());
    let mut m: f64 = 0.0;
    for (sa, sb) in a.snapshots.iter().zip(&b.snapshots) {
        assert_eq!(sa.step, sb.step);
        assert_eq!(sa.bodies.len(), sb.bodies.len());
        for (x, y) in sa.bodies.iter().zip(&sb.bodies) {
            m = m
                .max((x.center[0] - y.center[0]).abs())
                .max((x.center[1] - y.center[1]).abs())
                .max((x.theta - y.theta).abs());
            if vel {
                m = m
                    .max((x.velocity[0] - y.velocity[0]).abs())
                    .max((x.velocity[1] - y.velocity[1]).abs())
                    .max((x.omega - y.omega).abs());
            }
        }
    }
    m
}

fn spec_of(scene: &Value) -> RunSpec {
    RunSpec {
        steps: scene["steps"].as_u64().unwrap(),
        dt: scene["dt"].as_f64().unwrap(),
        snapshot_every: scene["snapshot_every"].as_u64().unwrap(),
    }
}

fn rapier_run(scene: &Value, rotation: DemRotation, f32: bool) -> RunOutput {
    let settings = DemSettings {
        rotation,
        ..DemSettings::default()
    };
    let s = scene_of(scene);
    if f32 {
        rapier_dem::app::rapier_f32::run_scene_with(&s, spec_of(scene), settings).unwrap()
    } else {
        rapier_dem::app::rapier_f64::run_scene_with(&s, spec_of(scene), settings).unwrap()
    }
}

fn kernel_run(scene: &Value, rule: RotationRule) -> RunOutput {
    let spec = spec_of(scene);
    run_kernel(
        &scene_of(scene),
        spec.steps,
        spec.dt,
        spec.snapshot_every,
        rule,
    )
}

// Bounds about 100× what is measured (`-- --nocapture` prints the measurements), so that a
// regression far below any physical scale fails.

/// f64 Rapier (Richardson) against the kernel over 1,000 steps: centres, angles, velocities
/// and ω; measured 1.8e-13 (seed 2).
const RAPIER_VS_KERNEL: f64 = 2e-11;
/// The same on the cohesive packing with both laws (friction history on `fraige`); measured
/// 7.1e-13 (lammps-2025).
const RAPIER_VS_KERNEL_LAWS: f64 = 7e-11;
/// pe and ke of those runs, relative to 1 + |kernel value|; measured 8.9e-15 and 3.8e-14.
const RAPIER_VS_KERNEL_ENERGY: f64 = 4e-12;
/// `DemRotation::Rapier` against the kernel's `RotationRule::Linearized`; measured 4.9e-13.
const RAPIER_RULE_VS_LINEARIZED: f64 = 5e-11;

fn has_contacts(out: &RunOutput) -> bool {
    out.snapshots.iter().any(|s| s.pe != 0.0)
}

#[test]
fn f64_richardson_equals_kernel_for_1000_steps() {
    for (seed, g) in [(1u64, 0.0), (2, -2.0)] {
        let scene = dense_scene(5, 4, seed, g, 1000);
        let k = kernel_run(&scene, RotationRule::Richardson);
        let r = rapier_run(&scene, DemRotation::Richardson, false);
        assert!(has_contacts(&k));
        let dev = max_dev(&k, &r, true);
        let (mut epe, mut eke) = (0.0f64, 0.0f64);
        for (a, b) in k.snapshots.iter().zip(&r.snapshots) {
            epe = epe.max((a.pe - b.pe).abs() / (1.0 + a.pe.abs()));
            eke = eke.max((a.ke - b.ke).abs() / (1.0 + a.ke.abs()));
        }
        eprintln!(
            "f64 Richardson vs kernel, seed {seed}: {dev:.3e} (bound {RAPIER_VS_KERNEL:e}), pe \
             {epe:.3e}, ke {eke:.3e} (bound {RAPIER_VS_KERNEL_ENERGY:e})"
        );
        assert!(dev < RAPIER_VS_KERNEL, "deviation {dev}");
        assert!(epe <= RAPIER_VS_KERNEL_ENERGY, "pe deviation {epe}");
        assert!(eke <= RAPIER_VS_KERNEL_ENERGY, "ke deviation {eke}");
    }
}

#[test]
fn f64_equals_kernel_with_both_laws_and_friction_history() {
    // The LAMMPS 2025 law, and the corrected law with friction history: its springs must
    // advance once per step although snapshots evaluate the state an extra time.
    for (model, history) in [("lammps-2025", false), ("fraige", true)] {
        let mut scene = dense_scene(5, 4, 5, -2.0, 1000);
        scene["model"] = json!(model);
        if history {
            scene["history"] = json!({"k_t": 30.0});
        }
        scene["snapshot_every"] = json!(7);
        let k = kernel_run(&scene, RotationRule::Richardson);
        let r = rapier_run(&scene, DemRotation::Richardson, false);
        assert!(has_contacts(&k));
        let dev = max_dev(&k, &r, true);
        eprintln!(
            "f64 Richardson vs kernel, {model}, history {history}: {dev:.3e} (bound \
             {RAPIER_VS_KERNEL_LAWS:e})"
        );
        assert!(dev < RAPIER_VS_KERNEL_LAWS, "{model}: deviation {dev}");
    }
}

#[test]
fn f64_rapier_rotation_equals_kernel_linearized_for_1000_steps() {
    let scene = dense_scene(5, 4, 3, -1.0, 1000);
    let k = kernel_run(&scene, RotationRule::Linearized);
    let r = rapier_run(&scene, DemRotation::Rapier, false);
    let dev = max_dev(&k, &r, true);
    eprintln!(
        "f64 Rapier rule vs kernel Linearized: {dev:.3e} (bound {RAPIER_RULE_VS_LINEARIZED:e})"
    );
    assert!(dev < RAPIER_RULE_VS_LINEARIZED, "deviation {dev}");
    // and the two rules differ measurably, so the test can tell them apart
    let kr = kernel_run(&scene, RotationRule::Richardson);
    assert!(max_dev(&kr, &r, false) > 1e-9);
}

/// f32 tolerance: Rapier stores positions and velocities in f32. At coordinates of ~6 units
/// one ulp is 4.8e-7, rounded once per step in x ← x + dt·v; in a dense cohesive packing
/// these errors add up (and are amplified by the contacts) to 1e-4..3e-4 after 1000 steps
/// (measured 8.6e-5 here). The error scales with |x|: keep f32 scenes near the origin.
const F32_TOLERANCE: f64 = 1e-3;

#[test]
fn f32_close_to_kernel() {
    let scene = dense_scene(5, 4, 4, -2.0, 1000);
    let k = kernel_run(&scene, RotationRule::Richardson);
    let r = rapier_run(&scene, DemRotation::Richardson, true);
    let dev = max_dev(&k, &r, false);
    eprintln!("f32 Richardson vs kernel: {dev:.3e} (bound {F32_TOLERANCE:e})");
    assert!(dev < F32_TOLERANCE, "deviation {dev}");
}

/// `run --engine rapier` against the LAMMPS trajectories at every snapshot of 1,200 steps:
/// centres and angles (measured 1.6e-12, traj_16), velocities and ω (4.5e-11, traj_64), pe
/// and ke relative to max(1, |LAMMPS|) (1.8e-12 and 1.4e-13, traj_64). A change of k_n by
/// 1e-9 relative inside the kernel fails it.
const RAPIER_VS_LAMMPS: (f64, f64, f64, f64) = (1.6e-10, 5e-9, 2e-10, 1.4e-11);

#[test]
fn lammps_trajectory_fixtures() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/lammps-2025/trajectories");
    assert!(
        dir.is_dir(),
        "{} is missing: the LAMMPS trajectory fixtures must be checked in",
        dir.display()
    );
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no fixture in {}", dir.display());
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let v: Value = serde_json::from_str(&text).unwrap();
        let name = path.display().to_string();
        let scene = Scene::from_json(&v["scene"].to_string(), &name).unwrap();
        let expected: RunOutput = serde_json::from_value(v["expected"].clone()).unwrap();
        let spec = scene.run_spec(&name).unwrap();
        let got = rapier_dem::app::rapier_f64::run_scene(&scene, spec).unwrap();
        assert_eq!(got.snapshots.len(), expected.snapshots.len(), "{name}");
        let (tx, tv, tpe, tke) = RAPIER_VS_LAMMPS;
        let dev = max_dev(&expected, &got, false);
        let dev_v = max_dev(&expected, &got, true);
        let (mut epe, mut eke) = (0.0f64, 0.0f64);
        for (a, b) in expected.snapshots.iter().zip(&got.snapshots) {
            epe = epe.max((a.pe - b.pe).abs() / a.pe.abs().max(1.0));
            eke = eke.max((a.ke - b.ke).abs() / a.ke.abs().max(1.0));
        }
        eprintln!(
            "{name}: rapier vs LAMMPS, positions/angles {dev:.3e} (bound {tx:e}), with \
             velocities {dev_v:.3e} ({tv:e}), pe {epe:.3e} ({tpe:e}), ke {eke:.3e} ({tke:e})"
        );
        assert!(dev < tx, "{name}: deviation {dev}");
        assert!(dev_v < tv, "{name}: velocity deviation {dev_v}");
        assert!(epe < tpe && eke < tke, "{name}: pe {epe}, ke {eke}");
    }
}

mod world {
    //! A small hand-built Rapier f64 world around a DEM stage.
    use rapier2d_f64::prelude::*;
    use rapier_dem::rapier::f64::{dem_integration_parameters, DemStage};

    pub struct World {
        pub dem: DemStage,
        pub bodies: RigidBodySet,
        pub colliders: ColliderSet,
        pub params: IntegrationParameters,
        pub gravity: Vector,
        pipeline: PhysicsPipeline,
        islands: IslandManager,
        broad_phase: BroadPhaseBvh,
        pub narrow_phase: NarrowPhase,
        pub joints: ImpulseJointSet,
        multibody: MultibodyJointSet,
        soft: SoftBodySet,
        ccd: CCDSolver,
    }

    impl World {
        pub fn new(dem: DemStage, dt: f64, gravity: Vector) -> Self {
            Self {
                dem,
                bodies: RigidBodySet::new(),
                colliders: ColliderSet::new(),
                params: dem_integration_parameters(dt),
                gravity,
                pipeline: PhysicsPipeline::new(),
                islands: IslandManager::new(),
                broad_phase: BroadPhaseBvh::new(),
                narrow_phase: NarrowPhase::new(),
                joints: ImpulseJointSet::new(),
                multibody: MultibodyJointSet::new(),
                soft: SoftBodySet::new(),
                ccd: CCDSolver::new(),
            }
        }

        pub fn step(&mut self) {
            self.dem
                .step(
                    &mut self.pipeline,
                    self.gravity,
                    &self.params,
                    &mut self.islands,
                    &mut self.broad_phase,
                    &mut self.narrow_phase,
                    &mut self.bodies,
                    &mut self.colliders,
                    &mut self.joints,
                    &mut self.multibody,
                    &mut self.soft,
                    &mut self.ccd,
                    &(),
                    &(),
                )
                .unwrap();
        }
    }
}

use rapier2d_f64::prelude::{ColliderBuilder, RevoluteJointBuilder, RigidBodyBuilder, Vector as V};
use rapier_dem::rapier::f64::{DemCollider, DemStage};

fn style() -> (PairStyle, PairCoeff) {
    (
        PairStyle {
            c_n: 0.5,
            c_t: 0.5,
            mu: 0.3,
            delta_ua: 0.5,
            cutoff: 0.1,
        },
        PairCoeff {
            k_n: 2000.0,
            k_na: 2.0,
        },
    )
}

fn stage() -> DemStage {
    let (s, c) = style();
    DemStage::new(s, c).unwrap()
}

#[test]
fn forces_equal_kernel_on_random_states() {
    let scene_v = dense_scene(6, 5, 7, -1.0, 0);
    let scene = scene_of(&scene_v);
    let mut w =
        rapier_dem::app::rapier_f64::SceneWorld::new(&scene, 1e-3, DemSettings::default()).unwrap();
    let mut rng = Rng(99);
    for round in 0..5 {
        for _ in 0..(37 * round) {
            w.step().unwrap();
        }
        // scramble velocities: random states
        for k in 0..w.stage.len() {
            let h = w.stage.handle(k).unwrap().body;
            let rb = &mut w.bodies[h];
            if rb.is_dynamic() {
                rb.set_linvel(V::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)), true);
                rb.set_angvel(rng.range(-3.0, 3.0), true);
            }
        }
        let states = w.states().unwrap();
        let got = w.stage.forces().unwrap().clone();
        // the kernel on the same states, laid out at the current angles
        let thetas: Vec<f64> = states.iter().map(|s| s.theta).collect();
        let mut field = ForceField::new(
            scene.model,
            scene.style,
            scene.coeffs.clone(),
            &scene.bodies,
            &thetas,
            0.3,
        );
        let poses: Vec<Pose> = states.iter().map(|s| Pose::at(s.center)).collect();
        let twists: Vec<Twist> = (0..states.len())
            .map(|k| {
                let rb = &w.bodies[w.stage.handle(k).unwrap().body];
                Twist {
                    velocity: nalgebra::Vector2::new(rb.linvel().x, rb.linvel().y),
                    omega: rb.angvel(),
                }
            })
            .collect();
        let want = field.compute(&poses, &twists);
        assert!(want.energy != 0.0);
        let scale = want.force.iter().map(|f| f.norm()).fold(1.0, f64::max);
        // Measured: 1.1e-15 of the largest force (round 4), energy 1.2e-16.
        for k in 0..states.len() {
            assert!(
                (got.force[k] - want.force[k]).norm() <= 1e-13 * scale,
                "round {round}, body {k}: {:?} vs {:?}",
                got.force[k],
                want.force[k]
            );
            assert!(
                (got.torque[k] - want.torque[k]).abs() <= 1e-13 * scale,
                "body {k}"
            );
        }
        assert!((got.energy - want.energy).abs() <= 1e-14 * (1.0 + want.energy.abs()));
        // and what the stage writes into Rapier is that force (after the half-kick start)
        w.stage.prepare_step(&mut w.bodies, w.gravity).unwrap();
        for k in 0..states.len() {
            let rb = &w.bodies[w.stage.handle(k).unwrap().body];
            if !rb.is_dynamic() {
                assert_eq!(rb.user_force(), V::ZERO);
                continue;
            }
            let f = w.stage.forces().unwrap();
            let expect = if round == 0 {
                let g = nalgebra::Vector2::new(w.gravity.x, w.gravity.y) * scene.bodies[k].mass;
                f.force[k] * 0.5 - g * 0.5
            } else {
                f.force[k]
            };
            assert_eq!((rb.user_force().x, rb.user_force().y), (expect.x, expect.y));
        }
        // undo nothing: the next step applies the forces just written
        w.step().unwrap();
    }
}

#[test]
fn candidate_pairs_cover_brute_force_every_step() {
    let scene_v = dense_scene(7, 6, 11, -3.0, 0);
    let scene = scene_of(&scene_v);
    // Without the DEM collision group, so that DEM pairs reach Rapier's narrow phase.
    let settings = DemSettings {
        dem_group: None,
        ..Default::default()
    };
    let mut w = rapier_dem::app::rapier_f64::SceneWorld::new(&scene, 1e-3, settings).unwrap();
    // Rapier's AABB margins: prediction/2 per collider; cover cutoff + a step of motion.
    w.params.normalized_prediction_distance = scene.style.cutoff + 0.05;
    let reach: Vec<f64> = scene
        .bodies
        .iter()
        .map(|b| b.shape.bounding_radius())
        .collect();
    let mut checked_pairs = 0usize;
    let mut rapier_seen = 0usize;
    for step in 0..400 {
        w.step().unwrap();
        let states = w.states().unwrap();
        let pairs = w.stage.candidate_pairs().to_vec();
        for i in 0..states.len() {
            for j in i + 1..states.len() {
                let lim = reach[i] + reach[j] + scene.style.cutoff;
                if (states[i].center - states[j].center).norm() <= lim {
                    checked_pairs += 1;
                    assert!(
                        pairs.binary_search(&(i as u32, j as u32)).is_ok(),
                        "step {step}: pair ({i}, {j}) missing from the candidates"
                    );
                }
            }
        }
        if step > 0 {
            let report = w.stage.check_narrow_phase(&w.narrow_phase);
            assert_eq!(report.missing_in_rapier, 0, "step {step}: {report:?}");
            rapier_seen += report.rapier_pairs;
        }
    }
    assert!(checked_pairs > 1000);
    // DEM–DEM pairs filtered with `None` stay in the narrow phase's pairs
    assert!(rapier_seen > 0);
    assert!(w.stage.candidate_rebuilds() >= 1);
}

#[test]
fn dem_group_keeps_grain_pairs_out_of_rapier() {
    // Default settings: grains share a collision group that filters grain–grain pairs in
    // Rapier's broad phase, with the same forces as the hook-only path.
    let scene = scene_of(&dense_scene(5, 4, 3, -1.0, 0));
    let run = |dem_group| {
        let settings = DemSettings {
            dem_group,
            ..Default::default()
        };
        let mut w = rapier_dem::app::rapier_f64::SceneWorld::new(&scene, 1e-3, settings).unwrap();
        let mut seen = 0;
        for _ in 0..50 {
            w.step().unwrap();
            let report = w.stage.check_narrow_phase(&w.narrow_phase);
            assert!(report.interacting > 0);
            seen += report.rapier_pairs;
        }
        (seen, w.states().unwrap())
    };
    let (with_group, a) = run(Some(31));
    let (hook_only, b) = run(None);
    assert_eq!(with_group, 0);
    assert!(hook_only > 0);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.center, y.center);
        assert_eq!(x.omega, y.omega);
    }
}

#[test]
fn spinning_grains_count_their_turns_under_both_rotation_rules() {
    // Lone grains spinning both ways through many turns: the reported angle is the
    // continuous one (Rapier's rule turns by atan(ω·dt) per step; Richardson by ω·dt to
    // O((ω·dt)³)).
    let scene = scene_of(&serde_json::json!({
        "model": "lammps-2025",
        "params": {"c_n": 0.1, "c_t": 0.1, "mu": 0.0, "delta_ua": 1.0, "cutoff": 0.1,
                   "k_n": 100.0, "k_na": 2.0},
        "bodies": [
            {"center": [0.0, 0.0], "theta": 0.3, "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
             "rounded_radius": 0.1, "mass": 1.0, "velocity": [0.0, 0.0], "omega": 37.0},
            {"center": [10.0, 0.0], "theta": -2.0, "vertices": [[-0.5, 0.0], [0.5, 0.0]],
             "rounded_radius": 0.1, "mass": 1.0, "velocity": [0.0, 0.0], "omega": -23.0}
        ],
        "steps": 3000, "dt": 0.001, "snapshot_every": 3000
    }));
    for rotation in [DemRotation::Rapier, DemRotation::Richardson] {
        let settings = DemSettings {
            rotation,
            ..Default::default()
        };
        let mut w = rapier_dem::app::rapier_f64::SceneWorld::new(&scene, 1e-3, settings).unwrap();
        for _ in 0..3000 {
            w.step().unwrap();
        }
        let states = w.states().unwrap();
        for (k, (theta0, omega)) in [(0.3, 37.0f64), (-2.0, -23.0f64)].into_iter().enumerate() {
            // Richardson's per-step error O((ω·dt)³) adds up to 6.3e-3 here; a lost turn is
            // 2π. Rapier's rule is exactly atan(ω·dt) per step: measured 1.4e-14.
            let (per_step, tol) = match rotation {
                DemRotation::Rapier => ((omega * 1e-3).atan(), 1.5e-12),
                DemRotation::Richardson => (omega * 1e-3, 2e-2),
            };
            let expected = theta0 + 3000.0 * per_step;
            let got = states[k].theta;
            // 3000 steps at 0.02–0.04 rad: 70–110 rad, many full turns.
            assert!(
                (got - expected).abs() < tol,
                "{rotation:?} body {k}: theta {got} vs {expected}"
            );
        }
    }
}

#[test]
fn grain_lookups_follow_registration_and_removal() {
    let mut w = world::World::new(stage(), 1e-3, V::ZERO);
    let sq = RoundedPolygon::rectangle(1.0, 1.0, 0.1).unwrap();
    let handles: Vec<_> = (0..5)
        .map(|k| {
            w.dem
                .insert_body(
                    &mut w.bodies,
                    &mut w.colliders,
                    RigidBodyBuilder::dynamic().translation(V::new(3.0 * k as f64, 0.0)),
                    DemCollider::new(sq.clone(), 1.0),
                )
                .unwrap()
        })
        .collect();
    for (k, h) in handles.iter().enumerate() {
        assert_eq!(w.dem.index_of_body(h.body), Some(k));
        assert_eq!(w.dem.index_of_collider(h.collider), Some(k));
    }
    // Registering a body twice is refused.
    let again = w.dem.attach(
        &mut w.bodies,
        &mut w.colliders,
        handles[1].body,
        DemCollider::new(sq.clone(), 1.0),
    );
    assert!(matches!(again, Err(DemError::AlreadyRegistered(_))));
    assert_eq!(
        w.dem
            .unregister(&mut w.bodies, &mut w.colliders, handles[1].body)
            .unwrap(),
        handles[1]
    );
    assert!(matches!(
        w.dem
            .unregister(&mut w.bodies, &mut w.colliders, handles[1].body),
        Err(DemError::NotAGrain(_))
    ));
    assert_eq!(w.dem.index_of_body(handles[1].body), None);
    assert_eq!(w.dem.index_of_collider(handles[1].collider), None);
    for (k, h) in [
        (0, handles[0]),
        (1, handles[2]),
        (2, handles[3]),
        (3, handles[4]),
    ] {
        assert_eq!(w.dem.index_of_body(h.body), Some(k));
        assert_eq!(w.dem.index_of_collider(h.collider), Some(k));
    }
}

#[test]
fn teleport_rebuilds_candidates() {
    let mut w = world::World::new(stage(), 1e-3, V::ZERO);
    let sq = RoundedPolygon::rectangle(1.0, 1.0, 0.1).unwrap();
    let a = w
        .dem
        .insert_body(
            &mut w.bodies,
            &mut w.colliders,
            RigidBodyBuilder::dynamic(),
            DemCollider::new(sq.clone(), 1.0),
        )
        .unwrap();
    w.dem
        .insert_body(
            &mut w.bodies,
            &mut w.colliders,
            RigidBodyBuilder::dynamic().translation(V::new(10.0, 0.0)),
            DemCollider::new(sq, 1.0),
        )
        .unwrap();
    w.step();
    assert!(w.dem.candidate_pairs().is_empty());
    w.bodies[a.body].set_translation(V::new(9.0, 0.0), true);
    w.step();
    assert_eq!(w.dem.candidate_pairs(), &[(0, 1)]);
    assert!(w.dem.pair_energy() != 0.0 || w.dem.contact_records().iter().any(|c| c.applied));
}

/// A box of fixed DEM walls.
fn dem_box(w: &mut world::World, half_w: f64, h: f64) {
    let t = 0.3;
    for (c, hx, hy) in [
        (V::new(0.0, -t), half_w + t, t),
        (V::new(-half_w - t, h * 0.5), t, h * 0.5 + t),
        (V::new(half_w + t, h * 0.5), t, h * 0.5 + t),
    ] {
        w.dem
            .insert_body(
                &mut w.bodies,
                &mut w.colliders,
                RigidBodyBuilder::fixed().translation(c),
                DemCollider::new(
                    RoundedPolygon::rectangle(2.0 * hx, 2.0 * hy, 0.05).unwrap(),
                    1.0,
                ),
            )
            .unwrap();
    }
}

fn grain(k: usize) -> RoundedPolygon {
    match k % 3 {
        0 => RoundedPolygon::regular(6, 0.3, 0.05).unwrap(),
        1 => RoundedPolygon::rectangle(0.5, 0.4, 0.05).unwrap(),
        _ => RoundedPolygon::disk(0.3).unwrap(),
    }
}

#[test]
fn walls_hold_a_pile_under_gravity() {
    let mut w = world::World::new(stage(), 5e-4, V::new(0.0, -9.81));
    dem_box(&mut w, 3.0, 8.0);
    let mut grains = vec![];
    for k in 0..40 {
        let (ix, iy) = (k % 8, k / 8);
        let h = w
            .dem
            .insert_body(
                &mut w.bodies,
                &mut w.colliders,
                RigidBodyBuilder::dynamic()
                    .translation(V::new(-2.45 + 0.7 * ix as f64, 0.5 + 0.75 * iy as f64)),
                DemCollider::new(grain(k), 0.3),
            )
            .unwrap();
        grains.push(h);
    }
    for _ in 0..8000 {
        w.step();
    }
    let mut ke = 0.0;
    for h in &grains {
        let rb = &w.bodies[h.body];
        let p = rb.translation();
        assert!(p.y > 0.0 && p.x > -3.0 && p.x < 3.0, "grain escaped: {p:?}");
        ke += rb.kinetic_energy();
    }
    assert!(ke < 0.5, "pile did not settle: ke {ke}");
}

#[test]
fn pile_and_plain_rapier_bodies_interact_both_ways() {
    let mut w = world::World::new(stage(), 5e-4, V::new(0.0, -9.81));
    // an ordinary Rapier ground: DEM grains rest on it by Rapier's own contact
    let ground = w
        .bodies
        .insert(RigidBodyBuilder::fixed().translation(V::new(0.0, -0.5)));
    w.colliders
        .insert_with_parent(ColliderBuilder::cuboid(40.0, 0.5), ground, &mut w.bodies);
    let mut grains = vec![];
    for k in 0..12 {
        let h = w
            .dem
            .insert_body(
                &mut w.bodies,
                &mut w.colliders,
                RigidBodyBuilder::dynamic().translation(V::new(
                    -1.2 + 0.8 * (k % 4) as f64,
                    0.4 + 0.8 * (k / 4) as f64,
                )),
                DemCollider::new(grain(k), 0.3),
            )
            .unwrap();
        grains.push(h);
    }
    // an ordinary dynamic box dropped on the pile
    let boxh = w
        .bodies
        .insert(RigidBodyBuilder::dynamic().translation(V::new(0.0, 4.0)));
    w.colliders.insert_with_parent(
        ColliderBuilder::cuboid(0.6, 0.3).density(1.0),
        boxh,
        &mut w.bodies,
    );
    let mut pushed = false;
    for _ in 0..6000 {
        w.step();
        // the box presses the grains: some grain moves down/sideways after the impact
        if w.bodies[boxh].translation().y < 3.0 {
            pushed |= grains
                .iter()
                .any(|h| w.bodies[h.body].linvel().length() > 0.05);
        }
    }
    for h in &grains {
        let p = w.bodies[h.body].translation();
        assert!(p.y > 0.0, "a grain fell through the Rapier ground: {p:?}");
    }
    let top_grain = grains
        .iter()
        .map(|h| w.bodies[h.body].translation().y)
        .fold(f64::MIN, f64::max);
    let by = w.bodies[boxh].translation().y;
    assert!(by > 0.3 && by < 3.5, "box at {by}");
    // the box rests on the pile, not on the ground: it is above the lowest grains
    assert!(
        by > 0.6,
        "box sank through the pile: {by}, top grain {top_grain}"
    );
    assert!(pushed);
}

#[test]
fn kinematic_dem_paddle_pushes_grains() {
    let mut w = world::World::new(stage(), 5e-4, V::ZERO);
    let paddle = w
        .dem
        .insert_body(
            &mut w.bodies,
            &mut w.colliders,
            RigidBodyBuilder::kinematic_velocity_based()
                .translation(V::new(-2.0, 0.0))
                .linvel(V::new(1.0, 0.0)),
            DemCollider::new(RoundedPolygon::rectangle(0.3, 2.0, 0.05).unwrap(), 1.0),
        )
        .unwrap();
    let g = w
        .dem
        .insert_body(
            &mut w.bodies,
            &mut w.colliders,
            RigidBodyBuilder::dynamic(),
            DemCollider::new(grain(0), 0.3),
        )
        .unwrap();
    for _ in 0..4000 {
        w.step();
    }
    assert!(w.bodies[g.body].translation().x > 0.5, "grain not pushed");
    assert_eq!(w.bodies[paddle.body].linvel(), V::new(1.0, 0.0));
    assert_eq!(w.bodies[paddle.body].user_force(), V::ZERO);
}

#[test]
fn joint_on_a_dem_body_holds() {
    let mut w = world::World::new(stage(), 5e-4, V::new(0.0, -9.81));
    let anchor = w
        .bodies
        .insert(RigidBodyBuilder::fixed().translation(V::new(0.0, 3.0)));
    let bob = w
        .dem
        .insert_body(
            &mut w.bodies,
            &mut w.colliders,
            RigidBodyBuilder::dynamic().translation(V::new(1.5, 3.0)),
            DemCollider::new(grain(1), 0.5),
        )
        .unwrap();
    let joint = RevoluteJointBuilder::new()
        .local_anchor1(V::ZERO)
        .local_anchor2(V::new(-1.5, 0.0));
    w.joints.insert(anchor, bob.body, joint, true);
    let mut lowest = f64::MAX;
    for _ in 0..2000 {
        w.step();
        let p = w.bodies[bob.body].translation();
        lowest = lowest.min(p.y);
        let d = (p - V::new(0.0, 3.0)).length();
        assert!((d - 1.5).abs() < 0.02, "joint stretched: {d}");
    }
    assert!(lowest < 2.0, "pendulum did not swing");
}

#[test]
fn errors_are_typed() {
    let mut w = world::World::new(stage(), 1e-3, V::ZERO);
    let sq = RoundedPolygon::rectangle(1.0, 1.0, 0.1).unwrap();
    let e = w
        .dem
        .insert_body(
            &mut w.bodies,
            &mut w.colliders,
            RigidBodyBuilder::dynamic(),
            DemCollider::new(sq.clone(), -1.0),
        )
        .unwrap_err();
    assert!(matches!(e, DemError::Body(_)));
    let e = w
        .dem
        .insert_body(
            &mut w.bodies,
            &mut w.colliders,
            RigidBodyBuilder::dynamic(),
            DemCollider::new(sq.clone(), 1.0).izz(0.0),
        )
        .unwrap_err();
    assert!(matches!(e, DemError::Body(_)));
    let bent = RoundedPolygon {
        vertices: vec![
            nalgebra::Vector2::new(0.0, 0.0),
            nalgebra::Vector2::new(1.0, 0.0),
            nalgebra::Vector2::new(0.2, 0.2),
            nalgebra::Vector2::new(0.0, 1.0),
        ],
        rounded_radius: 0.1,
        enclosing_radius: 1.0,
    };
    let e = w
        .dem
        .insert_body(
            &mut w.bodies,
            &mut w.colliders,
            RigidBodyBuilder::dynamic(),
            DemCollider::new(bent, 1.0),
        )
        .unwrap_err();
    assert!(matches!(e, DemError::Shape(_)));
    let bodies_before = w.bodies.len();
    let mut bad = stage();
    let bad_group = DemSettings {
        dem_group: Some(32),
        ..Default::default()
    };
    assert_eq!(bad.set_settings(bad_group), Err(DemError::BadGroup(32)));
    // Unchecked at construction: refused at the first registration.
    let mut bad = DemStage::with_table(bad.model(), *bad.style(), bad.coeffs().clone(), bad_group);
    let e = bad
        .insert_body(
            &mut w.bodies,
            &mut w.colliders,
            RigidBodyBuilder::dynamic(),
            DemCollider::new(sq.clone(), 1.0),
        )
        .unwrap_err();
    assert_eq!(e, DemError::BadGroup(32));
    assert_eq!(w.bodies.len(), bodies_before, "nothing inserted on error");
    let h = w
        .dem
        .insert_body(
            &mut w.bodies,
            &mut w.colliders,
            RigidBodyBuilder::dynamic(),
            DemCollider::new(sq.clone(), 1.0),
        )
        .unwrap();
    let e = w
        .dem
        .attach(
            &mut w.bodies,
            &mut w.colliders,
            h.body,
            DemCollider::new(sq.clone(), 1.0),
        )
        .unwrap_err();
    assert!(matches!(e, DemError::AlreadyRegistered(_)));
    let angle = w.dem.insert_body(
        &mut w.bodies,
        &mut w.colliders,
        RigidBodyBuilder::dynamic().rotation(0.5),
        DemCollider::new(sq.clone(), 1.0).angle(1.0),
    );
    assert!(matches!(angle, Err(DemError::AngleMismatch { .. })));
    let mut islands = rapier2d_f64::prelude::IslandManager::new();
    let mut mb = rapier2d_f64::prelude::MultibodyJointSet::new();
    let mut soft = rapier2d_f64::prelude::SoftBodySet::new();
    w.bodies.remove(
        h.body,
        &mut islands,
        &mut w.colliders,
        &mut w.joints,
        &mut mb,
        &mut soft,
        true,
    );
    let e = w.dem.prepare_step(&mut w.bodies, V::ZERO).unwrap_err();
    assert!(matches!(e, DemError::MissingBody(_)));
    assert!(w
        .dem
        .unregister(&mut w.bodies, &mut w.colliders, h.body)
        .is_ok());
    assert!(w.dem.prepare_step(&mut w.bodies, V::ZERO).is_ok());
    assert!(DemStage::new(
        PairStyle {
            delta_ua: 0.0,
            ..style().0
        },
        style().1
    )
    .is_err());
    let _ = (Body::new(sq, 1.0).unwrap(), CoeffTable::new(1, style().1));
}

/// The Rapier stage on a thread pool (a scene above the 2,048-body threshold, where the
/// whole step runs on the pool) moves every grain exactly as on one thread.
#[test]
fn threads_do_not_change_the_rapier_engine() {
    let scene = dense_scene(50, 50, 11, -1.0, 40);
    let run = |threads: usize| {
        let settings = DemSettings {
            threads,
            ..DemSettings::default()
        };
        rapier_dem::app::rapier_f64::run_scene_with(&scene_of(&scene), spec_of(&scene), settings)
            .unwrap()
    };
    let one = run(1);
    assert!(has_contacts(&one));
    assert!(one.snapshots.last().unwrap().pe != 0.0);
    for threads in [2, 3] {
        let many = run(threads);
        for (a, b) in one.snapshots.iter().zip(&many.snapshots) {
            assert_eq!(a.pe.to_bits(), b.pe.to_bits(), "step {}", a.step);
            for (x, y) in a.bodies.iter().zip(&b.bodies) {
                assert_eq!(x.center, y.center, "step {}", a.step);
                assert_eq!(x.theta.to_bits(), y.theta.to_bits());
                assert_eq!(x.velocity, y.velocity);
                assert_eq!(x.omega.to_bits(), y.omega.to_bits());
            }
        }
        assert_eq!(one.snapshots.len(), many.snapshots.len());
    }
}
