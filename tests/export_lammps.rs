//! `rapier-dem export-lammps SCENE DIR [--steps S]`: the files equal those of the former Python
//! exporter (`tools/export_lammps_ref.py`, kept as the reference) value for value, bad input
//! exits 2, and LAMMPS 22 Jul 2025 runs the export to the energies of `rapier-dem run`.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::{json, Value};

const BIN: &str = env!("CARGO_BIN_EXE_rapier-dem");
const REPO: &str = env!("CARGO_MANIFEST_DIR");

/// A fresh, empty temp directory for one test.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rapier-dem-export-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write_scene(dir: &Path, name: &str, v: &Value) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string_pretty(v).unwrap()).unwrap();
    p
}

/// Fixed floor, gravity, three types with out-of-order `pair_coeff` entries, a rotated
/// spinning square, a disk, a spinning rod and a pentagon (default izz), all in contact range.
fn mixed_scene() -> Value {
    json!({
        "model": "lammps-2025",
        "params": {"c_n": 0.1, "c_t": 0.1, "mu": 0.1, "delta_ua": 0.5, "cutoff": 0.3,
                   "k_n": 100.0, "k_na": 2.0},
        "pair_coeff": [{"types": [2, 1], "k_n": 80.0, "k_na": 1.0},
                       {"types": [3, 3], "k_n": 120.0, "k_na": 0.5}],
        "gravity": [0.3, -1.5],
        "bodies": [
            {"center": [0, 0], "vertices": [[-6, -0.5], [6, -0.5], [6, 0.5], [-6, 0.5]],
             "rounded_radius": 0.1, "mass": 10.0, "fixed": true, "type": 3,
             "velocity": [1.0, 2.0], "omega": 3.0},
            {"center": [-1.0, 1.45], "theta": 0.3,
             "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
             "rounded_radius": 0.1, "mass": 1.0, "velocity": [0.5, -0.2], "omega": 0.7, "type": 1},
            {"center": [0.6, 1.5], "vertices": [[0, 0]], "rounded_radius": 0.4, "mass": 0.8,
             "velocity": [-0.3, 0.0], "type": 2},
            {"center": [2.4, 1.6], "theta": -0.2, "vertices": [[-0.6, 0.0], [0.6, 0.0]],
             "rounded_radius": 0.15, "mass": 0.6, "omega": -1.1, "type": 2},
            {"center": [-2.8, 1.5], "theta": 0.1,
             "vertices": [[0.4, 0.0], [0.1236, 0.3804], [-0.3236, 0.2351], [-0.3236, -0.2351],
                          [0.1236, -0.3804]],
             "rounded_radius": 0.05, "mass": 1.2, "velocity": [0.4, 0.1], "izz": 0.0731}
        ],
        "steps": 400, "dt": 0.001, "snapshot_every": 100
    })
}

