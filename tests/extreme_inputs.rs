//! Valid but extreme scenes finish in time proportional to their work: coordinates at
//! ±1e308, a run whose state overflows, an empty scene, a single body, all bodies at one
//! point — for `forces`, `run` (every engine), `bench` and the Rapier stage API.
//!
//! The CLI runs as a child process that is killed after [`LIMIT`]; a stage call runs on a
//! thread that must answer within it. A blow-up is refused with exit 2 (or a typed error)
//! naming the first non-finite body; anything else prints finite numbers.

use std::io::Read;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

/// How long any one command or stage call may take (they take milliseconds when correct).
const LIMIT: Duration = Duration::from_secs(30);

struct Outcome {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rapier-dem-extreme-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Runs `rapier-dem ARGS` on `scene` (written to a file named after `name`), killing it after
/// [`LIMIT`]. Output goes to files, so a large output cannot block the child.
fn cli(name: &str, scene: &Value, args: &[&str]) -> Outcome {
    let tag: String = args.join("-").replace(' ', "_");
    let path = temp(&format!("{name}-{tag}.json"));
    std::fs::write(&path, scene.to_string()).unwrap();
    let (out_path, err_path) = (path.with_extension("out"), path.with_extension("err"));
    let mut full: Vec<String> = vec![args[0].to_string(), path.display().to_string()];
    full.extend(args[1..].iter().map(|s| s.to_string()));
    let mut child = Command::new(env!("CARGO_BIN_EXE_rapier-dem"))
        .args(&full)
        .stdout(Stdio::from(std::fs::File::create(&out_path).unwrap()))
        .stderr(Stdio::from(std::fs::File::create(&err_path).unwrap()))
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("rapier-dem {full:?} ({name}) did not finish in {LIMIT:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let read = |p: &PathBuf| {
        let mut s = String::new();
        std::fs::File::open(p)
            .unwrap()
            .read_to_string(&mut s)
            .unwrap();
        s
    };
    let out = Outcome {
        code: status.code(),
        stdout: read(&out_path),
        stderr: read(&err_path),
    };
    for p in [&path, &out_path, &err_path] {
        let _ = std::fs::remove_file(p);
    }
    out
}

fn disk(x: f64, y: f64, v: [f64; 2]) -> Value {
    json!({"center": [x, y], "vertices": [[0, 0]], "rounded_radius": 0.5, "mass": 1.0,
           "velocity": v})
}

fn square(x: f64, y: f64) -> Value {
    json!({"center": [x, y], "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
           "rounded_radius": 0.1, "mass": 1.0, "velocity": [0.1, -0.2], "omega": 0.3})
}

fn scene(model: &str, bodies: Vec<Value>, dt: f64) -> Value {
    json!({
        "model": model,
        "params": {"c_n": 0.1, "c_t": 0.1, "mu": 0.1, "delta_ua": 0.5, "cutoff": 0.1,
                   "k_n": 100.0, "k_na": 2.0},
        "gravity": [0.0, -1.0],
        "bodies": bodies,
        "steps": 200, "dt": dt, "snapshot_every": 50
    })
}

/// The scenes that must run to the end with finite output.
fn finite_scenes() -> Vec<(&'static str, Value)> {
    let mut v = vec![];
    for model in ["lammps-2025", "fraige"] {
        v.push((
            "far-apart",
            scene(
                model,
                vec![disk(-1e308, 0.0, [1.0, 0.0]), disk(1e308, 0.0, [-1.0, 0.0])],
                1e-3,
            ),
        ));
        v.push((
            "far-corners",
            scene(
                model,
                vec![
                    disk(-1.7e308, -1.7e308, [0.0, 0.0]),
                    disk(1.7e308, 1.7e308, [0.0, 0.0]),
                    disk(-1.7e308, 1.7e308, [0.0, 0.0]),
                    disk(0.0, 0.0, [0.0, 0.0]),
                    disk(0.9, 0.0, [0.0, 0.0]),
                ],
                1e-3,
            ),
        ));
        v.push(("empty", scene(model, vec![], 1e-3)));
        v.push(("single", scene(model, vec![square(0.0, 0.0)], 1e-3)));
        // All at one point: the law's degenerate case, finite forces (no blow-up at this dt).
        v.push((
            "one-point",
            scene(model, (0..40).map(|_| square(2.0, 3.0)).collect(), 1e-5),
        ));
    }
    v
}

/// The scene whose state overflows: body 1 moves by 1e308 · 1e3 in the first step; body 0
/// follows a step later, so (in the kernel) no finite body is left.
fn overflowing(model: &str) -> Value {
    let mut s = scene(
        model,
        vec![disk(0.0, 0.0, [0.0, 1e305]), disk(5.0, 0.0, [1e308, 0.0])],
        1e3,
    );
    s["gravity"] = json!([0.0, -1e300]);
    s
}

fn all_finite(v: &Value) -> bool {
    match v {
        Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        Value::Array(a) => a.iter().all(all_finite),
        Value::Object(o) => o.values().all(all_finite),
        _ => true,
    }
}

fn expect_ok(name: &str, args: &[&str], o: &Outcome) -> Value {
    assert_eq!(
        o.code,
        Some(0),
        "{name} {args:?}: exit {:?}, stderr {}",
        o.code,
        o.stderr
    );
    if args[0] == "bench" {
        assert!(o.stdout.contains("body-steps/s"), "{name}: {}", o.stdout);
        return Value::Null;
    }
    let v: Value = serde_json::from_str(&o.stdout)
        .unwrap_or_else(|e| panic!("{name} {args:?}: bad JSON ({e}): {}", o.stdout));
    assert!(all_finite(&v), "{name} {args:?}: non-finite output");
    v
}

const ENGINES: [&str; 3] = ["kernel", "rapier", "rapier-f32"];

#[test]
fn forces_finish_on_extreme_scenes() {
    for (name, s) in finite_scenes() {
        let out = expect_ok(name, &["forces"], &cli(name, &s, &["forces"]));
        let n = s["bodies"].as_array().unwrap().len();
        assert_eq!(out["bodies"].as_array().unwrap().len(), n, "{name}");
    }
}

/// Rapier f32 holds no coordinate beyond ±3.4e38: such a scene is refused, naming body 0.
fn beyond_f32(name: &str, engine: &str) -> bool {
    engine == "rapier-f32" && name.starts_with("far")
}

#[test]
fn runs_finish_on_extreme_scenes_with_every_engine() {
    for (name, s) in finite_scenes() {
        for engine in ENGINES {
            let args = ["run", "--engine", engine];
            let o = cli(name, &s, &args);
            if beyond_f32(name, engine) {
                expect_blow_up(name, &args, &o, 0);
                continue;
            }
            let out = expect_ok(name, &args, &o);
            let snaps = out["snapshots"].as_array().unwrap();
            assert_eq!(snaps.last().unwrap()["step"], 200, "{name} {engine}");
        }
    }
}

#[test]
fn bench_finishes_on_extreme_scenes() {
    for (name, s) in finite_scenes() {
        for engine in ENGINES {
            let args = ["bench", "--engine", engine, "--steps", "100"];
            let o = cli(name, &s, &args);
            if beyond_f32(name, engine) {
                expect_blow_up(name, &args, &o, 0);
            } else {
                expect_ok(name, &args, &o);
            }
        }
    }
}

/// A blow-up is refused: exit 2, one line naming the first non-finite body, nothing on stdout.
fn expect_blow_up(name: &str, args: &[&str], o: &Outcome, body: usize) {
    assert_eq!(
        o.code,
        Some(2),
        "{name} {args:?}: exit {:?}, stderr {}",
        o.code,
        o.stderr
    );
    assert!(o.stdout.is_empty(), "{name} {args:?}: stdout {}", o.stdout);
    assert_eq!(o.stderr.trim_end().lines().count(), 1, "{}", o.stderr);
    let named = [format!("bodies[{body}]"), format!("body {body}")];
    assert!(
        named.iter().any(|n| o.stderr.contains(n.as_str())) && o.stderr.contains("non-finite"),
        "{name} {args:?}: the message should name body {body} as non-finite: {}",
        o.stderr
    );
}

#[test]
fn overflowing_runs_stop_with_exit_2_naming_the_body() {
    for model in ["lammps-2025", "fraige"] {
        let s = overflowing(model);
        for engine in ENGINES {
            // In f32 body 0's velocity (1e305) is infinite already: refused before any step.
            let first = if engine == "rapier-f32" { 0 } else { 1 };
            let args = ["run", "--engine", engine];
            expect_blow_up(model, &args, &cli(model, &s, &args), first);
            let args = ["bench", "--engine", engine, "--steps", "100000"];
            expect_blow_up(model, &args, &cli(model, &s, &args), first);
        }
        // Many snapshot-free steps after the blow-up must not be run at all.
        let mut long = s.clone();
        long["steps"] = json!(1_000_000_000u64);
        long["snapshot_every"] = json!(1_000_000_000u64);
        let args = ["run", "--engine", "kernel"];
        expect_blow_up(model, &args, &cli("long", &long, &args), 1);
    }
}

#[test]
fn forces_that_overflow_are_refused_naming_the_body() {
    // Two disks of radius 5 overlapping by 9 with k_n = 1e308: the force overflows.
    let mut s = scene(
        "lammps-2025",
        vec![
            disk(50.0, 0.0, [0.0, 0.0]),
            disk(0.0, 0.0, [0.0, 0.0]),
            disk(1.0, 0.0, [0.0, 0.0]),
        ],
        1e-3,
    );
    s["bodies"][1]["rounded_radius"] = json!(5.0);
    s["bodies"][2]["rounded_radius"] = json!(5.0);
    s["params"]["k_n"] = json!(1e308);
    let o = cli("force-overflow", &s, &["forces"]);
    expect_blow_up("force-overflow", &["forces"], &o, 1);
}

/// Runs `f` on a thread and fails if it does not return within [`LIMIT`].
fn within_limit<T: Send + 'static>(what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(LIMIT)
        .unwrap_or_else(|_| panic!("{what} did not return in {LIMIT:?}"))
}

