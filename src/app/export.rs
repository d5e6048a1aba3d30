//! `rapier-dem export-lammps`: a scene as a LAMMPS 22 Jul 2025 data file and input script
//! (`atom_style body rounded/polygon`, `pair_style body/rounded/polygon`, `fix nve/body` +
//! `fix enforce2d`), to run the scene in (MPI) LAMMPS.
//!
//! The files are those `tools/lammps_oracle.py` builds for a run (`_build_case`), with the
//! settings of the benchmark tool: `neighbor SKIN bin` with SKIN = 2·max rounded radius +
//! cutoff + 0.1 (LAMMPS's neighbour cutoff leaves out the rounded radii and the cutoff),
//! LAMMPS's default atom sorting, box padding 5 + T·(v_max + ½) + ½·|g|·T² (T = steps·dt), `thermo_style custom step ke pe`
//! printed at step 0 and at the last step. Numbers are written as Python's `repr` writes them
//! (shortest round-trip digits), so every value reaches LAMMPS bit for bit.
//!
//! Two values are not copied from the file verbatim: the moment of inertia is the scene's
//! (`izz` or the default of scene-format.md as rapier-dem computes it, the one `run` uses), and
//! the velocities of fixed bodies are zero. LAMMPS's thermo `ke` is the translational kinetic
//! energy only (rapier-dem's `ke` also holds ½·izz·ω²).

use std::cell::Cell;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::app::scene::{Scene, SceneError};
use crate::kernel::body::rotate_vertex;
use crate::kernel::Model;

/// Default time step when the scene has no `dt` (as `bench` and the Python exporter).
pub const DEFAULT_DT: f64 = 1e-3;

/// The largest step count LAMMPS's `run` and `thermo` accept (a C `int`).
pub const MAX_STEPS: u64 = i32::MAX as u64;

/// Why a scene cannot be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The scene file is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The scene uses the corrected law, which LAMMPS does not have.
    #[error("{file}: model: \"fraige\" (the default when \"model\" is absent) is the rewritten LAMMPS law with corrections no LAMMPS has ({corrections}): export it as that law with --model lammps-develop (for a LAMMPS built from the develop branch), or give the scene \"model\": \"lammps-2025\" or \"lammps-develop\"")]
    Fraige {
        /// Scene file.
        file: String,
        /// The corrections, named.
        corrections: String,
    },
    /// The scene has no bodies (LAMMPS needs at least one atom).
    #[error("{file}: bodies: the scene has no bodies, nothing to export")]
    NoBodies {
        /// Scene file.
        file: String,
    },
    /// The step count is out of range or missing.
    #[error("{0}")]
    Steps(String),
    /// `dt` is not a finite number > 0.
    #[error("{file}: dt: must be a finite number > 0, got {dt}")]
    Dt {
        /// Scene file.
        file: String,
        /// The offending value.
        dt: f64,
    },
    /// More types than LAMMPS can hold (it allocates arrays of (ntypes + 1)² per pair style).
    #[error("{file}: type: type {max_type} is above the {max} types a LAMMPS export can declare (LAMMPS allocates (ntypes + 1)² per-pair arrays; renumber the types)")]
    TooManyTypes {
        /// Scene file.
        file: String,
        /// The largest type of the scene.
        max_type: usize,
        /// The limit ([`MAX_EXPORT_TYPES`]).
        max: usize,
    },
    /// A derived number (box, skin, inertia, ...) overflowed.
    #[error("{file}: the LAMMPS {what} would hold a non-finite number (coordinates, steps·dt or gravity too large)")]
    NonFinite {
        /// Scene file.
        file: String,
        /// Which file section.
        what: &'static str,
    },
    /// The output directory cannot be created or a file cannot be written.
    #[error("{path}: {action}: {source}")]
    Io {
        /// The path.
        path: String,
        /// What was attempted.
        action: &'static str,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The data file path cannot be written as one word of a LAMMPS input line.
    #[error("{0}: this path cannot be written in a LAMMPS input script (non-UTF-8, or holds both ''' and \"\"\")")]
    Path(String),
}

