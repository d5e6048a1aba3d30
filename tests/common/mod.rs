//! Shared test helpers: fixtures, tolerances, a tiny deterministic PRNG.
#![allow(dead_code)]

use std::path::PathBuf;

use nalgebra::Vector2;
use rapier_dem::app::run::{ForcesOutput, RunOutput};
use rapier_dem::app::scene::Scene;
use rapier_dem::kernel::RoundedPolygon;
use serde_json::Value;

/// Root of the LAMMPS 2025 fixtures.
pub fn fixture_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/lammps-2025")
}

/// Reads a fixture JSON file (panics with the path if missing: fixtures are part of the repo).
pub fn read_fixture(rel: &str) -> Value {
    read_fixture_in("lammps-2025", rel)
}

/// Reads `tests/fixtures/SET/REL` (a fixture set: `lammps-2025`, `lammps-develop`, ...).
pub fn read_fixture_in(set: &str, rel: &str) -> Value {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(set)
        .join(rel);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("fixture {} missing: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("fixture {}: {e}", path.display()))
}

/// Parses the `scene` member of a fixture case.
pub fn scene_of(case: &Value, name: &str) -> Scene {
    let text = serde_json::to_string(&case["scene"]).unwrap();
    Scene::from_json(&text, name).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Largest |value| of a quantity, at least 1 (the tolerance scale).
pub fn scale(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().map(f64::abs).fold(1.0, f64::max)
}

/// Compares forces: fx/fy, tz and pe separately, each within `tol`·max(1, largest |value|).
/// Returns a description of the first mismatch.
pub fn compare_forces(ours: &ForcesOutput, theirs: &ForcesOutput, tol: f64) -> Result<f64, String> {
    if ours.bodies.len() != theirs.bodies.len() {
        return Err(format!(
            "{} bodies vs {}",
            ours.bodies.len(),
            theirs.bodies.len()
        ));
    }
    let fs = scale(theirs.bodies.iter().flat_map(|b| [b.fx, b.fy]));
    let ts = scale(theirs.bodies.iter().map(|b| b.tz));
    let es = scale([theirs.pe]);
    let mut worst: f64 = 0.0;
    for (k, (a, b)) in ours.bodies.iter().zip(&theirs.bodies).enumerate() {
        for (what, x, y, s) in [
            ("fx", a.fx, b.fx, fs),
            ("fy", a.fy, b.fy, fs),
            ("tz", a.tz, b.tz, ts),
        ] {
            let err = (x - y).abs() / s;
            worst = worst.max(err);
            if err.is_nan() || err > tol {
                return Err(format!(
                    "body {k} {what}: ours {x} lammps {y} (rel err {err:.3e})"
                ));
            }
        }
    }
    let err = (ours.pe - theirs.pe).abs() / es;
    worst = worst.max(err);
    if err.is_nan() || err > tol {
        return Err(format!(
            "pe: ours {} lammps {} (rel err {err:.3e})",
            ours.pe, theirs.pe
        ));
    }
    Ok(worst)
}

/// Compares trajectories snapshot by snapshot up to `max_step`: positions and angles within
/// `tol_x`, velocities and ω within `tol_v` (absolute). Returns the worst (x, v) errors.
pub fn compare_runs(
    ours: &RunOutput,
    theirs: &RunOutput,
    max_step: u64,
    tol_x: f64,
    tol_v: f64,
) -> Result<(f64, f64), String> {
    let mut worst = (0.0f64, 0.0f64);
    let mut compared = 0;
    for t in theirs.snapshots.iter().filter(|s| s.step <= max_step) {
        let o = ours
            .snapshots
            .iter()
            .find(|s| s.step == t.step)
            .ok_or_else(|| format!("no snapshot at step {}", t.step))?;
        for (k, (a, b)) in o.bodies.iter().zip(&t.bodies).enumerate() {
            let ex = [
                (a.center[0] - b.center[0]).abs(),
                (a.center[1] - b.center[1]).abs(),
                (a.theta - b.theta).abs(),
            ];
            let ev = [
                (a.velocity[0] - b.velocity[0]).abs(),
                (a.velocity[1] - b.velocity[1]).abs(),
                (a.omega - b.omega).abs(),
            ];
            let (mx, mv) = (
                ex.iter().cloned().fold(0.0, f64::max),
                ev.iter().cloned().fold(0.0, f64::max),
            );
            worst.0 = worst.0.max(mx);
            worst.1 = worst.1.max(mv);
            if mx.is_nan() || mv.is_nan() || mx > tol_x || mv > tol_v {
                return Err(format!(
                    "step {} body {k}: position/angle err {mx:.3e}, velocity/omega err {mv:.3e}",
                    t.step
                ));
            }
        }
        compared += 1;
    }
    if compared < 2 {
        return Err(format!("only {compared} snapshots compared"));
    }
    Ok(worst)
}

/// SplitMix64: a tiny deterministic generator for property tests.
pub struct Rng(pub u64);

impl Rng {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn f(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.f()
    }
    /// Uniform integer in [0, n).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// A random shape of kind `kind`: 0 disk, 1 rod, 2 regular 3- to 6-gon, 3 rectangle, else an
/// irregular strictly convex polygon (sorted random angles on a random ellipse).
pub fn random_shape(rng: &mut Rng, kind: usize) -> RoundedPolygon {
    let rr = rng.range(0.05, 0.3);
    match kind {
        0 => RoundedPolygon::disk(rng.range(0.2, 0.6)).unwrap(),
        1 => RoundedPolygon::rod(rng.range(0.4, 1.2), rr).unwrap(),
        2 => RoundedPolygon::regular(3 + rng.below(4), rng.range(0.3, 0.6), rr).unwrap(),
        3 => RoundedPolygon::rectangle(rng.range(0.4, 1.0), rng.range(0.4, 1.0), rr).unwrap(),
        _ => {
            // irregular convex: sorted random angles on an ellipse
            let n = 3 + rng.below(5);
            let mut a: Vec<f64> = (0..n)
                .map(|k| (k as f64 + rng.range(0.1, 0.9)) * std::f64::consts::TAU / n as f64)
                .collect();
            a.sort_by(|x, y| x.partial_cmp(y).unwrap());
            let (ax, ay) = (rng.range(0.3, 0.6), rng.range(0.3, 0.6));
            RoundedPolygon::new(
                a.iter()
                    .map(|t| Vector2::new(ax * t.cos(), ay * t.sin()))
                    .collect(),
                rr,
            )
            .unwrap()
        }
    }
}

/// A dense random packing: bodies on a jittered grid of pitch ~1, overlapping and cohesive.
pub fn random_scene(
    seed: u64,
    n: usize,
) -> (
    Vec<rapier_dem::kernel::Body>,
    Vec<rapier_dem::kernel::BodyState>,
    rapier_dem::kernel::PairStyle,
    rapier_dem::kernel::CoeffTable,
) {
    use rapier_dem::kernel::{Body, BodyState, CoeffTable, PairCoeff, PairStyle};
    let mut rng = Rng(seed);
    let side = (n as f64).sqrt().ceil() as usize;
    let mut bodies = vec![];
    let mut states = vec![];
    for k in 0..n {
        let kind = rng.below(6);
        let shape = random_shape(&mut rng, kind);
        let mass = rng.range(0.5, 2.0);
        let body = Body::new(shape, mass)
            .unwrap()
            .with_type(1 + rng.below(2) as u32);
        bodies.push(body);
        states.push(BodyState {
            center: Vector2::new(
                (k % side) as f64 * 1.05 + rng.range(-0.15, 0.15),
                (k / side) as f64 * 1.05 + rng.range(-0.15, 0.15),
            ),
            theta: rng.range(-3.0, 3.0),
            velocity: Vector2::new(rng.range(-0.5, 0.5), rng.range(-0.5, 0.5)),
            omega: rng.range(-1.0, 1.0),
        });
    }
    let style = PairStyle {
        c_n: 0.3,
        c_t: 0.2,
        mu: 0.2,
        delta_ua: 0.5,
        cutoff: 0.1,
    };
    let mut coeffs = CoeffTable::new(
        2,
        PairCoeff {
            k_n: 100.0,
            k_na: 2.0,
        },
    );
    coeffs.set(
        1,
        2,
        PairCoeff {
            k_n: 60.0,
            k_na: 1.0,
        },
    );
    (bodies, states, style, coeffs)
}

/// External programs some tests need (LAMMPS, the develop oracle, the shared LAMMPS examples).
///
/// A missing program skips the test with one printed line naming it and how to get it, so the
/// README's test command passes on a fresh clone. `.ci/run` installs them and sets
/// `RAPIER_DEM_REQUIRE_EXTERNAL=1`, which turns a missing program into a failure.
pub mod external {
    use std::path::{Path, PathBuf};

    const REPO: &str = env!("CARGO_MANIFEST_DIR");

    fn required() -> bool {
        std::env::var("RAPIER_DEM_REQUIRE_EXTERNAL").as_deref() == Ok("1")
    }

    fn missing<T>(what: &str, how: &str) -> Option<T> {
        assert!(
            !required(),
            "RAPIER_DEM_REQUIRE_EXTERNAL=1 but {what} is missing: {how}"
        );
        println!("skipped: {what} is missing ({how})");
        None
    }

    /// The LAMMPS 22 Jul 2025 venv: `$LAMMPS_VENV`, else `<repo>/.venv-lammps`.
    pub struct Lammps {
        /// The venv.
        pub venv: PathBuf,
    }

    impl Lammps {
        /// The `lmp` binary.
        pub fn lmp(&self) -> PathBuf {
            self.venv.join("bin/lmp")
        }

        /// The venv's python.
        pub fn python(&self) -> PathBuf {
            self.venv.join("bin/python")
        }

        /// `LD_LIBRARY_PATH` with the venv's MPICH in front.
        pub fn ld_library_path(&self) -> String {
            let lib = self.venv.join("lib");
            match std::env::var("LD_LIBRARY_PATH") {
                Ok(old) if !old.is_empty() => format!("{}:{old}", lib.display()),
                _ => lib.display().to_string(),
            }
        }
    }

    /// The LAMMPS venv, or `None` (skipped) when it is not installed.
    pub fn lammps() -> Option<Lammps> {
        let venv = std::env::var_os("LAMMPS_VENV")
            .map(PathBuf::from)
            .unwrap_or_else(|| Path::new(REPO).join(".venv-lammps"));
        if venv.join("bin/lmp").is_file() {
            Some(Lammps { venv })
        } else {
            missing(
                &format!("LAMMPS ({})", venv.join("bin/lmp").display()),
                "python3 -m venv .venv-lammps && .venv-lammps/bin/pip install \
                 lammps==2025.7.22.4.0 mpich, or set LAMMPS_VENV; .ci/run does this",
            )
        }
    }

    /// The LAMMPS-develop oracle binary (`$ORACLE_BIN_DIR/oracle`), or `None` (skipped).
    pub fn develop_oracle() -> Option<PathBuf> {
        let dir = std::env::var_os("ORACLE_BIN_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| Path::new(REPO).join("target/oracle-develop"));
        let bin = dir.join("oracle");
        if bin.is_file() {
            Some(bin)
        } else {
            missing(
                &format!("the LAMMPS-develop oracle ({})", bin.display()),
                "../shared/oracles/lammps-develop/build.sh target/oracle-develop (g++), or set \
                 ORACLE_BIN_DIR; .ci/run does this",
            )
        }
    }

    /// The `rerun` command of rerun-sdk 0.36.3 (`$RERUN_VENV/bin/rerun`, else
    /// `<repo>/.venv-rerun/bin/rerun`), or `None` (skipped).
    pub fn rerun_cli() -> Option<PathBuf> {
        let venv = std::env::var_os("RERUN_VENV")
            .map(PathBuf::from)
            .unwrap_or_else(|| Path::new(REPO).join(".venv-rerun"));
        let bin = venv.join("bin/rerun");
        if bin.is_file() {
            Some(bin)
        } else {
            missing(
                &format!("the rerun command ({})", bin.display()),
                "python3 -m venv .venv-rerun && .venv-rerun/bin/pip install rerun-sdk==0.36.3,                  or set RERUN_VENV; .ci/run does this",
            )
        }
    }

    /// The LAMMPS example inputs (`$LAMMPS_EXAMPLES`, else `../shared/lammps-examples`), or
    /// `None` (skipped).
    pub fn lammps_examples() -> Option<PathBuf> {
        let dir = std::env::var_os("LAMMPS_EXAMPLES")
            .map(PathBuf::from)
            .unwrap_or_else(|| Path::new(REPO).join("../shared/lammps-examples"));
        if dir.join("data.squares").is_file() {
            Some(dir)
        } else {
            missing(
                &format!("the LAMMPS examples ({})", dir.display()),
                "they ship in ../shared/lammps-examples beside the repository; or set \
                 LAMMPS_EXAMPLES",
            )
        }
    }
}
