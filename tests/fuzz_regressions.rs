//! Every input the fuzzers (`tests/fuzz_scene.rs`, `tests/fuzz_run.rs`, `tests/fuzz_stage.rs`)
//! found to break the program's contract, minimised, as a named test: each ran into a panic,
//! a hang or a non-finite output before its fix and must now give exit 0 with finite numbers
//! or exit 2 (the CLI), or `Ok` with finite states or a typed error (the API).

#[path = "common/fuzz.rs"]
mod fuzz;

use fuzz::{check_contract, run_cli, scratch};
use nalgebra::Vector2;
use serde_json::{json, Value};

/// Runs `rapier-dem VERB` on `scene` with every engine given, asserting the contract.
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