/// The two files of an export: the data file and the input script.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LammpsFiles {
    /// Contents of the data file (`read_data`).
    pub data: String,
    /// Contents of the input script (`lmp -in`).
    pub input: String,
}

/// Python `repr` of a float: shortest round-trip digits, fixed notation for decimal exponents
/// in [-4, 16), scientific (`1e-05`, `1.5e+16`) otherwise, `.0` on integers.
pub fn py_repr(x: f64) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "nan".into()
        } else if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    let sign = if x.is_sign_negative() { "-" } else { "" };
    if x == 0.0 {
        return format!("{sign}0.0");
    }
    // Rust's `{:e}` gives the shortest round-trip digits, as Python's repr does.
    let sci = format!("{:e}", x.abs());
    let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i64 = exp.parse().unwrap_or(0);
    let digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
    let n = digits.len() as i64;
    let decpt = exp + 1; // digits d1 d2 ... = 0.d1d2... × 10^decpt
    let body = if -4 < decpt && decpt <= 16 {
        if decpt <= 0 {
            format!("0.{}{digits}", "0".repeat((-decpt) as usize))
        } else if decpt >= n {
            format!("{digits}{}.0", "0".repeat((decpt - n) as usize))
        } else {
            let (a, b) = digits.split_at(decpt as usize);
            format!("{a}.{b}")
        }
    } else {
        let (first, rest) = digits.split_at(1);
        let frac = if rest.is_empty() {
            String::new()
        } else {
            format!(".{rest}")
        };
        let es = if exp < 0 { '-' } else { '+' };
        format!("{first}{frac}e{es}{:02}", exp.abs())
    };
    format!("{sign}{body}")
}

/// Numbers of one file, remembering whether any was not finite.
struct Numbers {
    bad: Cell<bool>,
}

impl Numbers {
    fn r(&self, x: f64) -> String {
        if !x.is_finite() {
            self.bad.set(true);
        }
        py_repr(x)
    }
}

/// A path as one word of a LAMMPS input line: as is when plain, else quoted (quotes also
/// stop `$` substitution and `#` comments).
pub fn lammps_word(path: &str) -> Option<String> {
    let plain = !path.is_empty()
        && path
            .chars()
            .all(|c| !c.is_whitespace() && !c.is_control() && !"#$'\"&".contains(c));
    if plain {
        Some(path.to_string())
    } else if !path.contains('"') && !path.chars().any(char::is_control) {
        Some(format!("\"{path}\""))
    } else if !path.contains('\'') && !path.chars().any(char::is_control) {
        Some(format!("'{path}'"))
    } else if !path.contains("\"\"\"") && !path.ends_with('"') && !path.contains('\n') {
        Some(format!("\"\"\"{path}\"\"\""))
    } else {
        None
    }
}

fn read_data_line(data_path: &str) -> Result<String, ExportError> {
    let word = lammps_word(data_path).ok_or_else(|| ExportError::Path(data_path.into()))?;
    Ok(format!("read_data {word}"))
}

/// The corrections of `fraige` that no LAMMPS has, named for the refusal message.
pub fn fraige_corrections() -> &'static str {
    "the Coulomb limit without history is mu times the applied contacts' elastic force (LAMMPS: the deepest contact's alone); \
     the normal in front of an edge is the edge's normal; the contact length does not depend on which body is i"
}

/// Most types an export declares (`N atom types`): LAMMPS allocates its per-type-pair arrays
/// as (ntypes + 1)² (4096 is also the limit of this crate's LAMMPS input reader,
/// `app::lammps_io`).
pub const MAX_EXPORT_TYPES: usize = 4096;

