//! `rapier_dem::app::lammps_io`: the LAMMPS example inputs and the project's own data files read,
//! malformed files refused with the line named, no panic on mangled input, and the conversion
//! checked against what LAMMPS 22 Jul 2025 reports for `tests/data/lammps/data.mixed`
//! (`expected.mixed.json`, written by `tools/lammps_io_expected.py`).

mod common;

use std::path::PathBuf;

use rapier_dem::app::lammps_io::{
    check_data_against_input, import_bodies, read_data, read_input, read_input_with_vars,
    write_data, DataErrorKind, FixStyle, ImportedBody, LammpsData, Positions, TypeRange,
};
use serde_json::Value;

const REPO: &str = env!("CARGO_MANIFEST_DIR");
const BIN: &str = env!("CARGO_BIN_EXE_rapier-dem");

fn data_dir() -> PathBuf {
    PathBuf::from(REPO).join("tests/data/lammps")
}

fn read_text(name: &str) -> String {
    std::fs::read_to_string(data_dir().join(name)).unwrap()
}

/// The shared LAMMPS examples (skipped with a printed line when absent).
fn examples_dir() -> Option<PathBuf> {
    common::external::lammps_examples()
}

fn by_id(bodies: &[ImportedBody], id: u64) -> &ImportedBody {
    bodies.iter().find(|b| b.id == id).unwrap()
}

