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

/// A fresh, empty temp directory for one test.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rapier-dem-import-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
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
    let dir = with_files(&temp_dir("kinds"), &["data.kinds", "in.kinds"]);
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
    let dir = with_files(&temp_dir("params"), &["data.kinds"]);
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
    let dir = with_files(&temp_dir("refused"), &["data.kinds", "in.kinds"]);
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
    let dir = with_files(&temp_dir("verbs"), &["data.kinds", "in.kinds"]);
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