#[cfg(feature = "f64")]
mod stage {
    use super::*;
    use rapier2d_f64::prelude::*;
    use rapier_dem::kernel::{Model, PairCoeff, PairStyle, RoundedPolygon};
    use rapier_dem::rapier::f64::{dem_integration_parameters, DemCollider, DemStage};
    use rapier_dem::rapier::DemError;

    struct World {
        dem: DemStage,
        bodies: RigidBodySet,
        colliders: ColliderSet,
        grains: Vec<RigidBodyHandle>,
        params: IntegrationParameters,
        gravity: Vector,
        pipeline: PhysicsPipeline,
        islands: IslandManager,
        broad: BroadPhaseBvh,
        narrow: NarrowPhase,
        joints: ImpulseJointSet,
        multibody: MultibodyJointSet,
        soft: SoftBodySet,
        ccd: CCDSolver,
    }

    impl World {
        fn new(model: Model, grains: &[(Vector, Vector)], dt: f64, gravity: Vector) -> Self {
            let style = PairStyle {
                c_n: 0.1,
                c_t: 0.1,
                mu: 0.1,
                delta_ua: 0.5,
                cutoff: 0.1,
            };
            let coeff = PairCoeff {
                k_n: 100.0,
                k_na: 2.0,
            };
            let mut w = Self {
                dem: DemStage::with_model(model, style, coeff).unwrap(),
                bodies: RigidBodySet::new(),
                colliders: ColliderSet::new(),
                grains: vec![],
                params: dem_integration_parameters(dt),
                gravity,
                pipeline: PhysicsPipeline::new(),
                islands: IslandManager::new(),
                broad: BroadPhaseBvh::new(),
                narrow: NarrowPhase::new(),
                joints: ImpulseJointSet::new(),
                multibody: MultibodyJointSet::new(),
                soft: SoftBodySet::new(),
                ccd: CCDSolver::new(),
            };
            for &(x, v) in grains {
                let h = w
                    .dem
                    .insert_body(
                        &mut w.bodies,
                        &mut w.colliders,
                        RigidBodyBuilder::dynamic().translation(x).linvel(v),
                        DemCollider::new(RoundedPolygon::rectangle(1.0, 1.0, 0.1).unwrap(), 1.0),
                    )
                    .unwrap();
                w.grains.push(h.body);
            }
            w
        }

