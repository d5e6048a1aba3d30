//! `rapier-dem import-lammps DATA [--in INPUT] [--params P] [--model M] [-o SCENE]` and data
//! files where `forces` and `run` expect a scene: the conversion of the project's own data files
//! and of `data.squares`, refusals naming file:line, no panic on mangled input, the lossless
//! round trip scene → export-lammps → import-lammps, and LAMMPS 22 Jul 2025 run on the same data
//! file and script as rapier-dem.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::{json, Value};

const BIN: &str = env!("CARGO_BIN_EXE_rapier-dem");
const REPO: &str = env!("CARGO_MANIFEST_DIR");

fn data_dir() -> PathBuf {
    PathBuf::from(REPO).join("tests/data/lammps")
}

/// A fresh, empty temp directory for one test, removed when dropped.
struct TempDir(PathBuf);

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn temp_dir(name: &str) -> TempDir {
    let d = std::env::temp_dir().join(format!("rapier-dem-import-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    TempDir(d)
}

/// Copies test data files into `dir`; returns `dir`.
fn with_files(dir: &Path, names: &[&str]) -> PathBuf {
    for n in names {
        std::fs::copy(data_dir().join(n), dir.join(n)).unwrap();
    }
    dir.to_path_buf()
}

/// Runs the CLI: (exit code, stdout, stderr).
fn cli<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> (i32, String, String) {
    let out = Command::new(BIN).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn p(path: &Path) -> String {
    path.to_str().unwrap().to_string()
}

/// `cli` that must succeed; returns stdout and stderr.
fn ok<S: AsRef<std::ffi::OsStr> + std::fmt::Debug>(args: &[S]) -> (String, String) {
    let (code, out, err) = cli(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    (out, err)
}

/// `cli` that must exit 2 with one line on stderr holding every needle, nothing on stdout.
fn refused<S: AsRef<std::ffi::OsStr> + std::fmt::Debug>(args: &[S], needles: &[&str]) {
    let (code, out, err) = cli(args);
    assert_eq!(code, 2, "{args:?}: expected exit 2, stderr: {err}");
    assert!(out.is_empty(), "{args:?}: stdout not empty: {out}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: one line: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} should mention {n:?}");
    }
}

#[test]
fn import_writes_the_scene_of_a_data_file_and_script() {
    let tmp = temp_dir("kinds");
    let dir = with_files(&tmp, &["data.kinds", "in.kinds"]);
    let (out, err) = ok(&[
        "import-lammps",
        &p(&dir.join("data.kinds")),
        "--in",
        &p(&dir.join("in.kinds")),
    ]);
    let s: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(s["model"], "lammps-2025");
    assert_eq!(
        s["params"],
        json!({"c_n": 0.1, "c_t": 0.2, "mu": 0.3, "delta_ua": 0.5, "cutoff": 0.3,
               "k_n": 100.0, "k_na": 2.0})
    );
    assert_eq!(
        s["pair_coeff"],
        json!([{"types": [1, 2], "k_n": 80.0, "k_na": 1.0},
               {"types": [3, 3], "k_n": 120.0, "k_na": 0.5}])
    );
    assert_eq!(s["gravity"], json!([0.0, -1.5]));
    assert_eq!(
        (s["dt"].as_f64(), s["steps"].as_i64()),
        (Some(0.001), Some(1000))
    );
    assert_eq!(s["snapshot_every"], 100);
    assert!(s.get("history").is_none());
    let bodies = s["bodies"].as_array().unwrap();
    assert_eq!(bodies.len(), 8);
    // the floor is not in group mobile: fixed
    assert_eq!(bodies[0]["fixed"], true);
    assert!(bodies[1..].iter().all(|b| b.get("fixed").is_none()));
    // a rotated square: the data file's space-frame displacements at theta = 0
    let sq = &bodies[1];
    assert!(sq.get("theta").is_none());
    assert_eq!(sq["center"], json!([-3.0, 1.15]));
    assert_eq!(
        sq["vertices"][0],
        json!([-0.3299081412321332, -0.6254283478934728])
    );
    assert_eq!(sq["rounded_radius"], 0.1);
    assert_eq!(sq["izz"], 0.16666666666666666);
    assert_eq!(
        sq["omega"].as_f64().unwrap(),
        0.11666666666666665 / 0.16666666666666666
    );
    assert_eq!(sq["velocity"], json!([0.5, -0.2]));
    assert_eq!(
        (sq["type"].as_i64(), sq["mass"].as_f64()),
        (Some(1), Some(1.0))
    );
    // a disk: one vertex at the centre, rounded radius = diameter / 2
    assert_eq!(bodies[2]["vertices"], json!([[0.0, 0.0]]));
    assert_eq!(bodies[2]["rounded_radius"], 0.45);
    // a rod of type 2
    assert_eq!(bodies[3]["vertices"].as_array().unwrap().len(), 2);
    assert_eq!(bodies[3]["type"], 2);
    // image flags in a non-periodic box: a warning, positions as written
    assert!(err.contains("image flag"), "{err}");
    assert_eq!(bodies[2]["center"], json!([-1.2, 1.05]));

    // -o writes the same scene to a file
    let out_path = dir.join("scene.json");
    let (summary, _) = ok(&[
        "import-lammps",
        &p(&dir.join("data.kinds")),
        "--in",
        &p(&dir.join("in.kinds")),
        "-o",
        &p(&out_path),
    ]);
    assert!(summary.contains("scene.json"), "{summary}");
    let written: Value =
        serde_json::from_str(&std::fs::read_to_string(&out_path).unwrap()).unwrap();
    assert_eq!(written, s);
    // and `forces`/`run` accept it as a scene
    ok(&["forces", &p(&out_path)]);
}

#[test]
fn import_with_params_instead_of_a_script() {
    let tmp = temp_dir("params");
    let dir = with_files(&tmp, &["data.kinds"]);
    let params = json!({
        "params": {"c_n": 0.2, "c_t": 0.1, "mu": 0.0, "delta_ua": 1.0, "cutoff": 0.1,
                   "k_n": 50.0, "k_na": 1.0},
        "pair_coeff": [{"types": [1, 3], "k_n": 40.0, "k_na": 0.0}],
        "gravity": [0.0, -9.81], "dt": 0.002, "steps": 20, "snapshot_every": 10,
        "fixed": [1]
    });
    let pfile = dir.join("params.json");
    std::fs::write(&pfile, params.to_string()).unwrap();
    let data = p(&dir.join("data.kinds"));
    let (out, _) = ok(&["import-lammps", &data, "--params", &p(&pfile)]);
    let s: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(s["model"], "lammps-2025");
    assert_eq!(s["params"], params["params"]);
    assert_eq!(s["pair_coeff"], params["pair_coeff"]);
    assert_eq!(s["gravity"], params["gravity"]);
    assert_eq!(
        (s["dt"].as_f64(), s["steps"].as_i64()),
        (Some(0.002), Some(20))
    );
    assert_eq!(s["bodies"][0]["fixed"], true);
    // inline JSON, and --params overriding the script's run keys
    let (out2, _) = ok(&["import-lammps", &data, "--params", &params.to_string()]);
    assert_eq!(serde_json::from_str::<Value>(&out2).unwrap(), s);
    let dir2 = with_files(&dir, &["in.kinds"]);
    let (out3, _) = ok(&[
        "import-lammps",
        &data,
        "--in",
        &p(&dir2.join("in.kinds")),
        "--params",
        r#"{"steps": 7, "snapshot_every": 7}"#,
    ]);
    let s3: Value = serde_json::from_str(&out3).unwrap();
    assert_eq!(
        (s3["steps"].as_i64(), s3["snapshot_every"].as_i64()),
        (Some(7), Some(7))
    );
    assert_eq!(s3["params"]["k_n"], 100.0);
    // --model
    let (out4, _) = ok(&[
        "import-lammps",
        &data,
        "--params",
        &params.to_string(),
        "--model",
        "fraige",
    ]);
    assert_eq!(
        serde_json::from_str::<Value>(&out4).unwrap()["model"],
        "fraige"
    );
}

/// Writes `text` as `name` in `dir`; returns its path.
fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    p(&path)
}

#[test]
fn refused_commands_name_the_line() {
    let tmp = temp_dir("refused");
    let dir = with_files(&tmp, &["data.kinds", "in.kinds"]);
    let data = p(&dir.join("data.kinds"));
    let script = std::fs::read_to_string(dir.join("in.kinds")).unwrap();
    let line_of = |needle: &str| script.lines().position(|l| l.contains(needle)).unwrap() + 1;
    let run_line = line_of("run          1000");
    // commands inserted before `run`
    for (cmd, needle) in [
        ("velocity all create 0.5 4928459", "velocity"),
        ("replicate 2 2 1", "replicate"),
        (
            "fix 9 all npt/body temp 0.5 0.5 1.0 x 0.001 0.1 1.0",
            "npt/body",
        ),
        (
            "fix 9 all wall/body/polygon 2000 50 50 yplane 0.0 48.0",
            "wall/body/polygon",
        ),
        ("change_box all boundary p f p", "change_box"),
        ("include in.other", "include"),
        ("newton off", "newton off"),
        ("minimize 1e-4 1e-6 100 1000", "minimize"),
        ("fix 4 mobile nve/body", "twice"),
    ] {
        let mut lines: Vec<&str> = script.lines().collect();
        lines.insert(run_line - 1, cmd);
        let input = write(&dir, "in.bad", &(lines.join("\n") + "\n"));
        refused(
            &["import-lammps", &data, "--in", &input],
            &[&format!("in.bad:{run_line}:"), needle],
        );
    }
    // gravity on some of the moving bodies only (the fix is on the line after the group)
    let input = write(
        &dir,
        "in.bad",
        &script.replace(
            "run          1000",
            "group few id 2 3\nfix 4 few gravity 1.0 vector 1 0 0\nrun 1000",
        ),
    );
    refused(
        &["import-lammps", &data, "--in", &input],
        &[&format!("in.bad:{}:", run_line + 1), "different gravity"],
    );
    // settings after the run
    let input = write(&dir, "in.late", &format!("{script}timestep 0.002\n"));
    let n = script.lines().count() + 1;
    refused(
        &["import-lammps", &data, "--in", &input],
        &[&format!("in.late:{n}:"), "after the run"],
    );
    // a fix on a group that cannot be evaluated
    let input = write(
        &dir,
        "in.region",
        &script.replace(
            "group        mobile id 2:8",
            "region r block -5 5 -5 5 -1 1\ngroup mobile region r",
        ),
    );
    refused(
        &["import-lammps", &data, "--in", &input],
        &["in.region:", "group mobile"],
    );
    // a malformed script line
    let input = write(
        &dir,
        "in.typo",
        &script.replace("pair_coeff  1 2 80 1.0", "pair_coeff  1 2 80x 1.0"),
    );
    refused(
        &["import-lammps", &data, "--in", &input],
        &[&format!("in.typo:{}:", line_of("pair_coeff  1 2")), "80x"],
    );
    // a malformed data file
    let bad = std::fs::read_to_string(&data)
        .unwrap()
        .replace("0.9\n", "-0.9\n");
    let bad_data = write(&dir, "data.bad", &bad);
    // (the reader names the first line of the body entry)
    let line = bad.lines().position(|l| l == "3 1 10").unwrap() + 1;
    refused(
        &[
            "import-lammps",
            &bad_data,
            "--in",
            &p(&dir.join("in.kinds")),
        ],
        &[&format!("data.bad:{line}:")],
    );
    // a non-convex polygon: the scene's check, named at the body's line
    let bad = std::fs::read_to_string(&data)
        .unwrap()
        .replace("0.4 0.3 0\n-0.3 0.42 0", "-0.3 0.42 0\n0.4 0.3 0");
    let bad_data = write(&dir, "data.nonconvex", &bad);
    let line = bad.lines().position(|l| l == "7 1 19").unwrap() + 1;
    refused(
        &[
            "import-lammps",
            &bad_data,
            "--in",
            &p(&dir.join("in.kinds")),
        ],
        &[&format!("data.nonconvex:{line}:"), "atom 7"],
    );
    // no parameters at all; bad --params; unknown model
    refused(&["import-lammps", &data], &["data.kinds", "--in"]);
    refused(
        &["import-lammps", &data, "--params", "{\"params\": 3}"],
        &["--params", "params"],
    );
    refused(
        &[
            "import-lammps",
            &data,
            "--params",
            "{\"dt\": 0.1, \"bogus\": 1}",
        ],
        &["--params", "bogus"],
    );
    refused(
        &[
            "import-lammps",
            &data,
            "--in",
            &p(&dir.join("in.kinds")),
            "--model",
            "lammps-2024",
        ],
        &["--model", "lammps-2024"],
    );
    refused(
        &[
            "import-lammps",
            &p(&dir.join("missing.data")),
            "--params",
            "{}",
        ],
        &["missing.data"],
    );
}

#[test]
fn forces_and_run_take_a_data_file() {
    let tmp = temp_dir("verbs");
    let dir = with_files(&tmp, &["data.kinds", "in.kinds"]);
    let data = p(&dir.join("data.kinds"));
    let input = p(&dir.join("in.kinds"));
    let (scene, _) = ok(&["import-lammps", &data, "--in", &input]);
    let scene_path = write(&dir, "scene.json", &scene);
    let (f_data, _) = ok(&["forces", &data, "--in", &input]);
    let (f_scene, _) = ok(&["forces", &scene_path]);
    assert_eq!(f_data, f_scene);
    let (r_data, _) = ok(&["run", &data, "--in", &input, "--engine", "kernel"]);
    let (r_scene, _) = ok(&["run", &scene_path]);
    assert_eq!(r_data, r_scene);
    let snaps: Value = serde_json::from_str(&r_data).unwrap();
    assert_eq!(snaps["snapshots"].as_array().unwrap().len(), 11);
    // --params alone
    let params = r#"{"params": {"c_n": 0.1, "c_t": 0.2, "mu": 0.3, "delta_ua": 0.5, "cutoff": 0.3, "k_n": 100.0, "k_na": 2.0}}"#;
    ok(&["forces", &data, "--params", params]);
    // run without run keys: a clear error
    refused(
        &["run", &data, "--params", params],
        &["data.kinds", "steps", "--params"],
    );
    let input_norun = write(
        &dir,
        "in.norun",
        &std::fs::read_to_string(&input)
            .unwrap()
            .replace("run          1000", ""),
    );
    refused(
        &["run", &data, "--in", &input_norun],
        &["data.kinds", "steps", "run N"],
    );
    // a data file without --in / --params; a scene with them
    refused(&["forces", &data], &["data.kinds", "--in", "--params"]);
    refused(&["run", &data], &["data.kinds", "--in", "--params"]);
    refused(
        &["forces", &scene_path, "--in", &input],
        &["scene.json", "--in"],
    );
}

// ---------------------------------------------------------------------------------------------
// Round trip: scene -> export-lammps -> import-lammps -> scene
// ---------------------------------------------------------------------------------------------

use rapier_dem::app::export::lammps_files;
use rapier_dem::app::import::{import_lammps_text, ImportOptions, Imported, Source};
use rapier_dem::app::scene::Scene;
use rapier_dem::kernel::body::rotate_vertex;

/// Relative difference of two numbers (0 when equal, -0 = 0, else |a - b| / max(|a|, |b|)).
fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / a.abs().max(b.abs())
    }
}