/// The data file and input script that run `steps` steps of `dt` of `scene` in LAMMPS
/// (`data_path`: the data file as written on the `read_data` line; `file` names the scene in
/// errors). `model` overrides the scene's law (`Some(Model::LammpsDevelop)` writes a `fraige`
/// scene as the rewritten LAMMPS law). Refuses the corrected law, an empty scene, `steps`
/// outside 1..=[`MAX_STEPS`], a bad `dt` and numbers that overflow.
///
/// A `lammps-2025` scene runs in LAMMPS 22 Jul 2025 and earlier releases. A `lammps-develop`
/// scene needs a LAMMPS built from the develop branch with the rewritten
/// `pair_style body/rounded/polygon` (the `history` keyword): its input adds `history` when the
/// scene has friction history, the k_t of every `pair_coeff`, and the pair style's work terms
/// (`compute pair body/rounded/polygon`, printed as `c_w[1] c_w[2]` = w_ja, w_diss).
pub fn lammps_files(
    scene: &Scene,
    model: Option<Model>,
    steps: u64,
    dt: f64,
    data_path: &str,
    file: &str,
) -> Result<LammpsFiles, ExportError> {
    let model = model.unwrap_or(scene.model);
    if model == Model::Fraige {
        return Err(ExportError::Fraige {
            file: file.to_string(),
            corrections: fraige_corrections().to_string(),
        });
    }
    let develop = model == Model::LammpsDevelop;
    if scene.bodies.is_empty() {
        return Err(ExportError::NoBodies {
            file: file.to_string(),
        });
    }
    if !(1..=MAX_STEPS).contains(&steps) {
        return Err(ExportError::Steps(format!(
            "steps must be between 1 and {MAX_STEPS} (LAMMPS's run limit), got {steps}"
        )));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ExportError::Dt {
            file: file.to_string(),
            dt,
        });
    }
    let read_data = read_data_line(data_path)?;
    let nonfinite = |what| ExportError::NonFinite {
        file: file.to_string(),
        what,
    };

    let bodies = &scene.bodies;
    let states = &scene.states;
    let n = bodies.len();
    let style = scene.style;
    let ntypes = scene.coeffs.num_types();
    if ntypes > MAX_EXPORT_TYPES {
        return Err(ExportError::TooManyTypes {
            file: file.to_string(),
            max_type: ntypes,
            max: MAX_EXPORT_TYPES,
        });
    }
    let max_rr = bodies
        .iter()
        .map(|b| b.shape.rounded_radius)
        .fold(f64::NEG_INFINITY, f64::max);
    // Space-frame vertex displacements, in the oracle's operation order.
    let space: Vec<Vec<(f64, f64)>> = bodies
        .iter()
        .zip(states)
        .map(|(b, s)| {
            b.shape
                .vertices
                .iter()
                .map(|&v| {
                    let w = rotate_vertex(v, s.theta);
                    (w.x, w.y)
                })
                .collect()
        })
        .collect();
    // LAMMPS atom radius: er + rr (er over the space-frame coordinates), rr for a disk.
    let radii: Vec<f64> = bodies
        .iter()
        .zip(&space)
        .map(|(b, vs)| {
            let rr = b.shape.rounded_radius;
            if vs.len() == 1 {
                rr
            } else {
                vs.iter()
                    .map(|&(x, y)| (x * x + y * y).sqrt())
                    .fold(f64::NEG_INFINITY, f64::max)
                    + rr
            }
        })
        .collect();
    let skin = 2.0 * max_rr + style.cutoff + 0.1;
    // Room for the run: 5 plus the farthest a body can get at its initial speed (+ 0.5)
    // and under gravity in steps·dt, so a long run does not leave LAMMPS's fixed box.
    let t = steps as f64 * dt;
    let vmax = states
        .iter()
        .map(|s| (s.velocity.x * s.velocity.x + s.velocity.y * s.velocity.y).sqrt())
        .fold(0.0, f64::max);
    let (gx, gy) = (scene.gravity.x, scene.gravity.y);
    let g = (gx * gx + gy * gy).sqrt();
    let box_pad = 5.0 + t * (vmax + 0.5) + 0.5 * g * t * t;
    let rmax = radii.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (mut xmin, mut xmax) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in states {
        xmin = xmin.min(s.center.x);
        xmax = xmax.max(s.center.x);
        ymin = ymin.min(s.center.y);
        ymax = ymax.max(s.center.y);
    }
    let (mut xlo, mut xhi) = (xmin - rmax - box_pad, xmax + rmax + box_pad);
    let (mut ylo, mut yhi) = (ymin - rmax - box_pad, ymax + rmax + box_pad);
    // A periodic axis takes the scene's box (LAMMPS wraps the centres into it as read_data
    // does, as rapier-dem does); a non-periodic one stays padded, LAMMPS's f (a body leaving
    // it would be lost there, rapier-dem keeps it).
    let periodic = scene.periodic.map_or([false, false], |b| b.periodic);
    if let Some(b) = scene.periodic {
        if periodic[0] {
            (xlo, xhi) = (b.lo.x, b.hi.x);
        }
        if periodic[1] {
            (ylo, yhi) = (b.lo.y, b.hi.y);
        }
    }

    // ---- data file
    let num = Numbers {
        bad: Cell::new(false),
    };
    let r = |x: f64| num.r(x);
    let mut d = String::new();
    let _ = write!(
        d,
        "rapier-dem scene (generated by rapier-dem export-lammps)\n\n\
         {n} atoms\n{n} bodies\n{ntypes} atom types\n\n\
         {} {} xlo xhi\n{} {} ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # body\n\n",
        r(xlo),
        r(xhi),
        r(ylo),
        r(yhi)
    );
    for (i, (b, s)) in bodies.iter().zip(states).enumerate() {
        let _ = writeln!(
            d,
            "{} {} 1 {} {} {} 0",
            i + 1,
            b.body_type,
            r(b.mass),
            r(s.center.x),
            r(s.center.y)
        );
    }
    d.push_str("\nBodies\n\n");
    for (i, (b, vs)) in bodies.iter().zip(&space).enumerate() {
        let nv = vs.len();
        let _ = writeln!(d, "{} 1 {}", i + 1, 6 + 3 * nv + 1);
        let _ = writeln!(d, "{nv}");
        let half = r(b.izz / 2.0);
        let _ = writeln!(d, "{half} {half} {} 0 0 0", r(b.izz));
        if nv == 1 {
            d.push_str("0 0 0\n");
        } else {
            for &(x, y) in vs {
                let _ = writeln!(d, "{} {} 0", r(x), r(y));
            }
        }
        let _ = writeln!(d, "{}", r(2.0 * b.shape.rounded_radius));
    }
    d.push_str("\nVelocities\n\n");
    for (i, (b, s)) in bodies.iter().zip(states).enumerate() {
        if b.fixed {
            let _ = writeln!(d, "{} 0 0 0 0 0 0", i + 1);
        } else {
            let _ = writeln!(
                d,
                "{} {} {} 0 0 0 {}",
                i + 1,
                r(s.velocity.x),
                r(s.velocity.y),
                r(b.izz * s.omega)
            );
        }
    }
    if num.bad.get() {
        return Err(nonfinite("data file"));
    }

    // ---- input script
    let nverts = bodies.iter().map(|b| b.shape.num_vertices());
    let nmin = nverts.clone().min().unwrap_or(1);
    let nmax = nverts.max().unwrap_or(1);
    // Nmin = 2 segfaults LAMMPS as soon as a rod is present; Nmin = 1 gives the same results.
    let nmin = if nmin == 2 { 1 } else { nmin };
    let mut cmds = vec![
        "units lj".to_string(),
        "dimension 2".into(),
        format!(
            "boundary {} {} p",
            if periodic[0] { "p" } else { "f" },
            if periodic[1] { "p" } else { "f" }
        ),
        format!("atom_style body rounded/polygon {nmin} {nmax}"),
        "atom_modify map array".into(),
        read_data,
        format!("neighbor {} bin", r(skin)),
        // Periodic: re-neighbour (and wrap) every step, as rapier-dem does (the 2025 law's
        // roles of pairs through a boundary change when a body is wrapped).
        if periodic[0] || periodic[1] {
            "neigh_modify delay 0 every 1 check no".into()
        } else {
            "neigh_modify delay 0 every 1 check yes".into()
        },
        "comm_modify vel yes".into(),
        format!(
            "pair_style body/rounded/polygon {} {} {} {} {}{}",
            r(style.c_n),
            r(style.c_t),
            r(style.mu),
            r(style.delta_ua),
            r(style.cutoff),
            if develop && scene.history.is_some() {
                " history"
            } else {
                ""
            }
        ),
    ];
    // The rewritten style's fifth coefficient, k_t: written with history (LAMMPS's default is
    // 2/7 of each entry's own k_n, which the scene's k_t values already are where not given).
    let k_t = |i: u32, j: u32, k_n: f64, default_entry: bool| -> String {
        match (&scene.history, develop) {
            (Some(h), true) => {
                let k = if default_entry {
                    h.k_t.unwrap_or(2.0 / 7.0 * k_n)
                } else {
                    h.k_t_for(i, j, k_n)
                };
                format!(" {}", r(k))
            }
            _ => String::new(),
        }
    };
    let default = scene.default_coeff();
    cmds.push(format!(
        "pair_coeff * * {} {}{}",
        r(default.k_n),
        r(default.k_na),
        k_t(0, 0, default.k_n, true)
    ));
    for &(a, b, c) in scene.pair_coeff_entries() {
        let (a, b) = (a.min(b), a.max(b));
        cmds.push(format!(
            "pair_coeff {a} {b} {} {}{}",
            r(c.k_n),
            r(c.k_na),
            k_t(a, b, c.k_n, false)
        ));
    }
    let mobile: Vec<String> = bodies
        .iter()
        .enumerate()
        .filter(|(_, b)| !b.fixed)
        .map(|(i, _)| (i + 1).to_string())
        .collect();
    if !mobile.is_empty() {
        cmds.push(format!("group mobile id {}", mobile.join(" ")));
        cmds.push("fix 1 mobile nve/body".into());
        // LAMMPS normalises the vector by its length and multiplies by MAG: with MAG computed
        // the same way the acceleration is exactly g when axis-aligned.
        let (gx, gy) = (scene.gravity.x, scene.gravity.y);
        let gm = (gx * gx + gy * gy).sqrt();
        if gm > 0.0 {
            cmds.push(format!(
                "fix 2 mobile gravity {} vector {} {} 0",
                r(gm),
                r(gx),
                r(gy)
            ));
        }
    }
    cmds.push("fix 3 all enforce2d".into());
    cmds.push(format!("timestep {}", r(dt)));
    if develop {
        cmds.push("compute w all pair body/rounded/polygon".into());
        cmds.push("thermo_style custom step ke pe c_w[1] c_w[2]".into());
    } else {
        cmds.push("thermo_style custom step ke pe".into());
    }
    cmds.push("thermo_modify norm no".into());
    cmds.push(format!("thermo {steps}"));
    cmds.push(format!("run {steps}"));
    if num.bad.get() {
        return Err(nonfinite("input script"));
    }
    let mut input = cmds.join("\n");
    input.push('\n');
    Ok(LammpsFiles { data: d, input })
}

