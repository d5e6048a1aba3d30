//! Fuzzing of `rapier-dem run` on arbitrary small scenes (stable toolchain, proptest
//! generators, a time budget).
//!
//! Each case generates a scene of 1 to 8 bodies (disks, rods, regular and irregular convex
//! polygons, random vertex lists that may be invalid; masses, sizes, velocities and
//! coefficients over many decades, zeros included; any law, friction history with or without
//! k_t, per-type coefficients, gravity, sometimes a periodic box, fixed bodies), a few steps
//! (at most 40) of a time step from 1e-7 to 10, then up to two mutations of its tree (as
//! `tests/fuzz_scene.rs`, `steps` left alone so that every run stays short), and runs it
//! through one of the three engines (kernel, rapier, rapier-f32) as a child process killed
//! after a per-case timeout. Invariants: exit 0 with finite snapshots (step 0, every
//! `snapshot_every`, the last; one state per body), or exit 2 with one error line on stderr
//! (a blow-up is refused, naming the body); never a panic, a signal or a hang.
//!
//! `RAPIER_DEM_FUZZ_SECONDS` sets the budget (default a few seconds), `RAPIER_DEM_FUZZ_SEED` the
//! seed (fixed by default, `clock` explores); a failure prints the minimal scene and writes it under `target/fuzz-failures/`.

#[path = "common/fuzz.rs"]
mod fuzz;
#[path = "common/fuzz_loop.rs"]
mod fuzz_loop;

use fuzz::{check_contract, mutation, run_cli, scratch, Mutation, J};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use serde_json::{json, Value};

/// A float over many decades, with zeros, negatives (sometimes) and specials.
fn decades(lo: f64, hi: f64, negative: bool) -> impl Strategy<Value = f64> {
    let (a, b) = (lo.log10(), hi.log10());
    prop_oneof![
        40 => (a..b).prop_map(|e| 10f64.powf(e)),
        1 => Just(0.0),
        1 => Just(if negative { -1.0 } else { 1.0 }),
        2 => prop_oneof![Just(1e-300), Just(1e300), Just(f64::MIN_POSITIVE), Just(1e30)],
    ]
}

/// A body shape as scene keys: (vertices, rounded_radius).
fn shape() -> impl Strategy<Value = (Vec<[f64; 2]>, f64)> {
    let rr = prop_oneof![4 => 0.01f64..0.3, 1 => Just(0.0), 1 => decades(1e-6, 10.0, false)];
    prop_oneof![
        // disk
        8 => decades(1e-3, 5.0, false).prop_map(|r| (vec![[0.0, 0.0]], r)),
        // rod
        5 => (0.05f64..2.0, rr.clone(), -3.0f64..3.0).prop_map(|(l, r, a)| {
            let (c, s) = (0.5 * l * a.cos(), 0.5 * l * a.sin());
            (vec![[-c, -s], [c, s]], r)
        }),
        // regular polygon
        8 => (3usize..9, 0.1f64..0.8, rr.clone()).prop_map(|(n, c, r)| {
            let v = (0..n)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / n as f64;
                    [c * a.cos(), c * a.sin()]
                })
                .collect();
            (v, r)
        }),
        // irregular convex polygon: sorted angles on an ellipse
        5 => (prop::collection::vec(0.05f64..0.95, 3..8), 0.1f64..0.7, 0.1f64..0.7, rr.clone())
            .prop_map(|(f, ax, ay, r)| {
                let n = f.len();
                let v = f
                    .iter()
                    .enumerate()
                    .map(|(k, t)| {
                        let a = (k as f64 + t) * std::f64::consts::TAU / n as f64;
                        [ax * a.cos(), ay * a.sin()]
                    })
                    .collect();
                (v, r)
            }),
        // tiny or huge scaled polygons
        2 => (decades(1e-9, 1e9, false), rr.clone()).prop_map(|(s, r)| {
            (vec![[-s, -s], [s, -s], [s, s], [-s, s]], r)
        }),
        // any vertex list (often not a valid polygon)
        1 => (prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 0..6), rr)
            .prop_map(|(v, r)| (v.into_iter().map(|(x, y)| [x, y]).collect(), r)),
    ]
}

fn body() -> impl Strategy<Value = Value> {
    (
        shape(),
        (-2.5f64..2.5, -2.5f64..2.5),
        prop::option::of(-7.0f64..7.0),
        prop_oneof![4 => (-2.0f64..2.0, -2.0f64..2.0), 1 => (-1e4f64..1e4, -1e4f64..1e4)],
        prop::option::of(-10.0f64..10.0),
        decades(1e-4, 1e4, true),
        prop::option::weighted(0.2, decades(1e-6, 1e3, true)),
        prop::option::weighted(0.3, 1i64..5),
        prop::option::weighted(0.2, any::<bool>()),
    )
        .prop_map(|((v, rr), c, th, vel, om, m, izz, ty, fixed)| {
            let mut b = json!({"center": [c.0, c.1], "vertices": v, "rounded_radius": rr,
                               "mass": m, "velocity": [vel.0, vel.1]});
            if let Some(t) = th {
                b["theta"] = json!(t);
            }
            if let Some(o) = om {
                b["omega"] = json!(o);
            }
            if let Some(i) = izz {
                b["izz"] = json!(i);
            }
            if let Some(t) = ty {
                b["type"] = json!(t);
            }
            if let Some(f) = fixed {
                b["fixed"] = json!(f);
            }
            b
        })
}

/// A scene generator: an arbitrary small scene (mostly valid).
#[derive(Debug, Clone)]
struct Case {
    scene: Value,
    mutations: Vec<Mutation>,
    engine: &'static str,
}