        fn step(&mut self) -> Result<(), DemError> {
            self.dem.step(
                &mut self.pipeline,
                self.gravity,
                &self.params,
                &mut self.islands,
                &mut self.broad,
                &mut self.narrow,
                &mut self.bodies,
                &mut self.colliders,
                &mut self.joints,
                &mut self.multibody,
                &mut self.soft,
                &mut self.ccd,
                &(),
                &(),
            )
        }
    }

    fn v(x: f64, y: f64) -> Vector {
        Vector::new(x, y)
    }

    #[test]
    fn stage_steps_extreme_worlds() {
        for model in [Model::Lammps2025, Model::Fraige] {
            let cases: Vec<(&str, Vec<(Vector, Vector)>)> = vec![
                (
                    "far-apart",
                    vec![(v(-1e308, 0.0), v(1.0, 0.0)), (v(1e308, 0.0), v(-1.0, 0.0))],
                ),
                ("empty", vec![]),
                ("single", vec![(v(0.0, 0.0), v(0.1, 0.0))]),
                ("one-point", vec![(v(1.0, 1.0), v(0.0, 0.0)); 30]),
            ];
            for (name, grains) in cases {
                let n = grains.len();
                let states = within_limit(name, move || {
                    let mut w = World::new(model, &grains, 1e-5, v(0.0, -1.0));
                    for _ in 0..100 {
                        w.step().unwrap();
                    }
                    w.dem.evaluate(&w.bodies).unwrap();
                    (0..w.dem.len())
                        .map(|k| w.dem.state(k, &w.bodies, w.gravity, w.params.dt).unwrap())
                        .collect::<Vec<_>>()
                });
                assert_eq!(states.len(), n);
                for s in states {
                    assert!(s.validate().is_ok(), "{model:?} {name}: {s:?}");
                }
            }
        }
    }

    #[test]
    fn stage_reports_the_first_non_finite_grain() {
        for model in [Model::Lammps2025, Model::Fraige] {
            let (err, grain) = within_limit("overflow", move || {
                let grains = [(v(0.0, 0.0), v(0.0, 1e305)), (v(5.0, 0.0), v(1e308, 0.0))];
                let mut w = World::new(model, &grains, 1e3, v(0.0, -1e300));
                let mut err = None;
                for _ in 0..1000 {
                    if let Err(e) = w.step() {
                        err = Some(e);
                        break;
                    }
                }
                // Stepping on (Rapier has disabled the grains it rolled back) answers at once.
                for _ in 0..1000 {
                    let _ = w.step();
                }
                (err, w.grains[1])
            });
            match err {
                Some(DemError::NonFinite { index, body, .. }) => {
                    assert_eq!(index, 1, "{model:?}");
                    assert_eq!(body, grain.into_raw_parts(), "{model:?}");
                }
                other => panic!("{model:?}: expected DemError::NonFinite, got {other:?}"),
            }
        }
    }
}