/// `rapier-dem export-lammps SCENE.json DIR [--steps S]`: writes `DIR/data.scene` and
/// `DIR/in.scene` (creating DIR) and returns what was written and how to run it.
///
/// Steps default to the scene's `steps`, `dt` to the scene's or [`DEFAULT_DT`]; the
/// `read_data` line holds the absolute path of the data file, so `lmp -in DIR/in.scene` runs
/// from any directory.
pub fn export_lammps(
    scene_path: &str,
    dir: impl AsRef<Path>,
    steps: Option<u64>,
    model: Option<Model>,
) -> Result<String, ExportError> {
    let scene = Scene::from_path(scene_path)?;
    let steps = match (steps, scene.steps()) {
        (Some(0), _) => {
            return Err(ExportError::Steps(
                "--steps must be >= 1, got 0 (LAMMPS would run nothing)".into(),
            ))
        }
        (Some(s), _) => s,
        (None, Some(s)) if s >= 1 => s as u64,
        (None, Some(s)) => {
            return Err(ExportError::Steps(format!(
                "{scene_path}: steps: must be >= 1 to export, got {s} (or give --steps)"
            )))
        }
        (None, None) => {
            return Err(ExportError::Steps(format!(
                "{scene_path}: steps: missing: give --steps or a \"steps\" key"
            )))
        }
    };
    let dt = scene.dt().unwrap_or(DEFAULT_DT);
    let dir = dir.as_ref();
    let io = |path: &Path, action| {
        let path = path.display().to_string();
        move |source| ExportError::Io {
            path,
            action,
            source,
        }
    };
    if dir.exists() && !dir.is_dir() {
        return Err(ExportError::Io {
            path: dir.display().to_string(),
            action: "cannot use as the output directory",
            source: std::io::Error::new(std::io::ErrorKind::AlreadyExists, "not a directory"),
        });
    }
    // Absolute without touching the file system, so that a refused scene creates nothing.
    let abs: PathBuf =
        std::path::absolute(dir).map_err(io(dir, "cannot resolve the output directory"))?;
    let data_path = abs.join("data.scene");
    let input_path = abs.join("in.scene");
    let data_str = data_path
        .to_str()
        .ok_or_else(|| ExportError::Path(data_path.display().to_string()))?;
    let mut files = lammps_files(&scene, model, steps, dt, data_str, scene_path)?;
    std::fs::create_dir_all(&abs).map_err(io(dir, "cannot create the output directory"))?;
    // Now that DIR exists, name it without `..` or symlinks.
    let (data_path, input_path) = match abs.canonicalize() {
        Ok(canon) if canon != abs => {
            let data = canon.join("data.scene");
            if let Some(new) = data.to_str().and_then(|p| read_data_line(p).ok()) {
                let old = read_data_line(data_str)?;
                files.input = files
                    .input
                    .replacen(&format!("{old}\n"), &format!("{new}\n"), 1);
                (data, canon.join("in.scene"))
            } else {
                (data_path, input_path)
            }
        }
        _ => (data_path, input_path),
    };
    std::fs::write(&data_path, &files.data).map_err(io(&data_path, "cannot write"))?;
    std::fs::write(&input_path, &files.input).map_err(io(&input_path, "cannot write"))?;
    let dt_note = if scene.dt().is_some() {
        String::new()
    } else {
        format!(" (the scene has no dt: {DEFAULT_DT})")
    };
    let input_arg = shell_word(&input_path.display().to_string());
    Ok(format!(
        "wrote {} and {}: {} bodies, {steps} steps of dt {}{dt_note}\n\
         run: lmp -in {input_arg}   (MPI: mpirun -np N lmp -in {input_arg})",
        data_path.display(),
        input_path.display(),
        scene.bodies.len(),
        py_repr(dt),
    ))
}