impl Case {
    fn text(&self) -> String {
        let mut doc = J::from_value(&self.scene);
        for m in &self.mutations {
            m.apply(&mut doc, &["steps"]);
        }
        doc.text()
    }
}

fn case() -> impl Strategy<Value = Case> {
    let model = prop::sample::select(
        &[
            None,
            Some("fraige"),
            Some("lammps-develop"),
            Some("lammps-2025"),
        ][..],
    );
    let params = (
        decades(1e-3, 1e3, true),
        decades(1e-3, 1e3, true),
        prop_oneof![3 => 0.0f64..1.0, 1 => decades(1e-3, 1e3, true)],
        decades(1e-3, 10.0, true),
        prop_oneof![3 => 0.0f64..0.5, 1 => Just(0.0), 1 => decades(1e-3, 10.0, true)],
        decades(1e-2, 1e7, true),
        prop_oneof![2 => Just(0.0), 3 => decades(1e-3, 1e3, true)],
    );
    let pair_coeff = prop::collection::vec(
        (
            1i64..5,
            1i64..5,
            decades(1e-2, 1e6, true),
            decades(1e-3, 1e3, true),
            prop::option::weighted(0.3, decades(1e-3, 1e6, true)),
        ),
        0..3,
    );
    let history = prop::option::weighted(0.5, prop::option::of(decades(1e-2, 1e6, true)));
    let gravity = prop::option::of(prop_oneof![
        3 => (-10.0f64..10.0, -10.0f64..10.0),
        1 => (-1e6f64..1e6, -1e6f64..1e6)
    ]);
    let periodic = prop::option::weighted(
        0.15,
        (1.0f64..12.0, 1.0f64..12.0, any::<bool>(), any::<bool>()),
    );
    let run = (
        0i64..40,
        prop_oneof![6 => decades(1e-6, 1e-2, false), 1 => decades(1e-7, 10.0, true)],
        1i64..12,
    );
    let engine = prop::sample::select(&["kernel", "rapier", "rapier-f32"][..]);
    (
        (model, params, pair_coeff, history, gravity, periodic),
        prop::collection::vec(body(), 1..9),
        run,
        engine,
        prop_oneof![3 => Just(vec![]), 1 => prop::collection::vec(mutation(), 1..3)],
    )
        .prop_map(
            |((model, p, pc, hist, g, pbox), bodies, (steps, dt, every), engine, mutations)| {
                let mut s = json!({
                    "params": {"c_n": p.0, "c_t": p.1, "mu": p.2, "delta_ua": p.3, "cutoff": p.4,
                               "k_n": p.5, "k_na": p.6},
                    "bodies": bodies,
                    "steps": steps, "dt": dt, "snapshot_every": every
                });
                if let Some(m) = model {
                    s["model"] = json!(m);
                }
                if !pc.is_empty() {
                    s["pair_coeff"] = Value::Array(
                        pc.iter()
                            .map(|(i, j, k_n, k_na, k_t)| {
                                let mut e = json!({"types": [i, j], "k_n": k_n, "k_na": k_na});
                                if let (Some(k), Some(_)) = (k_t, &hist) {
                                    e["k_t"] = json!(k);
                                }
                                e
                            })
                            .collect(),
                    );
                }
                if let Some(h) = hist {
                    s["history"] = match h {
                        Some(k) => json!({"k_t": k}),
                        None => json!({}),
                    };
                }
                if let Some((gx, gy)) = g {
                    s["gravity"] = json!([gx, gy]);
                }
                if let Some((lx, ly, px, py)) = pbox {
                    s["box"] = json!({"lo": [-0.5 * lx, -0.5 * ly], "hi": [0.5 * lx, 0.5 * ly],
                                      "periodic": [px, py]});
                }
                Case {
                    scene: s,
                    mutations,
                    engine,
                }
            },
        )
}

/// A run of a generated scene: exit 0 with finite snapshots of every body, or exit 2.
fn check(dir: &std::path::Path, case: Case) -> Result<(), TestCaseError> {
    let text = case.text();
    let o = run_cli(dir, "run", &text, &["--engine", case.engine]).map_err(TestCaseError::fail)?;
    let out = check_contract(&o).map_err(TestCaseError::fail)?;
    if let Some(v) = out {
        let scene: Value = serde_json::from_str(&text)
            .map_err(|e| TestCaseError::fail(format!("accepted, but not JSON: {e}")))?;
        let n = scene["bodies"].as_array().map_or(0, |b| b.len());
        let (steps, every) = (
            scene["steps"].as_u64().unwrap_or(0),
            scene["snapshot_every"].as_u64().unwrap_or(1).max(1),
        );
        let expected = 1 + steps / every + u64::from(steps % every != 0);
        let snaps = v["snapshots"].as_array().cloned().unwrap_or_default();
        if snaps.len() as u64 != expected {
            return Err(TestCaseError::fail(format!(
                "{} snapshots, expected {expected} ({steps} steps, every {every})",
                snaps.len()
            )));
        }
        for s in &snaps {
            if s["bodies"].as_array().map_or(usize::MAX, |b| b.len()) != n {
                return Err(TestCaseError::fail(format!(
                    "a snapshot without one state per body ({n}): {s}"
                )));
            }
        }
    }
    Ok(())
}

#[test]
fn fuzz_runs_of_small_scenes() {
    let dir = scratch("fuzz-run");
    let n = fuzz_loop::fuzz(
        "fuzz_run",
        case(),
        32,
        |c| {
            format!(
                "rapier-dem run FILE --engine {}\nFILE:\n{}",
                c.engine,
                c.text()
            )
        },
        |c| check(&dir, c),
    );
    let _ = std::fs::remove_dir_all(&dir);
    assert!(n > 0);
}