#[test]
fn lammps_example_squares() {
    let Some(dir) = examples_dir() else {
        return;
    };
    let text = std::fs::read_to_string(dir.join("data.squares")).unwrap();
    let data = read_data(&text, "data.squares").unwrap();
    assert!(data.warnings.is_empty(), "{:?}", data.warnings);
    assert_eq!(data.atoms.len(), 2);
    assert_eq!(data.header.atom_types, 1);
    assert_eq!(data.header.bounds.lo, [-6.0, -6.0, -0.5]);
    assert!(!data.velocities && !data.image_flags);
    let bodies = import_bodies(&data, Positions::AsWritten).unwrap();
    let square = vec![[-2.0, -2.0], [-2.0, 2.0], [2.0, 2.0], [2.0, -2.0]];
    for (b, center) in bodies.iter().zip([[0.0, 0.0], [5.0, 1.0]]) {
        assert_eq!(b.center, center);
        assert_eq!(b.vertices, square);
        assert_eq!((b.rounded_radius, b.mass, b.izz), (0.25, 1.0, 2.67));
        assert_eq!((b.velocity, b.omega, b.body_type), ([0.0, 0.0], 0.0, 1));
    }

    let script_text = std::fs::read_to_string(dir.join("in.squares")).unwrap();
    let s = read_input(&script_text, "in.squares").unwrap();
    assert_eq!(s.units.as_ref().unwrap().value, "lj");
    assert_eq!(s.dimension.as_ref().unwrap().value, 2);
    assert_eq!(s.read_data.as_ref().unwrap().value, "data.squares");
    let style = s.atom_style.as_ref().unwrap().value;
    assert_eq!((style.nmin, style.nmax), (1, 6));
    let ps = s.pair_style.unwrap();
    assert_eq!(
        (ps.c_n, ps.c_t, ps.mu, ps.delta_ua, ps.cutoff, ps.history),
        (0.1, 0.1, 0.1, 0.5, 0.5, false)
    );
    let table = s.pair_coeff_table(1).unwrap();
    assert_eq!(
        (table[0].k_n, table[0].k_na, table[0].k_t),
        (100.0, 2.0, None)
    );
    assert_eq!(s.dt(), Some(0.001));
    assert_eq!(s.total_steps(), 100000);
    // fix npt/body (continued over two lines) and fix enforce2d
    assert_eq!(s.fixes.len(), 2);
    match &s.fixes[0].style {
        FixStyle::Other { style, args } => {
            assert_eq!(style, "npt/body");
            assert_eq!(
                args.join(" "),
                "temp 0.5 0.5 1.0 x 0.001 0.1 1.0 y 0.001 0.1 1.0 couple xy fixedpoint 0 0 0"
            );
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(s.fixes[1].style, FixStyle::Enforce2d);
    let ignored: Vec<&str> = s.ignored.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        ignored,
        [
            "atom_modify",
            "replicate",
            "velocity",
            "comm_modify",
            "neighbor",
            "neigh_modify",
            "compute",
            "dump",
            "thermo_style",
            "thermo"
        ]
    );
    let replicate = &s.ignored[1];
    assert_eq!(replicate.args, ["4", "4", "1"]);
    assert!(replicate.note.is_some() && s.ignored[2].note.is_some());
    assert_eq!(
        s.ignored[2].args,
        ["all", "create", "0.5", "980411", "dist", "gaussian", "mom", "yes", "rot", "yes"]
    );
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert!(check_data_against_input(&data, &s).is_empty());

    // -var overrides the index variables, as `lmp -var steps 2000 -in in.squares`
    let s = read_input_with_vars(&script_text, "in.squares", &[("steps", &["2000"])]).unwrap();
    assert_eq!(s.runs[0].steps, 2000);

    let wall = std::fs::read_to_string(dir.join("in.wall2d")).unwrap();
    let s = read_input(&wall, "in.wall2d").unwrap();
    assert!(s.ignored.iter().any(|c| c.name == "change_box"));
    assert!(s.fixes.iter().any(
        |f| matches!(&f.style, FixStyle::Other { style, .. } if style == "wall/body/polygon")
    ));
}

#[test]
fn mixed_bodies_data_file() {
    let data = read_data(&read_text("data.mixed"), "data.mixed").unwrap();
    assert!(data.warnings.is_empty(), "{:?}", data.warnings);
    assert!(data.image_flags && data.velocities);
    let ids: Vec<u64> = data.atoms.iter().map(|a| a.id).collect();
    assert_eq!(ids, [7, 3, 12, 1, 5], "the Atoms order is kept");
    let nverts: Vec<usize> = data.atoms.iter().map(|a| a.body.vertices.len()).collect();
    assert_eq!(nverts, [4, 1, 2, 3, 5]);
    let square = data.atom(7).unwrap();
    assert_eq!(square.body.vertices[1], [1.5, -0.3, 0.0]);
    assert_eq!(square.body.inertia.ixy, 0.3);
    assert_eq!(square.body.line, 40);
    assert_eq!(square.velocity_line, Some(26));
    let triangle = data.atom(1).unwrap();
    assert_eq!(
        triangle.body.vertices,
        vec![[0.8, 0.0, 0.0], [-0.4, 0.7, 0.0], [-0.4, -0.7, 0.0]]
    );
    assert_eq!(triangle.body.diameter, 0.2);

    let bodies = import_bodies(&data, Positions::AsWritten).unwrap();
    let disk = by_id(&bodies, 3);
    assert_eq!(disk.vertices, vec![[0.0, 0.0]]);
    assert_eq!(
        (disk.rounded_radius, disk.izz, disk.mass),
        (0.4, 0.056, 0.7)
    );
    assert_eq!(disk.omega, 0.07 / 0.056);
    assert_eq!(
        (disk.center, disk.image, disk.velocity),
        ([4.0, -4.0], [1, -1], [0.1, 0.2])
    );
    let rod = by_id(&bodies, 12);
    assert_eq!(rod.vertices, vec![[1.5, 0.5], [-1.5, -0.5]]);
    assert_eq!((rod.omega, rod.body_type), (-0.2 / 4.5, 3));
    let unwrapped = import_bodies(&data, Positions::Unwrapped).unwrap();
    assert_eq!(by_id(&unwrapped, 3).center, [4.0 + 20.0, -4.0 - 16.0]);
    assert_eq!(by_id(&unwrapped, 12).center, [1.0 - 40.0, 2.0]);
    assert_eq!(by_id(&unwrapped, 1).center, [-6.5, -5.0 + 48.0]);

    let s = read_input(&read_text("in.mixed"), "in.mixed").unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(s.dt(), Some(0.001));
    assert_eq!(s.total_steps(), 2000);
    assert_eq!(s.pair_style.unwrap().cutoff, 0.3);
    // `pair_coeff 3 2` is stored as 2 3 (LAMMPS swaps plain numbers written high-low)
    assert_eq!(s.pair_coeffs[1].i, TypeRange { lo: 2, hi: Some(2) });
    assert_eq!(s.pair_coeffs[1].k_n, 80.0);
    assert_eq!(
        s.pair_coeffs[2].line, 17,
        "a continued command keeps its first line"
    );
    let table: Vec<(u32, u32, f64, f64)> = s
        .pair_coeff_table(3)
        .unwrap()
        .iter()
        .map(|c| (c.i, c.j, c.k_n, c.k_na))
        .collect();
    assert_eq!(
        table,
        [
            (1, 1, 100.0, 2.0),
            (1, 2, 100.0, 2.0),
            (1, 3, 120.0, 0.5),
            (2, 2, 100.0, 2.0),
            (2, 3, 120.0, 0.5),
            (3, 3, 100.0, 2.0)
        ]
    );
    let (g, others) = s.gravity_2d();
    assert!(others.is_empty());
    let len = (0.3f64 * 0.3 + 1.0).sqrt();
    assert_eq!(g, [1.5 * (0.3 / len), 1.5 * (-1.0 / len)]);
    assert!(check_data_against_input(&data, &s).is_empty());
}

/// The conversion against LAMMPS: what the binary reports for data.mixed after `in.mixed`.
#[test]
fn conversion_matches_lammps() {
    let expected: Value = serde_json::from_str(&read_text("expected.mixed.json")).unwrap();
    assert_eq!(expected["lammps"], 20250722);
    let data = read_data(&read_text("data.mixed"), "data.mixed").unwrap();
    let bodies = import_bodies(&data, Positions::AsWritten).unwrap();
    let script = read_input(&read_text("in.mixed"), "in.mixed").unwrap();
    let g = script.gravity_2d().0;
    let f = |v: &Value| v.as_f64().unwrap();
    let atoms = expected["atoms"].as_array().unwrap();
    assert_eq!(atoms.len(), bodies.len());
    for a in atoms {
        let id = a["id"].as_u64().unwrap();
        let b = by_id(&bodies, id);
        let x = &a["x"];
        assert_eq!(b.center, [f(&x[0]), f(&x[1])], "atom {id}");
        assert_eq!(b.image[0] as i64, a["image"][0].as_i64().unwrap());
        assert_eq!(b.image[1] as i64, a["image"][1].as_i64().unwrap());
        assert_eq!(b.velocity, [f(&a["v"][0]), f(&a["v"][1])]);
        assert_eq!(b.mass, f(&a["mass"]));
        assert_eq!(b.body_type as u64, a["type"].as_u64().unwrap());
        // LAMMPS integrates izz itself: write_data gives it back unchanged
        assert_eq!(b.izz, f(&a["izz_written"]), "atom {id}");
        // omega = lz / izz: from compute temp/body (2 KE_rot = omega lz) ...
        let lz = f(&a["angmom"][2]);
        assert_eq!(b.omega * b.izz, lz);
        let w_temp = f(&a["omega_temp"]);
        assert!(
            (b.omega - w_temp).abs() <= 1e-12 * w_temp.abs().max(1e-300),
            "atom {id}: {} vs {w_temp}",
            b.omega
        );
        // ... and from the angle swept over 1000 steps of 1e-5 of fix nve/body
        if let Some(w_rot) = a.get("omega_rotation").map(f) {
            assert!(
                (b.omega - w_rot).abs() <= 1e-8 * b.omega.abs().max(1e-3),
                "atom {id}: {} vs {w_rot}",
                b.omega
            );
        }
        // the space-frame vertices of compute body/local are centre + body-frame vertices at
        // theta = 0, up to LAMMPS's rounding in its principal-axes round trip
        let verts = a["vertices"].as_array().unwrap();
        assert_eq!(verts.len(), b.vertices.len());
        for (v, mine) in verts.iter().zip(&b.vertices) {
            for k in 0..2 {
                let want = f(&v[k]);
                let got = b.center[k] + mine[k];
                assert!(
                    (got - want).abs() <= 4.0 * f64::EPSILON * want.abs().max(1.0),
                    "atom {id}: {got} vs {want}"
                );
            }
            assert!(f(&v[2]).abs() < 1e-15);
        }
        // LAMMPS's atom radius: enclosing radius + rounded radius (rounded radius for a disk)
        let er = if b.vertices.len() == 1 {
            0.0
        } else {
            b.vertices
                .iter()
                .map(|v| v[0].hypot(v[1]))
                .fold(0.0, f64::max)
        };
        let radius = f(&a["radius"]);
        assert!(
            (er + b.rounded_radius - radius).abs() <= 1e-15 * radius,
            "atom {id}"
        );
        // gravity: LAMMPS adds mass · acceleration; the bodies do not touch
        assert_eq!(
            [b.mass * g[0], b.mass * g[1]],
            [f(&a["f"][0]), f(&a["f"][1])],
            "atom {id}"
        );
        // the principal axes: when izz is the largest moment (all but the rod, whose x-y
        // moment equals izz), LAMMPS's first principal axis (body x) is the space z axis
        let atom = data.atom(id).unwrap();
        let i = &atom.body.inertia;
        let xy_max =
            0.5 * (i.ixx + i.iyy) + (0.25 * (i.ixx - i.iyy).powi(2) + i.ixy * i.ixy).sqrt();
        if i.izz > xy_max * (1.0 + 1e-12) {
            let q: Vec<f64> = a["quat"].as_array().unwrap().iter().map(f).collect();
            let (w, qx, qy, qz) = (q[0], q[1], q[2], q[3]);
            let ex = [
                w * w + qx * qx - qy * qy - qz * qz,
                2.0 * (qx * qy + w * qz),
                2.0 * (qx * qz - w * qy),
            ];
            assert!(
                ex[0].abs() < 1e-12 && ex[1].abs() < 1e-12 && (ex[2].abs() - 1.0).abs() < 1e-12,
                "atom {id}: {ex:?}"
            );
        }
    }
}

#[test]
fn lenient_file_reads_with_warnings() {
    let data = read_data(&read_text("data.lenient"), "data.lenient").unwrap();
    let ids: Vec<u64> = data.atoms.iter().map(|a| a.id).collect();
    assert_eq!(ids, [30, 10, 20]);
    let rod = data.atom(20).unwrap();
    assert_eq!(rod.body.vertices, vec![[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]);
    assert_eq!(rod.angmom, [0.2, 0.0, -0.3]);
    let square = data.atom(30).unwrap();
    assert_eq!(
        square.body.inertia.ixz, 1e-17,
        "rounding noise is kept as written"
    );
    let bodies = import_bodies(&data, Positions::AsWritten).unwrap();
    assert_eq!(
        by_id(&bodies, 30).vertices,
        vec![[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
    );
    assert_eq!(by_id(&bodies, 10).omega, 0.1 / 0.02);
    let lines: Vec<usize> = data.warnings.iter().map(|w| w.line).collect();
    let text: Vec<String> = data.warnings.iter().map(|w| w.to_string()).collect();
    assert_eq!(lines, [7, 9, 11, 14, 27, 28, 28, 29, 36], "{text:#?}");
    for (w, needle) in text.iter().zip([
        "tilt",
        "Bodies before Atoms",
        "comment line inside the Bodies",
        "comment after body values",
        "Velocities before Atoms",
        "not blank",
        "vz",
        "lx",
        "outside the box",
    ]) {
        assert!(w.contains(needle), "{w} lacks {needle}");
        assert!(w.starts_with("data.lenient:"), "{w}");
    }
}

#[test]
fn write_data_round_trips() {
    for name in ["data.mixed", "data.lenient"] {
        let data = read_data(&read_text(name), name).unwrap();
        let text = write_data(&data);
        let back = read_data(&text, name).unwrap();
        let expected = |m: &str| m.contains("outside the box") || m.contains("dropped");
        assert!(
            back.warnings.iter().all(|w| expected(&w.message)),
            "{:?}",
            back.warnings
        );
        let strip = |d: &LammpsData| -> Vec<_> {
            d.atoms
                .iter()
                .map(|a| {
                    let mut a = a.clone();
                    a.line = 0;
                    a.velocity_line = None;
                    a.body.line = 0;
                    a
                })
                .collect()
        };
        assert_eq!(strip(&back), strip(&data), "{name}");
        assert_eq!(back.header.bounds, data.header.bounds);
        assert_eq!(back.title, data.title);
    }
}

/// A small valid file; the malformed cases below are edits of it.
const BASE: &str = "\
test data
2 atoms
2 bodies
1 atom types
-10 10 xlo xhi
-10 10 ylo yhi

Atoms # body

1 1 1 1.0 0 0 0
2 1 1 2.0 3 0 0

Bodies

1 1 10
1
0 0 0.5 0 0 0
0 0 0
1.0
2 1 13
2
0 0 1 0 0 0
-1 0 0 1 0 0
0.5

Velocities

1 0 0 0 0 0 0.1
2 0.5 0 0 0 0 0
";

fn edit(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{from:?}");
    BASE.replacen(from, to, 1)
}

/// What a malformed file is, its text, the line the error names and a check of the error.
type Case = (&'static str, String, usize, fn(&DataErrorKind) -> bool);

#[test]
fn malformed_files_name_the_line() {
    use DataErrorKind as K;
    assert!(read_data(BASE, "base").unwrap().warnings.is_empty());
    let styled = edit("Atoms # body", "Atoms # body rounded/polygon");
    assert!(read_data(&styled, "styled").unwrap().warnings.is_empty());
    let truncated_end = BASE.split("-1 0 0 1 0 0").next().unwrap().to_string() + "-1 0 0\n";
    let cases: Vec<Case> = vec![
        ("empty file", String::new(), 1, |k| matches!(k, K::Empty)),
        (
            "missing Bodies",
            BASE.split("\nBodies").next().unwrap().to_string(),
            3,
            |k| {
                matches!(
                    k,
                    K::MissingSection {
                        section: "Bodies",
                        ..
                    }
                )
            },
        ),
        (
            "missing Atoms",
            edit("Atoms # body\n\n1 1 1 1.0 0 0 0\n2 1 1 2.0 3 0 0\n", ""),
            2,
            |k| {
                matches!(
                    k,
                    K::MissingSection {
                        section: "Atoms",
                        ..
                    }
                )
            },
        ),
        (
            "header: more atoms than lines",
            edit("2 atoms", "3 atoms"),
            13,
            |k| {
                matches!(
                    k,
                    K::SectionTooShort {
                        section: "Atoms",
                        got: 2,
                        expected: 3,
                        ..
                    }
                )
            },
        ),
        (
            "header: fewer atoms than lines",
            edit("2 atoms", "1 atoms"),
            11,
            |k| matches!(k, K::ExpectedSection { .. }),
        ),
        (
            "header: fewer bodies",
            edit("2 bodies", "1 bodies"),
            20,
            |k| matches!(k, K::ExpectedSection { .. }),
        ),
        (
            "body count vs atoms",
            edit("2 bodies", "3 bodies"),
            26,
            |k| {
                matches!(
                    k,
                    K::SectionTooShort {
                        section: "Bodies",
                        ..
                    }
                )
            },
        ),
        (
            "bad number",
            edit("2 1 1 2.0 3 0 0", "2 1 1 2.0.0 3 0 0"),
            11,
            |k| {
                matches!(
                    k,
                    K::BadValue {
                        section: "Atoms",
                        ..
                    }
                )
            },
        ),
        ("NaN velocity", edit("2 0.5 0 0", "2 nan 0 0"), 29, |k| {
            matches!(
                k,
                K::BadValue {
                    section: "Velocities",
                    ..
                }
            )
        }),
        (
            "inf position",
            edit("1 1 1 1.0 0 0 0", "1 1 1 1.0 inf 0 0"),
            10,
            |k| matches!(k, K::BadValue { .. }),
        ),
        (
            "overflow",
            edit("1 1 1 1.0 0 0 0", "1 1 1 1e999 0 0 0"),
            10,
            |k| matches!(k, K::BadValue { .. }),
        ),
        (
            "NaN in a body",
            edit("0 0 1 0 0 0\n", "0 0 NaN 0 0 0\n"),
            22,
            |k| {
                matches!(
                    k,
                    K::BadValue {
                        section: "Bodies",
                        ..
                    }
                )
            },
        ),
        ("truncated body stream at EOF", truncated_end, 23, |k| {
            matches!(
                k,
                K::TruncatedBody {
                    id: 2,
                    group: "double",
                    got: 9,
                    expected: 13
                }
            )
        }),
        (
            "truncated body before a section",
            edit("0.5\n\nVelocities", "\nVelocities"),
            25,
            |k| matches!(k, K::TruncatedBody { id: 2, got: 12, .. }),
        ),
        (
            "too many values on a line",
            edit("-1 0 0 1 0 0\n0.5", "-1 0 0 1 0 0 0.5 7"),
            23,
            |k| {
                matches!(
                    k,
                    K::TooManyValues {
                        id: 2,
                        got: 8,
                        remaining: 7,
                        ..
                    }
                )
            },
        ),
        (
            "integer and doubles on one line",
            edit("2 1 13\n2\n", "2 1 13\n2 0 0 1 0 0 0\n"),
            21,
            |k| {
                matches!(
                    k,
                    K::TooManyValues {
                        group: "integer",
                        ..
                    }
                )
            },
        ),
        (
            "unknown header keyword",
            edit("1 atom types", "1 atom types\n3 widgets"),
            5,
            |k| matches!(k, K::UnknownHeader(_)),
        ),
        (
            "ellipsoids",
            edit("1 atom types", "1 atom types\n0 ellipsoids"),
            5,
            |k| matches!(k, K::RefusedHeader { .. }),
        ),
        (
            "bonds",
            edit("1 atom types", "1 atom types\n4 bonds"),
            5,
            |k| matches!(k, K::RefusedHeader { .. }),
        ),
        (
            "tilt",
            edit("-10 10 ylo yhi", "-10 10 ylo yhi\n0.5 0 0 xy xz yz"),
            7,
            |k| matches!(k, K::RefusedHeader { .. }),
        ),
        ("negative count", edit("2 atoms", "-2 atoms"), 2, |k| {
            matches!(k, K::BadHeaderValue { .. })
        }),
        (
            "duplicate header",
            edit("1 atom types", "1 atom types\n-5 5 xlo xhi"),
            6,
            |k| matches!(k, K::DuplicateHeader { first_line: 5, .. }),
        ),
        ("bad box", edit("-10 10 xlo", "10 -10 xlo"), 5, |k| {
            matches!(k, K::BadBox { axis: 'x', .. })
        }),
        ("unknown section", edit("Velocities", "Speeds"), 26, |k| {
            matches!(k, K::UnknownSection(_))
        }),
        (
            "Masses",
            edit("Atoms # body", "Masses\n\n1 1.0\n\nAtoms"),
            8,
            |k| matches!(k, K::UnsupportedSection { .. }),
        ),
        (
            "duplicate section",
            format!("{BASE}\nVelocities\n\n1 0 0 0 0 0 0\n2 0 0 0 0 0 0\n"),
            31,
            |k| matches!(k, K::DuplicateSection { first_line: 26, .. }),
        ),
        (
            "another atom style",
            edit("Atoms # body", "Atoms # sphere"),
            8,
            |k| matches!(k, K::AtomStyle(_)),
        ),
        (
            "point particle",
            edit("2 1 1 2.0 3", "2 1 0 2.0 3"),
            11,
            |k| matches!(k, K::PointParticle(2)),
        ),
        ("bodyflag 2", edit("2 1 1 2.0 3", "2 1 2 2.0 3"), 11, |k| {
            matches!(k, K::BodyFlag { flag: 2, .. })
        }),
        (
            "z not 0",
            edit("2 1 1 2.0 3 0 0", "2 1 1 2.0 3 0 0.1"),
            11,
            |k| matches!(k, K::NotPlanar { what: "z", .. }),
        ),
        (
            "iz not 0",
            edit(
                "1 1 1 1.0 0 0 0\n2 1 1 2.0 3 0 0",
                "1 1 1 1.0 0 0 0 0 0 0\n2 1 1 2.0 3 0 0 1 0 1",
            ),
            11,
            |k| matches!(k, K::NotPlanar { what: "iz", .. }),
        ),
        (
            "mixed image flags",
            edit("1 1 1 1.0 0 0 0", "1 1 1 1.0 0 0 0 0 0 0"),
            11,
            |k| matches!(k, K::ColumnCount { got: 7, .. }),
        ),
        (
            "8 columns",
            edit("1 1 1 1.0 0 0 0", "1 1 1 1.0 0 0 0 5"),
            10,
            |k| matches!(k, K::ColumnCount { got: 8, .. }),
        ),
        (
            "atom type out of range",
            edit("2 1 1 2.0", "2 2 1 2.0"),
            11,
            |k| {
                matches!(
                    k,
                    K::AtomType {
                        atom_type: 2,
                        ntypes: 1,
                        ..
                    }
                )
            },
        ),
        (
            "type not an integer",
            edit("2 1 1 2.0", "2 1.0 1 2.0"),
            11,
            |k| matches!(k, K::BadValue { .. }),
        ),
        ("mass 0", edit("2 1 1 2.0", "2 1 1 0"), 11, |k| {
            matches!(k, K::Mass { .. })
        }),
        (
            "duplicate atom",
            edit("2 1 1 2.0 3", "1 1 1 2.0 3"),
            11,
            |k| {
                matches!(
                    k,
                    K::DuplicateId {
                        section: "Atoms",
                        id: 1,
                        first_line: 10
                    }
                )
            },
        ),
        ("atom id 0", edit("2 1 1 2.0 3", "0 1 1 2.0 3"), 11, |k| {
            matches!(k, K::BadValue { .. })
        }),
        ("duplicate body", edit("2 1 13\n", "1 1 13\n"), 20, |k| {
            matches!(
                k,
                K::DuplicateId {
                    section: "Bodies",
                    id: 1,
                    ..
                }
            )
        }),
        (
            "body of an unknown atom",
            edit("2 1 13\n", "9 1 13\n"),
            20,
            |k| {
                matches!(
                    k,
                    K::UnknownAtom {
                        section: "Bodies",
                        id: 9
                    }
                )
            },
        ),
        (
            "velocity of an unknown atom",
            edit("2 0.5 0 0", "8 0.5 0 0"),
            29,
            |k| {
                matches!(
                    k,
                    K::UnknownAtom {
                        section: "Velocities",
                        id: 8
                    }
                )
            },
        ),
        (
            "3D inertia",
            edit("0 0 1 0 0 0\n", "0 0 1 0 0.1 0\n"),
            20,
            |k| matches!(k, K::Inertia3d { .. }),
        ),
        (
            "vertex z",
            edit("-1 0 0 1 0 0\n", "-1 0 0.2 1 0 0\n"),
            20,
            |k| matches!(k, K::VertexZ { index: 0, .. }),
        ),
        ("N = 0", edit("2 1 13\n2\n", "2 1 13\n0\n"), 21, |k| {
            matches!(k, K::VertexCount { n: 0, .. })
        }),
        ("Ndouble mismatch", edit("2 1 13\n", "2 1 12\n"), 20, |k| {
            matches!(
                k,
                K::DoubleCount {
                    n: 2,
                    expected: 13,
                    got: 12,
                    ..
                }
            )
        }),
        (
            "Ninteger 2",
            edit("2 1 13\n2\n", "2 2 13\n2 0\n"),
            20,
            |k| matches!(k, K::BodyIntegers { ninteger: 2, .. }),
        ),
        (
            "body header of 2 values",
            edit("2 1 13\n", "2 1\n"),
            20,
            |k| {
                matches!(
                    k,
                    K::ColumnCount {
                        section: "Bodies",
                        ..
                    }
                )
            },
        ),
        (
            "negative diameter",
            edit("0.5\n\nVelocities", "-0.5\n\nVelocities"),
            20,
            |k| matches!(k, K::Diameter { .. }),
        ),
        ("izz 0", edit("0 0 0.5 0 0 0", "0 0 0 0 0 0"), 15, |k| {
            matches!(k, K::Izz { .. })
        }),
        (
            "izz negligible",
            edit("0 0 0.5 0 0 0", "1 1 1e-9 0 0 0"),
            15,
            |k| matches!(k, K::Izz { .. }),
        ),
        (
            "disk vertex off centre",
            edit("0 0 0\n1.0", "0.3 0 0\n1.0"),
            15,
            |k| matches!(k, K::DiskVertex { .. }),
        ),
    ];
    for (what, text, line, check) in cases {
        let e = match read_data(&text, "bad.data") {
            Err(e) => e,
            Ok(_) => panic!("{what}: accepted"),
        };
        assert!(check(&e.kind), "{what}: wrong error: {e}");
        assert_eq!(e.line, line, "{what}: {e}");
        let msg = e.to_string();
        assert!(
            msg.starts_with(&format!("bad.data:{line}: ")),
            "{what}: {msg}"
        );
    }
}

#[test]
fn malformed_scripts_name_the_line() {
    let cases = [
        ("pair_style body/rounded/polygon 1 1 1 1\n", 1, "expected"),
        (
            "variable c equal 0.1\n\npair_style body/rounded/polygon ${c} 1 1 1 ${oops}\n",
            3,
            "oops",
        ),
        (
            "pair_style body/rounded/polygon 1 1 1 1 1\npair_coeff * * 1 x\n",
            2,
            "k_na",
        ),
        ("fix 1 all gravity 1 vector 0 &\n 0 1\n", 1, "x-y"),
        ("run 10 every 5 NULL\n", 1, "every"),
        ("timestep 1e999\n", 1, "dt"),
        ("variable a string 'x\n", 1, "quote"),
    ];
    for (text, line, needle) in cases {
        let e = read_input(text, "bad.in").unwrap_err();
        assert_eq!(e.line, line, "{text:?}: {e}");
        let msg = e.to_string();
        assert!(
            msg.starts_with(&format!("bad.in:{line}: ")) && msg.contains(needle),
            "{text:?}: {msg}"
        );
    }
}

/// A small deterministic generator for the mangling tests.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

#[test]
fn mangled_input_never_panics() {
    let data = read_text("data.mixed");
    let script = read_text("in.mixed");
    let squares = examples_dir()
        .and_then(|d| std::fs::read_to_string(d.join("in.squares")).ok())
        .unwrap_or_default();
    // every prefix
    for text in [&data, &script, &squares] {
        for (k, _) in text.char_indices() {
            let _ = read_data(&text[..k], "cut");
            let _ = read_input(&text[..k], "cut");
        }
    }
    // line and word edits
    let words = [
        "",
        "0",
        "-1",
        "1e309",
        "nan",
        "#",
        "&",
        "$",
        "${",
        "$(",
        "\"",
        "'",
        "\"\"\"",
        "*",
        "2*1",
        "Atoms",
        "Bodies",
        "Velocities",
        "99999999999999999999",
        "-0",
        "1.5",
        "x",
        "v_x",
        "$(1/0)",
        "${steps}",
        "4294967296",
    ];
    let mut rng = Lcg(20250722);
    for text in [&data, &script] {
        let lines: Vec<&str> = text.lines().collect();
        for _ in 0..3000 {
            let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            for _ in 0..1 + rng.below(3) {
                let i = rng.below(out.len());
                match rng.below(5) {
                    0 => {
                        out.remove(i);
                    }
                    1 => {
                        let l = out[i].clone();
                        out.insert(i, l);
                    }
                    2 => {
                        let j = rng.below(out.len());
                        out.swap(i, j);
                    }
                    _ => {
                        let mut ws: Vec<String> =
                            out[i].split_whitespace().map(str::to_string).collect();
                        let w = words[rng.below(words.len())].to_string();
                        if ws.is_empty() || rng.below(3) == 0 {
                            let at = rng.below(ws.len() + 1);
                            ws.insert(at, w);
                        } else {
                            let at = rng.below(ws.len());
                            ws[at] = w;
                        }
                        out[i] = ws.join(" ");
                    }
                }
                if out.is_empty() {
                    break;
                }
            }
            let t = out.join("\n");
            if let Ok(d) = read_data(&t, "m") {
                let _ = import_bodies(&d, Positions::Unwrapped);
                let _ = write_data(&d);
            }
            if let Ok(s) = read_input(&t, "m") {
                let _ = s.pair_coeff_table(3);
                let _ = s.gravity_2d();
            }
        }
    }
    // raw bytes
    for _ in 0..2000 {
        let n = rng.below(200);
        let bytes: Vec<u8> = (0..n)
            .map(|_| b" \n\t#$&{}()*'\"0123456789.e-+abxyzAtomsBdie"[rng.below(41)])
            .collect();
        let t = String::from_utf8_lossy(&bytes);
        let _ = read_data(&t, "r");
        let _ = read_input(&t, "r");
    }
}

/// The project's own export (`rapier-dem export-lammps`) reads back to the scene: rotated
/// bodies come back at theta = 0 with their space-frame vertices, fixed bodies are the ones no
/// `fix nve/body` integrates, and the gravity of `group mobile` is the scene's.
#[test]
fn export_lammps_reads_back() {
    let dir = std::env::temp_dir().join(format!("rapier-dem-lammps-io-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = serde_json::json!({
        "model": "lammps-2025",
        "params": {"c_n": 0.1, "c_t": 0.2, "mu": 0.3, "delta_ua": 0.5, "cutoff": 0.3,
                   "k_n": 100.0, "k_na": 2.0},
        "pair_coeff": [{"types": [2, 1], "k_n": 80.0, "k_na": 1.0}],
        "gravity": [0.3, -1.5],
        "bodies": [
            {"center": [0, 0], "vertices": [[-6, -0.5], [6, -0.5], [6, 0.5], [-6, 0.5]],
             "rounded_radius": 0.1, "mass": 10.0, "fixed": true, "type": 2,
             "velocity": [1.0, 2.0], "omega": 3.0},
            {"center": [0.5, 1.2], "theta": 0.7,
             "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
             "rounded_radius": 0.2, "mass": 1.0, "velocity": [0.1, -0.2], "omega": 1.5},
            {"center": [-2.0, 1.0], "vertices": [[0, 0]], "rounded_radius": 0.5, "mass": 0.8,
             "omega": -0.4, "izz": 0.3},
            {"center": [3.0, 1.5], "vertices": [[-0.8, 0], [0.8, 0]], "rounded_radius": 0.15,
             "mass": 0.6, "type": 2, "omega": 2.0}
        ],
        "steps": 100, "dt": 0.002
    });
    let scene_path = dir.join("scene.json");
    std::fs::write(&scene_path, scene.to_string()).unwrap();
    let out = std::process::Command::new(BIN)
        .args([
            "export-lammps",
            scene_path.to_str().unwrap(),
            dir.join("out").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let data_text = std::fs::read_to_string(dir.join("out/data.scene")).unwrap();
    let in_text = std::fs::read_to_string(dir.join("out/in.scene")).unwrap();
    let data = read_data(&data_text, "data.scene").unwrap();
    let script = read_input(&in_text, "in.scene").unwrap();
    assert!(data.warnings.is_empty() && script.warnings.is_empty());
    assert!(check_data_against_input(&data, &script).is_empty());
    let bodies = import_bodies(&data, Positions::AsWritten).unwrap();
    assert_eq!(
        script.integrated(&data),
        Some(vec![false, true, true, true])
    );
    assert_eq!((script.dt(), script.total_steps()), (Some(0.002), 100));
    let ps = script.pair_style.unwrap();
    assert_eq!(
        (ps.c_n, ps.c_t, ps.mu, ps.delta_ua, ps.cutoff),
        (0.1, 0.2, 0.3, 0.5, 0.3)
    );
    let table = script.pair_coeff_table(data.header.atom_types).unwrap();
    let t: Vec<(u32, u32, f64)> = table.iter().map(|c| (c.i, c.j, c.k_n)).collect();
    assert_eq!(t, [(1, 1, 100.0), (1, 2, 80.0), (2, 2, 100.0)]);
    for (b, mobile) in bodies.iter().zip([false, true, true, true]) {
        let g = script.gravity_of(b.id, b.body_type).unwrap();
        if mobile {
            assert!(
                (g[0] - 0.3).abs() < 1e-15 && (g[1] + 1.5).abs() < 1e-15,
                "{g:?}"
            );
        } else {
            assert_eq!(g, [0.0, 0.0]);
        }
    }
    assert_eq!((bodies[0].velocity, bodies[0].omega), ([0.0, 0.0], 0.0));
    let (s, c) = 0.7f64.sin_cos();
    for (v, w) in
        bodies[1]
            .vertices
            .iter()
            .zip([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    {
        let r = [c * w[0] - s * w[1], s * w[0] + c * w[1]];
        assert!(
            (v[0] - r[0]).abs() < 1e-15 && (v[1] - r[1]).abs() < 1e-15,
            "{v:?} vs {r:?}"
        );
    }
    assert_eq!(
        (bodies[1].center, bodies[1].velocity),
        ([0.5, 1.2], [0.1, -0.2])
    );
    assert!((bodies[1].omega - 1.5).abs() < 1e-15);
    assert_eq!(
        (
            bodies[2].vertices.clone(),
            bodies[2].rounded_radius,
            bodies[2].izz
        ),
        (vec![[0.0, 0.0]], 0.5, 0.3)
    );
    assert!((bodies[2].omega + 0.4).abs() < 1e-15);
    assert_eq!(bodies[3].vertices, vec![[-0.8, 0.0], [0.8, 0.0]]);
    assert_eq!(bodies[3].body_type, 2);
    let _ = std::fs::remove_dir_all(&dir);
}