/// Imports the files `export-lammps` writes for `scene`.
fn export_import(scene: &Scene, name: &str) -> Imported {
    let steps = scene.steps().filter(|&s| s >= 1).unwrap_or(1) as u64;
    let dt = scene.dt().unwrap_or(1e-3);
    let files = lammps_files(scene, None, steps, dt, "/nonexistent/data.scene", name)
        .unwrap_or_else(|e| panic!("{name}: export: {e}"));
    import_lammps_text(
        Source {
            name: "data.scene",
            text: &files.data,
        },
        &ImportOptions {
            input: Some(Source {
                name: "in.scene",
                text: &files.input,
            }),
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{name}: import: {e}"))
}

/// Worst relative differences of a round trip: (body values but omega, omega, gravity); the
/// coefficients, types, fixed flags, dt and steps must be exactly equal.
fn compare_scenes(name: &str, a: &Scene, b: &Scene) -> (f64, f64, f64) {
    assert_eq!(a.bodies.len(), b.bodies.len(), "{name}: body count");
    assert_eq!(a.model, b.model, "{name}: model");
    let sa = a.style;
    let sb = b.style;
    for (what, x, y) in [
        ("c_n", sa.c_n, sb.c_n),
        ("c_t", sa.c_t, sb.c_t),
        ("mu", sa.mu, sb.mu),
        ("delta_ua", sa.delta_ua, sb.delta_ua),
        ("cutoff", sa.cutoff, sb.cutoff),
    ] {
        assert_eq!(x.to_bits(), y.to_bits(), "{name}: {what} {x} vs {y}");
    }
    let nt = a.coeffs.num_types().max(b.coeffs.num_types()) as u32;
    for i in 1..=nt {
        for j in 1..=nt {
            let (ca, cb) = (a.coeffs.get(i, j), b.coeffs.get(i, j));
            assert!(
                ca.k_n.to_bits() == cb.k_n.to_bits() && ca.k_na.to_bits() == cb.k_na.to_bits(),
                "{name}: pair_coeff {i} {j}: {ca:?} vs {cb:?}"
            );
        }
    }
    assert_eq!(a.dt(), b.dt(), "{name}: dt");
    assert_eq!(a.steps().filter(|&s| s >= 1), b.steps(), "{name}: steps");
    let (mut worst, mut worst_omega): (f64, f64) = (0.0, 0.0);
    for (k, ((ba, xa), (bb, xb))) in a
        .bodies
        .iter()
        .zip(&a.states)
        .zip(b.bodies.iter().zip(&b.states))
        .enumerate()
    {
        assert_eq!(ba.body_type, bb.body_type, "{name}: body {k} type");
        assert_eq!(ba.fixed, bb.fixed, "{name}: body {k} fixed");
        assert_eq!(xb.theta, 0.0, "{name}: body {k}: theta");
        let va = &ba.shape.vertices;
        let vb = &bb.shape.vertices;
        assert_eq!(va.len(), vb.len(), "{name}: body {k} vertex count");
        let mut values = vec![
            (ba.mass, bb.mass),
            (ba.izz, bb.izz),
            (ba.shape.rounded_radius, bb.shape.rounded_radius),
            (xa.center.x, xb.center.x),
            (xa.center.y, xb.center.y),
            (xa.velocity.x, xb.velocity.x),
            (xa.velocity.y, xb.velocity.y),
        ];
        let e = rel(xa.omega, xb.omega);
        assert!(
            e <= 1e-14,
            "{name}: body {k} omega: {} vs {} (rel {e:.2e})",
            xa.omega,
            xb.omega
        );
        worst_omega = worst_omega.max(e);
        for (p, q) in va.iter().zip(vb) {
            let s = rotate_vertex(*p, xa.theta);
            values.push((s.x, q.x));
            values.push((s.y, q.y));
        }
        for (v, (x, y)) in values.into_iter().enumerate() {
            let e = rel(x, y);
            assert!(
                e <= 1e-14,
                "{name}: body {k} value {v}: {x} vs {y} (rel {e:.2e})"
            );
            worst = worst.max(e);
        }
    }
    let g = rel(a.gravity.x, b.gravity.x).max(rel(a.gravity.y, b.gravity.y));
    assert!(
        g <= 1e-14,
        "{name}: gravity {:?} vs {:?}",
        a.gravity,
        b.gravity
    );
    (worst, worst_omega, g)
}

fn round_trip(name: &str, scene: &Scene) -> (f64, f64, f64) {
    let imported = export_import(scene, name);
    let back = Scene::from_file(&imported.scene, name).unwrap_or_else(|e| panic!("{name}: {e}"));
    // and through the JSON text the CLI writes
    let text = rapier_dem::app::import::scene_json(&imported.scene);
    let again = Scene::from_json(&text, name).unwrap();
    assert_eq!(again, back, "{name}: scene_json does not read back");
    compare_scenes(name, scene, &back)
}

#[test]
fn round_trip_of_the_bench_scenes() {
    let dir = PathBuf::from(REPO).join("benches/scenes");
    let mut names: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    names.sort();
    assert!(names.len() >= 5);
    for path in names {
        let scene = Scene::from_path(&path).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let (w, o, g) = round_trip(&name, &scene);
        println!(
            "{name}: {} bodies, worst rel: body values {w:.2e}, omega {o:.2e}, gravity {g:.2e}",
            scene.bodies.len()
        );
    }
}

/// A random `lammps-2025` scene of every shape kind, rotated, 1-3 types with per-type
/// pair_coeff, some fixed bodies, gravity, explicit or default izz.
fn random_scene_json(seed: u64, n: usize) -> Value {
    let mut rng = common::Rng(seed);
    let mut bodies = vec![];
    for k in 0..n {
        let shape = common::random_shape(&mut rng, k % 6);
        let mut b = json!({
            "center": [rng.range(-20.0, 20.0), rng.range(-20.0, 20.0)],
            "theta": rng.range(-7.0, 7.0),
            "vertices": shape.vertices.iter().map(|v| [v.x, v.y]).collect::<Vec<_>>(),
            "rounded_radius": shape.rounded_radius,
            "mass": rng.range(0.1, 5.0),
            "velocity": [rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)],
            "omega": rng.range(-5.0, 5.0),
            "type": 1 + rng.below(3),
        });
        if rng.f() < 0.5 {
            b["izz"] = json!(rng.range(0.01, 3.0));
        }
        if rng.f() < 0.15 {
            b["fixed"] = json!(true);
        }
        bodies.push(b);
    }
    let mut pair_coeff = vec![];
    for (i, j) in [(1, 2), (3, 3), (2, 3)] {
        if rng.f() < 0.7 {
            pair_coeff.push(json!({"types": [j, i], "k_n": rng.range(10.0, 200.0),
                                   "k_na": rng.range(0.0, 5.0)}));
        }
    }
    let gravity = match seed % 3 {
        0 => json!([0.0, -9.81]),
        1 => json!([rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)]),
        _ => json!([0.0, 0.0]),
    };
    json!({
        "model": "lammps-2025",
        "params": {"c_n": rng.range(0.0, 1.0), "c_t": rng.range(0.0, 1.0),
                   "mu": rng.range(0.0, 1.0), "delta_ua": rng.range(0.1, 2.0),
                   "cutoff": rng.range(0.0, 0.5), "k_n": rng.range(10.0, 500.0),
                   "k_na": rng.range(0.0, 10.0)},
        "pair_coeff": pair_coeff,
        "gravity": gravity,
        "bodies": bodies,
        "steps": 1 + rng.below(5000), "dt": rng.range(1e-4, 1e-2), "snapshot_every": 10
    })
}