/// A path quoted for a POSIX shell when it needs it.
fn shell_word(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+,:@=%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn py_repr_matches_python() {
        // Expected strings: Python 3 `repr(float)`.
        let cases = [
            (1e16, "1e+16"),
            (1e-5, "1e-05"),
            (0.0001, "0.0001"),
            (123.0, "123.0"),
            (-0.0, "-0.0"),
            (0.0, "0.0"),
            (1.5e300, "1.5e+300"),
            (5e-324, "5e-324"),
            (9999999999999998.0, "9999999999999998.0"),
            (1234567890123456.7, "1234567890123456.8"),
            (0.1, "0.1"),
            (-2.5e-7, "-2.5e-07"),
            (f64::MAX, "1.7976931348623157e+308"),
            (1.5e-323, "1.5e-323"),
            (0.1 + 0.2, "0.30000000000000004"),
            (1e22, "1e+22"),
            (12345.678, "12345.678"),
        ];
        for (x, want) in cases {
            assert_eq!(py_repr(x), want, "{x:?}");
            assert_eq!(want.parse::<f64>().unwrap().to_bits(), x.to_bits());
        }
    }

    #[test]
    fn paths_are_quoted_for_lammps() {
        assert_eq!(lammps_word("/a/b.data").unwrap(), "/a/b.data");
        assert_eq!(lammps_word("/a b/$x#").unwrap(), "\"/a b/$x#\"");
        assert_eq!(lammps_word("/a\"b").unwrap(), "'/a\"b'");
        assert_eq!(lammps_word("/a\"'b").unwrap(), "\"\"\"/a\"'b\"\"\"");
        assert_eq!(lammps_word("/a\n\"'b"), None);
        assert_eq!(shell_word("/a/b"), "/a/b");
        assert_eq!(shell_word("/a b/it's"), "'/a b/it'\\''s'");
    }
}