fn run(cmd: &mut Command) -> Output {
    cmd.output()
        .unwrap_or_else(|e| panic!("cannot start {cmd:?}: {e}"))
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// `rapier-dem export-lammps` into `dir`; returns (data, input).
fn rust_export(scene: &Path, dir: &Path, steps: Option<u64>) -> (String, String) {
    let mut cmd = Command::new(BIN);
    cmd.arg("export-lammps").arg(scene).arg(dir);
    if let Some(s) = steps {
        cmd.arg("--steps").arg(s.to_string());
    }
    let out = run(&mut cmd);
    assert!(
        out.status.success(),
        "export-lammps failed: {}",
        text(&out.stderr)
    );
    let stdout = text(&out.stdout);
    assert!(stdout.contains("in.scene"), "message: {stdout}");
    (
        std::fs::read_to_string(dir.join("data.scene")).unwrap(),
        std::fs::read_to_string(dir.join("in.scene")).unwrap(),
    )
}

/// The former Python exporter (tools/export_lammps_ref.py) into `dir`; returns (data, input).
fn python_export(scene: &Path, dir: &Path, steps: u64) -> (String, String) {
    let out = run(Command::new("python3")
        .arg(Path::new(REPO).join("tools/export_lammps_ref.py"))
        .arg(scene)
        .arg(dir)
        .arg(steps.to_string()));
    assert!(
        out.status.success(),
        "python reference failed: {}",
        text(&out.stderr)
    );
    (
        std::fs::read_to_string(dir.join("data.scene")).unwrap(),
        std::fs::read_to_string(dir.join("in.scene")).unwrap(),
    )
}

/// Line-by-line comparison; a token that parses as f64 on both sides must be bit-equal, any
/// other token textually equal. `skip(line_index, rust_line)` exempts a line.
/// Returns the number of numeric tokens compared.
fn compare(what: &str, rust: &str, python: &str, skip: impl Fn(usize, &str) -> bool) -> usize {
    let (r, p): (Vec<&str>, Vec<&str>) = (rust.lines().collect(), python.lines().collect());
    assert_eq!(r.len(), p.len(), "{what}: line counts differ");
    let mut numbers = 0;
    for (k, (lr, lp)) in r.iter().zip(&p).enumerate() {
        if skip(k, lr) {
            continue;
        }
        let (tr, tp): (Vec<&str>, Vec<&str>) = (
            lr.split_whitespace().collect(),
            lp.split_whitespace().collect(),
        );
        assert_eq!(
            tr.len(),
            tp.len(),
            "{what} line {}: {lr:?} vs python {lp:?}",
            k + 1
        );
        for (a, b) in tr.iter().zip(&tp) {
            match (a.parse::<f64>(), b.parse::<f64>()) {
                (Ok(x), Ok(y)) => {
                    assert_eq!(
                        x.to_bits(),
                        y.to_bits(),
                        "{what} line {}: {x:?} vs python {y:?} ({lr:?} vs {lp:?})",
                        k + 1
                    );
                    numbers += 1;
                }
                _ => assert_eq!(a, b, "{what} line {}: {lr:?} vs python {lp:?}", k + 1),
            }
        }
    }
    numbers
}

/// The `read_data` line must name the data file of `dir` by its absolute path.
fn check_read_data(input: &str, dir: &Path) {
    let want = format!(
        "read_data {}",
        dir.canonicalize().unwrap().join("data.scene").display()
    );
    let lines: Vec<&str> = input
        .lines()
        .filter(|l| l.starts_with("read_data"))
        .collect();
    assert_eq!(lines, vec![want.as_str()], "read_data line");
}

/// Exports with both tools and compares everything but the header comment and the path.
fn equivalent(name: &str, scene: &Path, steps: u64, cli_steps: Option<u64>) -> (String, String) {
    let d = temp_dir(name);
    let (rd, ri) = rust_export(scene, &d.join("rust"), cli_steps);
    let (pd, pi) = python_export(scene, &d.join("python"), steps);
    assert!(rd.starts_with("rapier-dem scene") && pd.starts_with("rapier-dem scene"));
    let n = compare(&format!("{name} data"), &rd, &pd, |k, _| k == 0);
    assert!(n > 10, "{name}: only {n} numbers compared");
    compare(&format!("{name} input"), &ri, &pi, |_, l| {
        l.starts_with("read_data")
    });
    check_read_data(&ri, &d.join("rust"));
    let _ = std::fs::remove_dir_all(&d);
    (rd, ri)
}

#[test]
fn squares_32_equals_the_python_exporter() {
    let scene = Path::new(REPO).join("benches/scenes/squares_32.json");
    let (data, input) = equivalent("squares32", &scene, 200, Some(200));
    assert!(data.contains("\n32 atoms\n32 bodies\n1 atom types\n"));
    assert!(input.contains("\natom_style body rounded/polygon 4 4\n"));
    assert!(input
        .ends_with("thermo_style custom step ke pe\nthermo_modify norm no\nthermo 200\nrun 200\n"));
    // skin = 2*0.25 + 0.5 + 0.1
    assert!(input.contains(&format!("\nneighbor {:?} bin\n", 2.0 * 0.25 + 0.5 + 0.1)));
}

#[test]
fn mixed_scene_equals_the_python_exporter() {
    let d = temp_dir("mixed-src");
    let scene = write_scene(&d, "mixed.json", &mixed_scene());
    // Steps from the scene.
    let (data, input) = equivalent("mixed", &scene, 400, None);
    // What the scene's features become.
    assert!(data.contains("\n5 atoms\n5 bodies\n3 atom types\n"));
    assert!(input.contains("\natom_style body rounded/polygon 1 5\n"));
    assert!(input.contains(
        "\npair_coeff * * 100.0 2.0\npair_coeff 1 2 80.0 1.0\npair_coeff 3 3 120.0 0.5\n"
    ));
    assert!(input.contains("\ngroup mobile id 2 3 4 5\nfix 1 mobile nve/body\n"));
    let gm = (0.3f64 * 0.3 + 1.5 * 1.5).sqrt();
    assert!(input.contains(&format!(
        "\nfix 2 mobile gravity {gm:?} vector 0.3 -1.5 0\n"
    )));
    assert!(input.contains("\ntimestep 0.001\n") && input.ends_with("\nthermo 400\nrun 400\n"));
    // The fixed floor: zero velocity although the file gives some; rounded diameter 0.2.
    assert!(data.contains("\nVelocities\n\n1 0 0 0 0 0 0\n"));
    assert!(data.contains("\n-6.0 0.5 0\n0.2\n2 1 19\n"));
    // Disk: rounded diameter, izz = m r^2 / 2 = 0.064.
    assert!(data.contains(&format!("\n0 0 0\n{:?}\n", 0.8)));
    // Rod angular momentum izz*omega, izz = m l^2 / 12.
    let izz_rod = 0.6 * (1.2f64 * 1.2 / 12.0 + 0.0);
    assert!(data.contains(&format!("\n4 0.0 0.0 0 0 0 {:?}\n", izz_rod * -1.1)));

    // Without dt and gravity, --steps given: dt 0.001, no gravity fix.
    let mut v = mixed_scene();
    let o = v.as_object_mut().unwrap();
    o.remove("dt");
    o.remove("gravity");
    let scene = write_scene(&d, "nodt.json", &v);
    let (_, input) = equivalent("nodt", &scene, 123, Some(123));
    assert!(!input.contains("gravity"));
    assert!(input.contains("\ntimestep 0.001\n") && input.ends_with("\nthermo 123\nrun 123\n"));

    // Only fixed bodies: no mobile group at all.
    let mut v = mixed_scene();
    for b in v["bodies"].as_array_mut().unwrap() {
        b["fixed"] = json!(true);
    }
    let scene = write_scene(&d, "allfixed.json", &v);
    let (_, input) = equivalent("allfixed", &scene, 7, Some(7));
    assert!(!input.contains("mobile"));
    let _ = std::fs::remove_dir_all(&d);
}

/// The one known difference: the default izz of a polygon is rapier-dem's (the one `run`
/// uses), whose sum runs in another order than the Python oracle's: at most 2 ulp apart.
#[test]
fn default_polygon_izz_is_the_scene_izz() {
    let path = Path::new(REPO).join("benches/scenes/pile_1000.json");
    let scene = rapier_dem::app::scene::Scene::from_path(&path).unwrap();
    let d = temp_dir("pile");
    let (rd, ri) = rust_export(&path, &d.join("rust"), Some(50));
    let (pd, pi) = python_export(&path, &d.join("python"), 50);
    compare("pile input", &ri, &pi, |_, l| l.starts_with("read_data"));
    // Inertia lines of the Bodies section: "izz/2 izz/2 izz 0 0 0".
    let is_inertia = |l: &str| l.ends_with(" 0 0 0") && l.split_whitespace().count() == 6;
    compare("pile data", &rd, &pd, |k, l| k == 0 || is_inertia(l));
    let inertia = |t: &str| -> Vec<f64> {
        let body = t.split("\nBodies\n").nth(1).unwrap();
        let body = body.split("\nVelocities\n").next().unwrap();
        body.lines()
            .filter(|l| is_inertia(l))
            .map(|l| l.split_whitespace().nth(2).unwrap().parse().unwrap())
            .collect()
    };
    let (ir, ip) = (inertia(&rd), inertia(&pd));
    assert_eq!(ir.len(), scene.bodies.len());
    assert_eq!(ip.len(), scene.bodies.len());
    let mut differ = 0;
    for (k, ((&r, &p), b)) in ir.iter().zip(&ip).zip(&scene.bodies).enumerate() {
        assert_eq!(
            r.to_bits(),
            b.izz.to_bits(),
            "body {k}: izz is not the scene's"
        );
        let ulps = (r.to_bits() as i64 - p.to_bits() as i64).abs();
        assert!(ulps <= 2, "body {k}: {r:?} vs python {p:?}");
        differ += (ulps != 0) as usize;
    }
    eprintln!(
        "pile_1000: {differ} of {} default izz differ from Python's by 1-2 ulp",
        ir.len()
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// (exit code, stdout, stderr) of `rapier-dem ARGS`.
fn cli(args: &[&str]) -> (i32, String, String) {
    let out = run(Command::new(BIN).args(args));
    (
        out.status.code().unwrap_or(-1),
        text(&out.stdout),
        text(&out.stderr),
    )
}

fn refused(args: &[&str], needles: &[&str]) {
    let (code, stdout, stderr) = cli(args);
    assert_eq!(code, 2, "{args:?}: expected exit 2; stderr: {stderr}");
    assert!(stdout.is_empty(), "{args:?}: stdout {stdout:?}");
    assert!(
        stderr.starts_with("rapier-dem: error: ") && stderr.trim_end().lines().count() == 1,
        "{args:?}: {stderr:?}"
    );
    for n in needles {
        assert!(
            stderr.contains(n),
            "{args:?}: {stderr:?} should mention {n:?}"
        );
    }
}

#[test]
fn bad_input_exits_2() {
    let d = temp_dir("errors");
    let mut v = mixed_scene();
    v["model"] = json!("fraige");
    let fraige = write_scene(&d, "fraige.json", &v);
    v.as_object_mut().unwrap().remove("model"); // the default model is fraige too
    let nomodel = write_scene(&d, "nomodel.json", &v);
    let good = write_scene(&d, "good.json", &mixed_scene());
    let out = d.join("out");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let o = s(&out);

    refused(
        &["export-lammps", &s(&fraige), &o],
        &["fraige.json", "fraige", "lammps-2025"],
    );
    refused(
        &["export-lammps", &s(&nomodel), &o],
        &["nomodel.json", "fraige"],
    );
    assert!(!out.exists(), "a refused export must not create DIR");
    refused(
        &["export-lammps", &s(&good), &o, "--steps", "0"],
        &["--steps", "0"],
    );
    refused(
        &["export-lammps", &s(&good), &o, "--steps", "3000000000"],
        &["2147483647"],
    );
    // DIR is a file.
    refused(
        &["export-lammps", &s(&good), &s(&good)],
        &["good.json", "not a directory"],
    );
    // DIR cannot be created (its parent is a file).
    let below_file = good.join("sub");
    refused(
        &["export-lammps", &s(&good), &s(&below_file)],
        &["cannot create"],
    );
    // No steps anywhere; no bodies; a missing scene.
    let mut v = mixed_scene();
    v.as_object_mut().unwrap().remove("steps");
    let nosteps = write_scene(&d, "nosteps.json", &v);
    refused(&["export-lammps", &s(&nosteps), &o], &["steps", "--steps"]);
    v["bodies"] = json!([]);
    v["steps"] = json!(5);
    let empty = write_scene(&d, "empty.json", &v);
    refused(&["export-lammps", &s(&empty), &o], &["no bodies"]);
    refused(
        &["export-lammps", &s(&d.join("missing.json")), &o],
        &["missing.json", "cannot read"],
    );
    assert!(!out.exists());
    // And the good scene goes through, creating nested directories.
    let nested = d.join("a/b/c");
    let (code, stdout, stderr) = cli(&["export-lammps", &s(&good), &s(&nested)]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("lmp -in") && nested.join("data.scene").is_file());
    let _ = std::fs::remove_dir_all(&d);
}

/// Final `step ke pe` thermo line of a LAMMPS log.
fn final_thermo(log: &str) -> [f64; 3] {
    let mut last = None;
    let mut in_table = false;
    for l in log.lines() {
        let t: Vec<&str> = l.split_whitespace().collect();
        if t.first() == Some(&"Step") {
            in_table = true;
        } else if l.starts_with("Loop time") {
            in_table = false;
        } else if in_table && t.len() == 3 {
            if let (Ok(s), Ok(k), Ok(p)) = (t[0].parse(), t[1].parse(), t[2].parse()) {
                last = Some([s, k, p]);
            }
        }
    }
    last.unwrap_or_else(|| panic!("no thermo line in the LAMMPS output:\n{log}"))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

/// LAMMPS 22 Jul 2025 on the export reaches `rapier-dem run`'s final ke and pe.
#[test]
fn lammps_runs_the_export_to_the_same_energies() {
    let Some(lammps) = common::external::lammps() else {
        return;
    };
    let (lmp, ld) = (lammps.lmp(), lammps.ld_library_path());
    let d = temp_dir("lammps");
    let v = mixed_scene();
    let scene = write_scene(&d, "mixed.json", &v);
    let dir = d.join("export");
    rust_export(&scene, &dir, None);
    let lammps = |input: &str| -> [f64; 3] {
        let out = run(Command::new(&lmp)
            .args(["-in", input, "-log", "none", "-nocite"])
            .current_dir(&dir)
            .env("LD_LIBRARY_PATH", &ld));
        let log = text(&out.stdout);
        assert!(
            out.status.success(),
            "lmp -in {input} failed: {}\n{log}",
            text(&out.stderr)
        );
        final_thermo(&log)
    };

    // rapier-dem's final snapshot.
    let out = run(Command::new(BIN).arg("run").arg(&scene));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let snaps: Value = serde_json::from_slice(&out.stdout).unwrap();
    let last = snaps["snapshots"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .clone();
    assert_eq!(last["step"], 400);
    let (ke, pe) = (last["ke"].as_f64().unwrap(), last["pe"].as_f64().unwrap());
    let ke_trans: f64 = v["bodies"]
        .as_array()
        .unwrap()
        .iter()
        .zip(last["bodies"].as_array().unwrap())
        .filter(|(b, _)| b["fixed"] != json!(true))
        .map(|(b, s)| {
            let m = b["mass"].as_f64().unwrap();
            let (vx, vy) = (
                s["velocity"][0].as_f64().unwrap(),
                s["velocity"][1].as_f64().unwrap(),
            );
            0.5 * m * (vx * vx + vy * vy)
        })
        .sum();
    assert!(pe > 1e-3, "the scene must end in contact (pe {pe})");
    assert!(
        ke - ke_trans > 1e-3,
        "the scene must rotate (ke {ke}, translational {ke_trans})"
    );

    // 1. The export as written, run from DIR. LAMMPS's thermo `ke` is the translational kinetic
    //    energy, printed with 8 significant digits.
    let [step, lke, lpe] = lammps("in.scene");
    assert_eq!(step, 400.0);
    assert!(
        rel(lke, ke_trans) < 1e-7,
        "ke {lke} vs rapier-dem translational {ke_trans}"
    );
    assert!(rel(lpe, pe) < 1e-7, "pe {lpe} vs rapier-dem {pe}");

    eprintln!(
        "LAMMPS thermo (8 digits) vs rapier-dem: ke rel {:e}, pe rel {:e} (bound 1e-7: the \
         printed digits)",
        rel(lke, ke_trans),
        rel(lpe, pe)
    );

    // 2. The same run with full-precision output and `ke` including the rotation
    //    (compute temp/body): rapier-dem's ke and pe to about 100× what is measured (ke
    //    7.6e-16, pe 3.3e-15 relative): a change of k_n by 1e-9 inside the kernel fails it.
    let input = std::fs::read_to_string(dir.join("in.scene")).unwrap();
    assert!(input.ends_with("\nrun 400\n"));
    let check = input.replace(
        "\nrun 400\n",
        "\ncompute tb all temp/body\nthermo_modify temp tb format float %.17g\nrun 400\n",
    );
    std::fs::write(dir.join("in.check"), check).unwrap();
    let [step, lke, lpe] = lammps("in.check");
    assert_eq!(step, 400.0);
    eprintln!(
        "LAMMPS vs rapier-dem after 400 steps: ke rel {:e} (bound 1e-13), pe rel {:e} (bound \
         3e-13)",
        rel(lke, ke),
        rel(lpe, pe)
    );
    assert!(
        rel(lke, ke) < 1e-13,
        "ke {lke:?} vs rapier-dem {ke:?} (rel {:e})",
        rel(lke, ke)
    );
    assert!(
        rel(lpe, pe) < 3e-13,
        "pe {lpe:?} vs rapier-dem {pe:?} (rel {:e})",
        rel(lpe, pe)
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// A `lammps-develop` scene with history exports the rewritten style's commands: `history`,
/// the k_t of `pair_coeff * *` and of every entry (2/7 of its own k_n where the scene gives
/// none, as LAMMPS), and the work terms; read back by the project's LAMMPS input reader, every
/// value equals the scene's bit for bit. A `fraige` scene is refused with the corrections named,
/// and `--model lammps-develop` writes it as the rewritten law.
#[test]
fn develop_scene_exports_the_history_commands() {
    use rapier_dem::app::lammps_io::read_input;
    let d = temp_dir("develop");
    let mut v = mixed_scene();
    v["model"] = json!("lammps-develop");
    v["history"] = json!({"k_t": 123.25});
    v["pair_coeff"] = json!([
        {"types": [1, 2], "k_n": 80.5, "k_na": 1.5, "k_t": 9.75},
        {"types": [2, 3], "k_n": 70.0, "k_na": 0.5}
    ]);
    let scene = write_scene(&d, "develop.json", &v);
    let (_, input) = rust_export(&scene, &d.join("out"), None);
    let script = read_input(&input, "in.scene").unwrap();
    let ps = script.pair_style.as_ref().unwrap();
    let p = &v["params"];
    assert!(ps.history, "{input}");
    for (x, key) in [
        (ps.c_n, "c_n"),
        (ps.c_t, "c_t"),
        (ps.mu, "mu"),
        (ps.delta_ua, "delta_ua"),
        (ps.cutoff, "cutoff"),
    ] {
        assert_eq!(x.to_bits(), p[key].as_f64().unwrap().to_bits(), "{key}");
    }
    let table = script.pair_coeff_table(3).unwrap();
    let get = |i: u32, j: u32| *table.iter().find(|c| (c.i, c.j) == (i, j)).unwrap();
    let all = get(1, 1);
    assert_eq!(
        (all.k_n, all.k_na, all.k_t),
        (
            p["k_n"].as_f64().unwrap(),
            p["k_na"].as_f64().unwrap(),
            Some(123.25)
        )
    );
    assert_eq!((get(1, 2).k_n, get(1, 2).k_t), (80.5, Some(9.75)));
    assert_eq!(get(2, 3).k_t, Some(2.0 / 7.0 * 70.0));
    assert!(
        input.contains("compute w all pair body/rounded/polygon"),
        "{input}"
    );
    assert!(
        input.contains("thermo_style custom step ke pe c_w[1] c_w[2]"),
        "{input}"
    );

    // fraige: refused, naming the corrections; written as the rewritten law on request.
    v["model"] = json!("fraige");
    let scene = write_scene(&d, "fraige.json", &v);
    let out = run(Command::new(BIN)
        .arg("export-lammps")
        .arg(&scene)
        .arg(d.join("no")));
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("the applied contacts' elastic force")
            && err.contains("--model lammps-develop"),
        "{err}"
    );
    assert!(!d.join("no").exists());
    let out = run(Command::new(BIN)
        .args(["export-lammps"])
        .arg(&scene)
        .arg(d.join("as-develop"))
        .args(["--model", "lammps-develop"]));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let written = std::fs::read_to_string(d.join("as-develop/in.scene")).unwrap();
    assert_eq!(
        written.replace(&d.join("as-develop").display().to_string(), "X"),
        input.replace(
            &d.join("out").canonicalize().unwrap().display().to_string(),
            "X"
        )
    );
}

/// A periodic scene (the 2025 periodic fixture's gas of 30 squares drifting through a 36 × 36
/// `p p` box) exported: `boundary p p p` with the scene's box, re-neighbouring every step; LAMMPS
/// runs it to rapier-dem's final ke (with the rotation) and pe to 1e-9.
#[test]
fn lammps_runs_a_periodic_export_to_the_same_energies() {
    let Some(lammps) = common::external::lammps() else {
        return;
    };
    let d = temp_dir("lammps-periodic");
    let mut v: Value = serde_json::from_str(
        &std::fs::read_to_string(
            Path::new(REPO).join("tests/fixtures/lammps-2025-periodic/trajectories/traj_gas.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let mut v = v["scene"].take();
    v["steps"] = json!(400);
    v["snapshot_every"] = json!(400);
    let scene = write_scene(&d, "gas.json", &v);
    let dir = d.join("export");
    let (data, input) = rust_export(&scene, &dir, None);
    assert!(
        input.contains("boundary p p p") && input.contains("check no"),
        "{input}"
    );
    assert!(data.contains("-18.0 18.0 xlo xhi") && data.contains("-18.0 18.0 ylo yhi"));
    let check = input.replace(
        "\nrun 400\n",
        "\ncompute tb all temp/body\nthermo_modify temp tb format float %.17g\nrun 400\n",
    );
    std::fs::write(dir.join("in.check"), check).unwrap();
    let out = run(Command::new(lammps.lmp())
        .args(["-in", "in.check", "-log", "none", "-nocite"])
        .current_dir(&dir)
        .env("LD_LIBRARY_PATH", lammps.ld_library_path()));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let [step, lke, lpe] = final_thermo(&text(&out.stdout));
    let ours = run(Command::new(BIN).arg("run").arg(&scene));
    let snaps: Value = serde_json::from_slice(&ours.stdout).unwrap();
    let last = snaps["snapshots"].as_array().unwrap().last().unwrap();
    let (ke, pe) = (last["ke"].as_f64().unwrap(), last["pe"].as_f64().unwrap());
    let wrapped = last["bodies"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|b| b["image"] != json!([0, 0]))
        .count();
    eprintln!("periodic export: LAMMPS vs rapier-dem after 400 steps: ke rel {:e}, pe rel {:e}; {wrapped} bodies wrapped", rel(lke, ke), rel(lpe, pe));
    assert_eq!(step, 400.0);
    assert!(wrapped > 0);
    assert!(
        rel(lke, ke) < 1e-9 && rel(lpe, pe) < 1e-9,
        "ke {lke} vs {ke}, pe {lpe} vs {pe}"
    );
}