#[test]
fn round_trip_of_random_scenes() {
    let mut worst = [0.0f64; 3];
    for seed in 0..60 {
        let v = random_scene_json(1000 + seed, 1 + (seed as usize * 7) % 90);
        let name = format!("random scene {seed}");
        let scene = Scene::from_json(&v.to_string(), &name).unwrap();
        let (w, o, g) = round_trip(&name, &scene);
        for (slot, x) in worst.iter_mut().zip([w, o, g]) {
            *slot = slot.max(x);
        }
    }
    println!(
        "random scenes: worst rel: body values {:.2e}, omega {:.2e}, gravity {:.2e}",
        worst[0], worst[1], worst[2]
    );
}

/// data.squares (the LAMMPS example) -> scene -> export-lammps -> data file: the same bodies.
#[test]
fn round_trip_of_data_squares() {
    use rapier_dem::app::lammps_io::read_data;
    let Some(dir) = common::external::lammps_examples() else {
        return;
    };
    let text = std::fs::read_to_string(dir.join("data.squares")).unwrap();
    let params = rapier_dem::app::import::ImportParams {
        params: Some(rapier_dem::app::scene::ParamsFile {
            c_n: 0.1,
            c_t: 0.1,
            mu: 0.1,
            delta_ua: 0.5,
            cutoff: 0.5,
            k_n: 100.0,
            k_na: 2.0,
        }),
        model: Some("lammps-2025".into()),
        steps: Some(1000),
        dt: Some(0.001),
        ..Default::default()
    };
    let imported = import_lammps_text(
        Source {
            name: "data.squares",
            text: &text,
        },
        &ImportOptions {
            params: Some((&params, "--params")),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
    let scene = Scene::from_file(&imported.scene, "data.squares").unwrap();
    let files = lammps_files(&scene, None, 1000, 0.001, "/x/data.scene", "data.squares").unwrap();
    let a = read_data(&text, "data.squares").unwrap();
    let b = read_data(&files.data, "data.scene").unwrap();
    assert_eq!(a.atoms.len(), b.atoms.len());
    assert_eq!(a.header.atom_types, b.header.atom_types);
    for (x, y) in a.atoms.iter().zip(&b.atoms) {
        assert_eq!(
            (x.id, x.atom_type, x.mass, x.position, x.velocity, x.angmom),
            (y.id, y.atom_type, y.mass, y.position, y.velocity, y.angmom)
        );
        assert_eq!(x.body.vertices, y.body.vertices);
        assert_eq!(x.body.diameter, y.body.diameter);
        // izz is the scene's; ixx and iyy are not part of a 2D body (the export writes izz/2)
        assert_eq!(x.body.inertia.izz, y.body.inertia.izz);
    }
    // and the scene round trip from there
    round_trip("data.squares", &scene);
}

// ---------------------------------------------------------------------------------------------
// History, atom order, mangled input
// ---------------------------------------------------------------------------------------------

fn import_texts(data: &str, script: &str, model: Option<&str>) -> Result<Imported, String> {
    import_lammps_text(
        Source {
            name: "data.x",
            text: data,
        },
        &ImportOptions {
            input: Some(Source {
                name: "in.x",
                text: script,
            }),
            model,
            ..Default::default()
        },
    )
    .map_err(|e| e.to_string())
}

fn kinds() -> (String, String) {
    (
        std::fs::read_to_string(data_dir().join("data.kinds")).unwrap(),
        std::fs::read_to_string(data_dir().join("in.kinds")).unwrap(),
    )
}

/// `pair_style ... history` gives `"model": "lammps-develop"`, a `history` object and the
/// explicit k_t of each type pair (an entry without k_t: LAMMPS develop's 2/7·k_n).
#[test]
fn history_pair_style_gives_the_develop_model() {
    let (data, script) = kinds();
    let hist = script
        .replace("0.5 ${cut}", "0.5 ${cut} history")
        .replace("pair_coeff  * * ${kn} 2.0", "pair_coeff  * * ${kn} 2.0 30");
    let im = import_texts(&data, &hist, None).unwrap();
    let s = serde_json::to_value(&im.scene).unwrap();
    assert_eq!(s["model"], "lammps-develop");
    assert_eq!(s["history"], json!({"k_t": null}));
    let pc: Vec<(Value, Value)> = s["pair_coeff"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| (e["types"].clone(), e["k_t"].clone()))
        .collect();
    // (1,2) and (3,3) were set again without k_t: no k_t; every other pair has k_t 30
    assert_eq!(
        pc,
        [
            (json!([1, 1]), json!(30.0)),
            (json!([1, 2]), Value::Null),
            (json!([1, 3]), json!(30.0)),
            (json!([2, 2]), json!(30.0)),
            (json!([2, 3]), json!(30.0)),
            (json!([3, 3]), Value::Null),
        ]
    );
    // every pair with a k_t: history.k_t is the common one, entries carry their own
    let all = hist
        .replace("pair_coeff  1 2 80 1.0", "pair_coeff  1 2 80 1.0 20")
        .replace("pair_coeff  3 3 120 0.5", "pair_coeff  3 3 120 0.5 30");
    let s = serde_json::to_value(&import_texts(&data, &all, None).unwrap().scene).unwrap();
    assert_eq!(s["history"], json!({"k_t": 30.0}));
    assert_eq!(
        s["pair_coeff"],
        json!([{"types": [1, 2], "k_n": 80.0, "k_na": 1.0, "k_t": 20.0},
               {"types": [3, 3], "k_n": 120.0, "k_na": 0.5, "k_t": 30.0}])
    );
    // --model lammps-2025: LAMMPS 2025 ignores history (a warning); --model fraige keeps it
    let im = import_texts(&data, &all, Some("lammps-2025")).unwrap();
    assert!(im.scene.history.is_none());
    assert!(im
        .scene
        .pair_coeff
        .iter()
        .flatten()
        .all(|e| e.k_t.is_none()));
    assert!(im.warnings.iter().any(|w| w.contains("ignores `history`")));
    let im = import_texts(&data, &all, Some("fraige")).unwrap();
    let fraige = Scene::from_file(&im.scene, "fraige").unwrap();
    assert_eq!(fraige.history.as_ref().unwrap().k_t, Some(30.0));

    // forces on the data file: needs a scene parser that knows "lammps-develop"
    let dir = temp_dir("history");
    std::fs::copy(data_dir().join("data.kinds"), dir.join("data.kinds")).unwrap();
    let input = write(&dir, "in.hist", &all);
    let data_path = p(&dir.join("data.kinds"));
    if rapier_dem::kernel::Model::from_name("lammps-develop").is_none() {
        println!(
            "skipped: forces of a `history` data file: this build's scene parser does not know \
             \"model\": \"lammps-develop\" yet (the import itself is checked above)"
        );
        refused(&["forces", &data_path, "--in", &input], &["lammps-develop"]);
    } else {
        let (f_data, _) = ok(&["forces", &data_path, "--in", &input]);
        let (scene, _) = ok(&["import-lammps", &data_path, "--in", &input]);
        let scene_path = write(&dir, "scene.json", &scene);
        let (f_scene, _) = ok(&["forces", &scene_path]);
        assert_eq!(f_data, f_scene);
    }
    let (f, _) = ok(&[
        "forces",
        &data_path,
        "--in",
        &input,
        "--params",
        r#"{"model": "fraige"}"#,
    ]);
    assert!(serde_json::from_str::<Value>(&f).unwrap()["pe"].is_f64());
}

/// An Atoms section out of ID order: the scene lists bodies by ID (a warning says so).
#[test]
fn atoms_out_of_id_order_are_listed_by_id() {
    let (data, script) = kinds();
    let lines: Vec<&str> = data.lines().collect();
    let a = lines
        .iter()
        .position(|l| l.starts_with("1 3 1 20.0"))
        .unwrap();
    let mut shuffled = lines.clone();
    shuffled[a..a + 8].reverse();
    let shuffled = shuffled.join("\n") + "\n";
    let x = import_texts(&data, &script, None).unwrap();
    let y = import_texts(&shuffled, &script, None).unwrap();
    assert_eq!(x.scene, y.scene);
    assert_eq!(y.ids, (1..=8).collect::<Vec<u64>>());
    assert!(!x.warnings.iter().any(|w| w.contains("ID order")));
    assert!(
        y.warnings.iter().any(|w| w.contains("ID order")),
        "{:?}",
        y.warnings
    );
}

/// Mangled data files and scripts: an error or a scene, never a panic; errors name file:line.
#[test]
fn mangled_input_never_panics() {
    let (data, script) = kinds();
    let mut rng = common::Rng(20260722);
    let words = [
        "",
        "#",
        "&",
        "nan",
        "inf",
        "-1",
        "0",
        "1e400",
        "-0",
        "1e-320",
        "x",
        "$",
        "${",
        "$(",
        "\"",
        "'",
        "*",
        "9999999999999999999999",
        "Atoms",
        "Bodies",
        "Velocities",
        "run",
        "fix",
        "pair_coeff",
        "variable",
    ];
    let mutate = |text: &str, rng: &mut common::Rng| -> String {
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        for _ in 0..1 + rng.below(3) {
            let n = lines.len().max(1);
            let k = rng.below(n);
            match rng.below(6) {
                0 if !lines.is_empty() => {
                    lines.remove(k);
                }
                1 if !lines.is_empty() => {
                    let l = lines[k].clone();
                    lines.insert(k, l);
                }
                2 => lines.truncate(k),
                _ if !lines.is_empty() => {
                    let mut w: Vec<String> =
                        lines[k].split_whitespace().map(String::from).collect();
                    let word = words[rng.below(words.len())].to_string();
                    if w.is_empty() {
                        w.push(word);
                    } else {
                        let j = rng.below(w.len());
                        w[j] = word;
                    }
                    lines[k] = w.join(" ");
                }
                _ => {}
            }
        }
        lines.join("\n") + "\n"
    };
    let (mut errors, mut scenes) = (0, 0);
    for case in 0..3000 {
        let (d, s) = if case % 2 == 0 {
            (mutate(&data, &mut rng), script.clone())
        } else {
            (data.clone(), mutate(&script, &mut rng))
        };
        let r = std::panic::catch_unwind(|| import_texts(&d, &s, None));
        match r {
            Err(_) => panic!("case {case}: panic on\n--- data\n{d}\n--- script\n{s}"),
            Ok(Ok(im)) => {
                scenes += 1;
                // a scene that was accepted is a valid scene
                Scene::from_file(&im.scene, "x").unwrap();
            }
            Ok(Err(e)) => {
                errors += 1;
                assert!(
                    e.starts_with("data.x") || e.starts_with("in.x"),
                    "case {case}: {e}"
                );
                assert_eq!(e.lines().count(), 1, "case {case}: {e}");
            }
        }
    }
    println!("mangled input: {errors} refused, {scenes} imported");
    assert!(errors > 500 && scenes > 100);

    // and through the CLI: exit 2 and one line, never 101
    let dir = temp_dir("mangled");
    for case in 0..40 {
        let d = write(&dir, "data.m", &mutate(&data, &mut rng));
        let s = write(&dir, "in.m", &mutate(&script, &mut rng));
        for verb in ["import-lammps", "forces", "run"] {
            let (code, _, err) = cli(&[verb, &d, "--in", &s]);
            assert!(
                code == 0 || code == 2,
                "case {case} {verb}: exit {code}: {err}"
            );
            if code == 2 {
                assert_eq!(
                    err.lines().filter(|l| l.contains("error")).count(),
                    1,
                    "{err}"
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// LAMMPS 22 Jul 2025 on the same data file and script
// ---------------------------------------------------------------------------------------------

use rapier_dem::app::run::{ForcesOutput, RunOutput};

/// `tools/lammps_data_run.py MODE INPUT [--steps N --every K]` with the LAMMPS venv.
fn lammps_data_run(
    lmp: &common::external::Lammps,
    mode: &str,
    input: &Path,
    run: Option<(i64, i64)>,
) -> String {
    let mut cmd = Command::new(lmp.python());
    cmd.arg(PathBuf::from(REPO).join("tools/lammps_data_run.py"))
        .arg(mode)
        .arg(input)
        .env("LD_LIBRARY_PATH", lmp.ld_library_path());
    if let Some((steps, every)) = run {
        cmd.args(["--steps", &steps.to_string(), "--every", &every.to_string()]);
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "lammps_data_run.py {mode} {}: {}",
        input.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Worst |a - b| / max(1, largest |value|) of the energies of two runs up to `max_step`.
fn compare_energies(ours: &RunOutput, theirs: &RunOutput, max_step: u64) -> (f64, f64) {
    let (mut at0, mut worst): (f64, f64) = (0.0, 0.0);
    for t in theirs.snapshots.iter().filter(|s| s.step <= max_step) {
        let o = ours.snapshots.iter().find(|s| s.step == t.step).unwrap();
        for (x, y) in [(o.pe, t.pe), (o.ke, t.ke)] {
            let e = (x - y).abs() / common::scale([x, y]);
            if t.step == 0 {
                at0 = at0.max(e);
            }
            worst = worst.max(e);
        }
    }
    (at0, worst)
}

/// rapier-dem (`forces` and `run` on DATA with `--in INPUT`) against LAMMPS on the same two
/// files; returns the worst errors (forces, energies at step 0, energies, positions,
/// velocities).
fn against_lammps(lmp: &common::external::Lammps, data: &Path, input: &Path) -> [f64; 5] {
    let name = input.file_name().unwrap().to_string_lossy().into_owned();
    let (ours, _) = ok(&["forces", &p(data), "--in", &p(input)]);
    let ours: ForcesOutput = serde_json::from_str(&ours).unwrap();
    let theirs: ForcesOutput =
        serde_json::from_str(&lammps_data_run(lmp, "forces", input, None)).unwrap();
    let f = common::compare_forces(&ours, &theirs, 1e-10)
        .unwrap_or_else(|e| panic!("{name}: forces: {e}"));
    let (scene, _) = ok(&["import-lammps", &p(data), "--in", &p(input)]);
    let scene: Value = serde_json::from_str(&scene).unwrap();
    let (steps, every) = (
        scene["steps"].as_i64().unwrap(),
        scene["snapshot_every"].as_i64().unwrap(),
    );
    let (ours, _) = ok(&["run", &p(data), "--in", &p(input), "--engine", "kernel"]);
    let ours: RunOutput = serde_json::from_str(&ours).unwrap();
    let theirs: RunOutput =
        serde_json::from_str(&lammps_data_run(lmp, "run", input, Some((steps, every)))).unwrap();
    assert_eq!(
        ours.snapshots.len(),
        theirs.snapshots.len(),
        "{name}: snapshots"
    );
    let (x, v) = common::compare_runs(&ours, &theirs, 1000, 1e-9, 1e-8)
        .unwrap_or_else(|e| panic!("{name}: run: {e}"));
    let (e0, e) = compare_energies(&ours, &theirs, 1000);
    assert!(e0 <= 1e-10, "{name}: energies at step 0: {e0:.2e}");
    assert!(e <= 1e-8, "{name}: energies: {e:.2e}");
    println!(
        "{name}: {} bodies, {steps} steps: forces {f:.2e}, energies step 0 {e0:.2e} / all {e:.2e}, \
         positions {x:.2e}, velocities {v:.2e}",
        ours.snapshots[0].bodies.len()
    );
    [f, e0, e, x, v]
}

/// The project's own data file (every body kind, velocities, image flags, comments, Velocities
/// before Bodies, a fixed floor) with two scripts, run by rapier-dem and by LAMMPS.
#[test]
fn lammps_runs_own_data_files_as_rapier_dem() {
    let Some(lmp) = common::external::lammps() else {
        return;
    };
    let tmp = temp_dir("lammps-own");
    let dir = with_files(&tmp, &["data.kinds", "in.kinds", "in.kinds2"]);
    for input in ["in.kinds", "in.kinds2"] {
        against_lammps(&lmp, &dir.join("data.kinds"), &dir.join(input));
    }
}

/// LAMMPS's `data.squares` with the parameters of its `in.squares` (pair style, pair_coeff,
/// timestep), `fix npt/body` replaced by `nve/body`, without `replicate` and `velocity create`,
/// in an open box (`boundary f f p`, `neighbor 3.0 nsq`, no sorting, 1000 steps, thermo 100);
/// at rest as shipped, and with velocities that bring the squares into contact.
#[test]
fn lammps_runs_data_squares_as_rapier_dem() {
    let (Some(lmp), Some(examples)) = (
        common::external::lammps(),
        common::external::lammps_examples(),
    ) else {
        return;
    };
    let dir = temp_dir("lammps-squares");
    let data = std::fs::read_to_string(examples.join("data.squares")).unwrap();
    std::fs::write(dir.join("data.squares"), &data).unwrap();
    let moving = format!(
        "{}\nVelocities\n\n1 0.3 -0.1 0 0 0 0.5\n2 -0.4 0.2 0 0 0 -0.3\n",
        data.trim_end()
    );
    std::fs::write(dir.join("data.squares-moving"), moving).unwrap();
    let script = std::fs::read_to_string(examples.join("in.squares")).unwrap();
    let mut out = vec![];
    let mut lines = script.lines();
    while let Some(l) = lines.next() {
        let w: Vec<&str> = l.split_whitespace().collect();
        match w.as_slice() {
            ["replicate", ..] | ["velocity", ..] => continue,
            ["fix", "1", "all", "npt/body", ..] => {
                // and its continuation line
                if l.trim_end().ends_with('&') {
                    lines.next();
                }
                out.push("fix 1 all nve/body".to_string());
            }
            ["variable", "steps", "index", _] => out.push("variable steps index 1000".into()),
            ["atom_modify", ..] => out.push("atom_modify map array sort 0 0.0".into()),
            ["neighbor", ..] => out.push("neighbor 3.0 nsq".into()),
            ["thermo", _] => out.push("thermo 100".into()),
            ["dimension", ..] => {
                out.push(l.to_string());
                out.push("boundary f f p".into());
            }
            _ => out.push(l.to_string()),
        }
    }
    let base = out.join("\n") + "\n";
    assert!(base.contains("fix 1 all nve/body") && !base.contains("npt/body"));
    // The same in LAMMPS's own periodic box (12 × 12, the squares' reach 6.66 > half the box:
    // images of images), re-neighbouring (and so wrapping) every step as the kernel does, the
    // second square drifting through the boundary onto the first's image.
    let periodic = base
        .replace("boundary f f p\n", "boundary p p p\n")
        .replace(
            "neigh_modify every 1 delay 0 check yes",
            "neigh_modify every 1 delay 0 check no",
        )
        .replace("read_data   data.squares", "read_data data.squares-through");
    assert!(periodic.contains("boundary p p p") && periodic.contains("check no"));
    let through = format!(
        "{}\nVelocities\n\n1 0.3 0 0 0 0 0.2\n2 2.5 0.1 0 0 0 -0.1\n",
        data.trim_end()
    );
    std::fs::write(dir.join("data.squares-through"), through).unwrap();
    std::fs::write(dir.join("in.squares-periodic"), &periodic).unwrap();
    against_lammps(
        &lmp,
        &dir.join("data.squares-through"),
        &dir.join("in.squares-periodic"),
    );
    let (run, _) = ok(&[
        "run",
        &p(&dir.join("data.squares-through")),
        "--in",
        &p(&dir.join("in.squares-periodic")),
    ]);
    let run: RunOutput = serde_json::from_str(&run).unwrap();
    let last = run.snapshots.last().unwrap();
    assert_eq!(
        last.bodies[1].image,
        Some([1, 0]),
        "the second square wrapped once"
    );
    assert!(
        run.snapshots.iter().any(|s| s.pe.abs() > 1e-3),
        "no interaction through the boundary"
    );
    for (data_name, input_name) in [
        ("data.squares", "in.squares-open"),
        ("data.squares-moving", "in.squares-moving"),
    ] {
        let text = base.replace(
            "read_data   data.squares",
            &format!("read_data {data_name}"),
        );
        std::fs::write(dir.join(input_name), text).unwrap();
        let errs = against_lammps(&lmp, &dir.join(data_name), &dir.join(input_name));
        if data_name.ends_with("moving") {
            // the squares met: the comparison covered contact forces
            let (run, _) = ok(&[
                "run",
                &p(&dir.join(data_name)),
                "--in",
                &p(&dir.join(input_name)),
            ]);
            let run: RunOutput = serde_json::from_str(&run).unwrap();
            assert!(
                run.snapshots.iter().any(|s| s.pe.abs() > 1e-3),
                "no contact"
            );
            let _ = errs;
        }
    }
}

/// What the importer accepts but reports: each warning names file:line.
#[test]
fn warnings_name_the_line() {
    let (data, script) = kinds();
    let line_of =
        |text: &str, needle: &str| text.lines().position(|l| l.contains(needle)).unwrap() + 1;
    let warned = |data: &str, script: &str, needle: &str, at: &str| {
        let im = import_texts(data, script, None).unwrap();
        assert!(
            im.warnings
                .iter()
                .any(|w| w.contains(needle) && w.starts_with(at)),
            "no warning {needle:?} at {at:?} in {:#?}",
            im.warnings
        );
    };
    // a periodic box: ignored (open space), kept in the import
    let periodic = script.replace("boundary    f f p", "boundary    p f p");
    warned(
        &data,
        &periodic,
        "a non-periodic axis is unbounded",
        &format!("in.x:{}:", line_of(&script, "boundary")),
    );
    let im = import_texts(&data, &periodic, None).unwrap();
    assert_eq!(im.sim_box.periodic, [true, false]);
    assert_eq!(
        (im.sim_box.lo, im.sim_box.hi),
        ([-20.0, -20.0], [20.0, 20.0])
    );
    assert_eq!(im.images[2], [1, 0]);
    // two runs: one run of the sum
    let two = script.replace("run          1000", "run 400\nrun 600");
    warned(
        &data,
        &two,
        "2 runs",
        &format!("in.x:{}:", line_of(&script, "run          1000") + 1),
    );
    assert_eq!(
        import_texts(&data, &two, None).unwrap().scene.steps,
        Some(1000)
    );
    // an unknown command; output-only commands and fixes are silent
    let odd = script.replace(
        "thermo       100",
        "thermo       100\nfrobnicate 3\nfix av all ave/time 10 1 10 c_thermo_pe\ndump d all atom 100 dump.x",
    );
    warned(
        &data,
        &odd,
        "frobnicate",
        &format!("in.x:{}:", line_of(&script, "thermo       100") + 1),
    );
    let im = import_texts(&data, &odd, None).unwrap();
    assert!(!im
        .warnings
        .iter()
        .any(|w| w.contains("ave/time") || w.contains("dump")));
    // the script reads another data file
    warned(
        &data,
        &script.replace("read_data   data.kinds", "read_data   other.data"),
        "other.data",
        "in.x:",
    );
    // no fix nve/body: every body fixed
    let none = script.replace("fix          1 mobile nve/body", "");
    warned(&data, &none, "no fix nve/body", "in.x");
    assert!(import_texts(&data, &none, None)
        .unwrap()
        .scene
        .bodies
        .iter()
        .all(|b| b.fixed == Some(true)));
    // a fixed body with a velocity
    let v = data.replace("1 0.0 0.0 0 0 0 0.0", "1 0.5 0.0 0 0 0 0.0");
    warned(
        &v,
        &script,
        "not integrated",
        &format!("data.x:{}:", line_of(&data, "1 0.0 0.0 0 0 0 0.0")),
    );
    // k_t without `history`: dropped, said once at its line; with `history`: no warning about it
    let kt = script.replace("pair_coeff  1 2 80 1.0", "pair_coeff  1 2 80 1.0 25");
    warned(
        &data,
        &kt,
        "k_t",
        &format!("in.x:{}:", line_of(&script, "pair_coeff  1 2")),
    );
    assert!(import_texts(&data, &kt, None)
        .unwrap()
        .scene
        .pair_coeff
        .unwrap()
        .iter()
        .all(|e| e.k_t.is_none()));
    let hist = kt.replace("0.5 ${cut}", "0.5 ${cut} history");
    let im = import_texts(&data, &hist, None).unwrap();
    assert!(
        im.warnings
            .iter()
            .all(|w| !w.contains("k_t") && !w.contains("history")),
        "{:#?}",
        im.warnings
    );
    // a negative delta_ua: LAMMPS uses 1
    let neg = script.replace("0.5 ${cut}", "-2 ${cut}");
    let im = import_texts(&data, &neg, None).unwrap();
    assert_eq!(im.scene.params.delta_ua, 1.0);
    assert!(im.warnings.iter().any(|w| w.contains("delta_ua")));
}
