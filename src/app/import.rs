//! `rapier-dem import-lammps`: a LAMMPS data file of `atom_style body rounded/polygon`, with
//! the parameters of its input script (`--in`) or of a JSON parameter file (`--params`), as a
//! scene ([`SceneFile`]); and the input detection that lets `forces` and `run` take a data
//! file where a scene is expected.
//!
//! Conversion (docs/scene-format.md, "LAMMPS data files"): each atom becomes a body with its
//! centre, the data file's space-frame vertex displacements as body-frame vertices at
//! theta = 0 (a data file has no orientation), rounded radius = diameter / 2, mass,
//! izz = the tensor's zz, velocity, omega = lz / izz and type; bodies are listed by atom ID;
//! a body no `fix nve/body` integrates is `fixed`. The pair style, the `pair_coeff` table,
//! `timestep`, `fix gravity`, `run N` (steps) and `thermo N` (snapshot_every) come from the
//! script; what the scene cannot represent is an error naming the file and line, what it
//! ignores harmlessly is a warning.

use std::collections::HashMap;
use std::fmt;

use serde::{Deserialize, Serialize};

use super::lammps_io::{
    check_data_against_input, import_bodies, read_data, read_input, ConvertError, DataError,
    FixStyle, IgnoredCommand, ImportedBody, InputError, InputScript, LammpsData, Positions,
    TypePairCoeff,
};
use super::scene::{
    BodyFile, HistoryFile, PairCoeffFile, ParamsFile, Scene, SceneError, SceneFile,
};
use crate::kernel::Model;

/// The model of an imported `pair_style` without `history`.
pub const MODEL_2025: &str = "lammps-2025";

/// The model of an imported `pair_style ... history` (LAMMPS develop's friction history).
pub const MODEL_DEVELOP: &str = "lammps-develop";

/// The model names `--model` and the `"model"` key of `--params` accept.
pub const MODELS: &[&str] = &[MODEL_2025, MODEL_DEVELOP, "fraige"];

/// Where a value or a refusal comes from: a file and, when known, a line (1-based).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Origin {
    /// File name (or `--params`, `--model` for inline values).
    pub file: String,
    /// Line, when the value comes from one line.
    pub line: Option<usize>,
}

impl Origin {
    fn at(file: &str, line: usize) -> Self {
        Origin {
            file: file.to_string(),
            line: (line > 0).then_some(line),
        }
    }

    fn file(file: &str) -> Self {
        Origin {
            file: file.to_string(),
            line: None,
        }
    }
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}", self.file),
            None => write!(f, "{}", self.file),
        }
    }
}

/// Why a data file (with its script or parameters) cannot become a scene.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// A file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// File name.
        file: String,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The JSON scene given where a data file or a scene is expected is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The data file is malformed or not representable.
    #[error(transparent)]
    Data(#[from] DataError),
    /// The input script is malformed or not representable.
    #[error(transparent)]
    Input(#[from] InputError),
    /// An atom's values do not convert (non-finite omega).
    #[error(transparent)]
    Convert(#[from] ConvertError),
    /// The `--params` JSON is malformed (path = key path in the document).
    #[error("{file}: {path}: {message}")]
    Params {
        /// File name (or `--params` for inline JSON).
        file: String,
        /// Key path.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// Something the scene cannot represent, or a value out of range, at a file and line.
    #[error("{origin}: {message}")]
    At {
        /// Where.
        origin: Origin,
        /// What is wrong.
        message: String,
    },
}

fn at(origin: Origin, message: impl Into<String>) -> ImportError {
    ImportError::At {
        origin,
        message: message.into(),
    }
}

/// The `--params` document: values that stand in for an input script, or override it.
///
/// Every key is optional; without an input script `params` is required. `params`,
/// `pair_coeff`, `history` are the scene keys of the same name and replace the script's
/// `pair_style`/`pair_coeff` as a whole (so `pair_coeff` and `history` need `params`);
/// `model`, `gravity`, `dt`, `steps`, `snapshot_every` are the scene keys; `fixed` lists the
/// atom IDs of the immovable bodies (replacing "not integrated by `fix nve/body`").
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImportParams {
    /// Force-law name (as the scene key).
    #[serde(default)]
    pub model: Option<String>,
    /// Pair style and default coefficients (as the scene key).
    #[serde(default)]
    pub params: Option<ParamsFile>,
    /// Per type pair coefficients (as the scene key).
    #[serde(default)]
    pub pair_coeff: Option<Vec<PairCoeffFile>>,
    /// Friction history (as the scene key).
    #[serde(default)]
    pub history: Option<HistoryFile>,
    /// Gravity acceleration of the moving bodies.
    #[serde(default)]
    pub gravity: Option<[f64; 2]>,
    /// Time step.
    #[serde(default)]
    pub dt: Option<f64>,
    /// Number of steps.
    #[serde(default)]
    pub steps: Option<i64>,
    /// Snapshot interval in steps.
    #[serde(default)]
    pub snapshot_every: Option<i64>,
    /// Atom IDs of the immovable bodies.
    #[serde(default)]
    pub fixed: Option<Vec<u64>>,
}

impl ImportParams {
    /// Parses a `--params` document; `file` names it in messages.
    pub fn from_json(text: &str, file: &str) -> Result<Self, ImportError> {
        let err = |path: &str, message: String| ImportError::Params {
            file: file.to_string(),
            path: path.to_string(),
            message,
        };
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| err("document", format!("malformed JSON: {e}")))?;
        if !value.is_object() {
            return Err(err(
                "document",
                "the parameters must be a JSON object".into(),
            ));
        }
        let de = &mut serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            err(
                if path == "." { "document" } else { &path },
                e.into_inner().to_string(),
            )
        })
    }

    /// Reads the `--params` argument: inline JSON when its first non-blank character is `{`,
    /// else the path of a JSON file. Returns the parameters and the name used in messages.
    pub fn from_arg(arg: &str) -> Result<(Self, String), ImportError> {
        if is_scene_text(arg) {
            let name = "--params".to_string();
            Ok((Self::from_json(arg, &name)?, name))
        } else {
            let text = read_text(arg)?;
            Ok((Self::from_json(&text, arg)?, arg.to_string()))
        }
    }
}

/// The simulation box of the data file, kept for the scene's future `"box"` key (today the
/// scene is open space and the box is ignored).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImportedBox {
    /// xlo, ylo.
    pub lo: [f64; 2],
    /// xhi, yhi.
    pub hi: [f64; 2],
    /// Periodic in x, y (the script's `boundary`; false without a script).
    pub periodic: [bool; 2],
}

/// A converted data file.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    /// The scene.
    pub scene: SceneFile,
    /// The atom ID of each scene body (bodies are listed by increasing ID).
    pub ids: Vec<u64>,
    /// The image flags (ix, iy) of each scene body (positions are taken as written).
    pub images: Vec<[i32; 2]>,
    /// The data file's box.
    pub sim_box: ImportedBox,
    /// What to tell the user (each `file:line: message`), for stderr.
    pub warnings: Vec<String>,
}

/// A text and the name it is known by in messages.
#[derive(Debug, Clone, Copy)]
pub struct Source<'a> {
    /// File name.
    pub name: &'a str,
    /// Contents.
    pub text: &'a str,
}

/// What accompanies a data file: the input script, the `--params` values, the `--model` name.
#[derive(Debug, Clone, Copy, Default)]
pub struct ImportOptions<'a> {
    /// The input script (`--in`).
    pub input: Option<Source<'a>>,
    /// The parameters (`--params`) and their name in messages.
    pub params: Option<(&'a ImportParams, &'a str)>,
    /// The model (`--model`), overriding every other choice.
    pub model: Option<&'a str>,
}

/// The file arguments of a data-file import, as given on the command line.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LammpsInputs {
    /// `--in INPUT`.
    pub input: Option<String>,
    /// `--params P` (a file, or inline JSON).
    pub params: Option<String>,
    /// `--model M`.
    pub model: Option<String>,
}

impl LammpsInputs {
    fn any(&self) -> bool {
        self.input.is_some() || self.params.is_some() || self.model.is_some()
    }
}

/// Whether a text is a JSON scene rather than a LAMMPS data file: its first non-blank
/// character (after a byte-order mark) is `{`.
pub fn is_scene_text(text: &str) -> bool {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.trim_start().starts_with('{')
}

fn read_text(path: &str) -> Result<String, ImportError> {
    std::fs::read_to_string(path).map_err(|source| ImportError::Io {
        file: path.to_string(),
        source,
    })
}

/// `import-lammps` on files: reads the data file `data_path`, the script and the parameters
/// of `inputs`, and converts them ([`import_lammps_text`]).
pub fn import_lammps(data_path: &str, inputs: &LammpsInputs) -> Result<Imported, ImportError> {
    let text = read_text(data_path)?;
    import_with(data_path, &text, inputs)
}

fn import_with(
    data_path: &str,
    text: &str,
    inputs: &LammpsInputs,
) -> Result<Imported, ImportError> {
    let script_text = match &inputs.input {
        Some(p) => Some(read_text(p)?),
        None => None,
    };
    let params = match &inputs.params {
        Some(arg) => Some(ImportParams::from_arg(arg)?),
        None => None,
    };
    let opts = ImportOptions {
        input: match (&inputs.input, &script_text) {
            (Some(name), Some(text)) => Some(Source { name, text }),
            _ => None,
        },
        params: params.as_ref().map(|(p, n)| (p, n.as_str())),
        model: inputs.model.as_deref(),
    };
    import_lammps_text(
        Source {
            name: data_path,
            text,
        },
        &opts,
    )
}

/// A scene for `forces` and `run`: `path` is a JSON scene (first non-blank character `{`)
/// or a LAMMPS data file, which needs `inputs.input` or `inputs.params` (and, for a run,
/// `dt`, `steps` and `snapshot_every` from them). Returns the scene and the warnings.
pub fn load_scene(
    path: &str,
    inputs: &LammpsInputs,
    for_run: bool,
) -> Result<(Scene, Vec<String>), ImportError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        file: path.to_string(),
        source,
    })?;
    if is_scene_text(&text) {
        if inputs.any() {
            return Err(at(
                Origin::file(path),
                "a JSON scene: --in and --params are for LAMMPS data files only",
            ));
        }
        return Ok((Scene::from_json(&text, path)?, vec![]));
    }
    if !inputs.any() {
        // Not a data file either (no `N atoms` header line): the scene parser's message.
        if serde_json::from_str::<serde_json::Value>(&text).is_ok() || !looks_like_data(&text) {
            return Ok((Scene::from_json(&text, path)?, vec![]));
        }
        read_data(&text, path)?;
        return Err(at(
            Origin::file(path),
            "a LAMMPS data file (not a JSON scene): give its parameters with --in INPUT (the \
             LAMMPS input script) or --params P (JSON)",
        ));
    }
    let imported = import_with(path, &text, inputs)?;
    let s = &imported.scene;
    if for_run {
        for (key, how, present) in [
            ("steps", "`run N`", s.steps.is_some()),
            ("dt", "`timestep`", s.dt.is_some()),
            ("snapshot_every", "`thermo N`", s.snapshot_every.is_some()),
        ] {
            if !present {
                return Err(at(
                    Origin::file(path),
                    format!(
                        "{key}: missing: required to run a LAMMPS data file: give {how} in \
                         --in INPUT or \"{key}\" in --params"
                    ),
                ));
            }
        }
    }
    let scene = Scene::from_file(s, path)?;
    Ok((scene, imported.warnings))
}

/// Whether a text has an `N atoms` header line among its first lines.
fn looks_like_data(text: &str) -> bool {
    text.lines().skip(1).take(200).any(|l| {
        let l = l.split('#').next().unwrap_or("");
        let w: Vec<&str> = l.split_whitespace().collect();
        w.len() == 2 && w[1] == "atoms" && w[0].bytes().all(|c| c.is_ascii_digit())
    })
}

/// Fix styles that only produce output: ignored without a warning.
const OUTPUT_FIXES: &[&str] = &[
    "ave/time",
    "ave/atom",
    "ave/chunk",
    "ave/histo",
    "ave/histo/weight",
    "ave/correlate",
    "ave/correlate/long",
    "print",
    "vector",
    "balance",
    "store/state",
];

/// Commands that change neither the system nor the dynamics: ignored without a warning.
const SILENT: &[&str] = &[
    "neighbor",
    "neigh_modify",
    "comm_modify",
    "comm_style",
    "atom_modify",
    "thermo",
    "thermo_style",
    "thermo_modify",
    "dump",
    "dump_modify",
    "undump",
    "compute",
    "uncompute",
    "compute_modify",
    "write_data",
    "write_restart",
    "write_dump",
    "write_coeff",
    "restart",
    "log",
    "print",
    "echo",
    "processors",
    "package",
    "suffix",
    "timer",
    "info",
    "partition",
    "plugin",
    "lattice",
    "region",
    "quit",
];

/// How a command the script reader does not interpret is treated.
fn refusal(c: &IgnoredCommand) -> Option<Result<(), String>> {
    let name = c.name.as_str();
    let first = c.args.first().map(String::as_str);
    Some(match name {
        "replicate" => Err(
            "replicate: the scene holds the data file's bodies only (replicate \
                            in LAMMPS, `write_data`, and import that file)"
                .into(),
        ),
        "velocity" => Err(
            "velocity: sets velocities the data file does not hold (put them in \
                           its Velocities section, e.g. by LAMMPS `write_data` after this command)"
                .into(),
        ),
        "create_atoms" | "delete_atoms" | "displace_atoms" | "set" | "change_box"
        | "read_restart" | "read_dump" | "create_box" | "mass" | "reset_atoms" => Err(format!(
            "{name}: changes the system the data file describes: not representable"
        )),
        "include" | "jump" | "label" | "next" | "if" | "loop" | "clear" | "python" => Err(format!(
            "{name}: changes the flow of the script, which is not followed"
        )),
        "minimize" | "rerun" | "run_style" if !(name == "run_style" && first == Some("verlet")) => {
            Err(format!(
                "{name}: not a Verlet dynamics run: only `run N` is representable"
            ))
        }
        "newton" if c.args.iter().any(|a| a == "off") => Err(
            "newton off: pair body/rounded/polygon needs newton_pair on (LAMMPS refuses it too)"
                .into(),
        ),
        "newton" | "run_style" => Ok(()),
        _ if SILENT.contains(&name) => Ok(()),
        _ => return None,
    })
}

/// The coefficient set of an imported scene.
struct Coefficients {
    params: ParamsFile,
    pair_coeff: Vec<PairCoeffFile>,
    history: Option<HistoryFile>,
    /// Origin of `params` (the pair_style line or the --params file).
    style_origin: Origin,
    /// Origin of `params.k_n`/`k_na` (a pair_coeff line).
    default_origin: Origin,
    /// Origin of each entry.
    entry_origins: Vec<Origin>,
    /// The pair style asked for `history`.
    wants_history: bool,
}

/// The scene's `params` default and `pair_coeff` entries for a `pair_coeff` table: the
/// default is the most common (k_n, k_na); the entries are the other pairs and every pair
/// whose explicit k_t must be written (see the module docs of the scene format).
fn coefficients_from_table(
    table: &[TypePairCoeff],
    keep_k_t: bool,
    file: &str,
) -> (f64, f64, Option<f64>, Vec<(TypePairCoeff, bool)>, Origin) {
    let mut count: HashMap<(u64, u64), (usize, usize)> = HashMap::new();
    for (k, c) in table.iter().enumerate() {
        let e = count
            .entry((c.k_n.to_bits(), c.k_na.to_bits()))
            .or_insert((0, k));
        e.0 += 1;
    }
    let best = count
        .values()
        .max_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)))
        .map_or(0, |v| v.1);
    let d = table[best];
    // history.k_t: the most common k_t when every pair has one, else none (2/7·k_n).
    let all_k_t = keep_k_t && table.iter().all(|c| c.k_t.is_some());
    let hist_k_t = if all_k_t {
        let mut kc: HashMap<u64, (usize, usize)> = HashMap::new();
        for (k, c) in table.iter().enumerate() {
            let e = kc.entry(c.k_t.unwrap_or(0.0).to_bits()).or_insert((0, k));
            e.0 += 1;
        }
        kc.values()
            .max_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)))
            .and_then(|v| table[v.1].k_t)
    } else {
        None
    };
    let mut entries = Vec::new();
    for c in table {
        let same = c.k_n.to_bits() == d.k_n.to_bits() && c.k_na.to_bits() == d.k_na.to_bits();
        let k_t_needed = keep_k_t
            && match (c.k_t, hist_k_t) {
                (Some(k), Some(h)) => k.to_bits() != h.to_bits(),
                (Some(_), None) => true,
                _ => false,
            };
        if !same || k_t_needed {
            // With history.k_t set, every written entry carries its k_t (LAMMPS develop does
            // not let an entry inherit the `* *` k_t).
            entries.push((*c, keep_k_t && c.k_t.is_some()));
        }
    }
    (d.k_n, d.k_na, hist_k_t, entries, Origin::at(file, d.line))
}

/// Converts a data file and its script or parameters to a scene ([`Imported`]): every error
/// names the file and line; what is dropped or may differ from LAMMPS is in the warnings.
pub fn import_lammps_text(
    data_src: Source<'_>,
    opts: &ImportOptions<'_>,
) -> Result<Imported, ImportError> {
    let data = read_data(data_src.text, data_src.name)?;
    let script = match opts.input {
        Some(s) => Some(read_input(s.text, s.name)?),
        None => None,
    };
    let mut warnings: Vec<String> = data
        .warnings
        .iter()
        .map(|w| format!("{}:{}: {}", w.file, w.line, w.message))
        .collect();
    if let Some(s) = &script {
        warnings.extend(
            s.warnings
                .iter()
                // Settings after a run are refused below; `history` and k_t are reported
                // against the model chosen (the reader assumes LAMMPS 22 Jul 2025).
                .filter(|w| {
                    !(w.message.contains("after the run at line")
                        || w.message.contains("is a LAMMPS develop keyword")
                        || w.message.contains("(5th value) is used by LAMMPS develop"))
                })
                .map(|w| format!("{}:{}: {}", w.file, w.line, w.message)),
        );
        check_script(s, &data, &mut warnings)?;
    }
    let params = opts.params;
    let pfile = params.map_or("", |p| p.1);
    let p = params.map(|p| p.0);

    // ---- bodies, by atom ID
    let mut bodies = import_bodies(&data, Positions::AsWritten)?;
    let integrated: Vec<bool> = match (p.and_then(|p| p.fixed.as_ref()), &script) {
        (Some(fixed), _) => {
            for id in fixed {
                if data.atom(*id).is_none() {
                    return Err(at(
                        Origin::file(pfile),
                        format!("fixed: atom ID {id} is not in {}", data.file),
                    ));
                }
            }
            data.atoms.iter().map(|a| !fixed.contains(&a.id)).collect()
        }
        (None, Some(s)) => integrated_of(s, &data, &mut warnings)?,
        (None, None) => vec![true; data.atoms.len()],
    };
    let mut order: Vec<usize> = (0..bodies.len()).collect();
    order.sort_by_key(|&k| bodies[k].id);
    if order.iter().enumerate().any(|(k, &o)| k != o) {
        warnings.push(format!(
            "{}:{}: the Atoms section is not in atom-ID order: the scene lists the bodies by ID \
             (LAMMPS with `atom_modify sort 0 0.0` evaluates pairs in file order, so its forces \
             can differ from the scene's unless the file is reordered)",
            data.file,
            data.atoms.first().map_or(0, |a| a.line)
        ));
    }
    let moving: Vec<bool> = order.iter().map(|&k| integrated[k]).collect();
    let sorted: Vec<ImportedBody> = order.iter().map(|&k| bodies[k].clone()).collect();
    bodies = sorted;
    let atom_of = |k: usize| &data.atoms[order[k]];

    // ---- coefficients
    let coeffs = coefficients(&data, script.as_ref(), p, pfile, &mut warnings)?;

    // ---- model
    let (model, model_origin) = match (opts.model, p.and_then(|p| p.model.clone())) {
        (Some(m), _) => (m.to_string(), Origin::file("--model")),
        (None, Some(m)) => (m, Origin::file(pfile)),
        (None, None) => (
            if coeffs.wants_history {
                MODEL_DEVELOP
            } else {
                MODEL_2025
            }
            .to_string(),
            coeffs.style_origin.clone(),
        ),
    };
    if !MODELS.contains(&model.as_str()) {
        return Err(at(
            model_origin,
            format!(
                "model: unknown model {model:?} (known: {})",
                MODELS
                    .iter()
                    .map(|m| format!("{m:?}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    let mut coeffs = coeffs;
    if model == MODEL_2025 && coeffs.wants_history {
        warnings.push(format!(
            "{}: model lammps-2025: LAMMPS 22 Jul 2025 ignores `history` and k_t: dropped",
            coeffs.style_origin
        ));
        coeffs.history = None;
        for e in &mut coeffs.pair_coeff {
            e.k_t = None;
        }
    }

    // ---- gravity
    let (gravity, gravity_origin) = match (p.and_then(|p| p.gravity), &script) {
        (Some(g), _) => (Some(g), Origin::file(pfile)),
        (None, Some(s)) => gravity_of(s, &bodies, &moving)?,
        (None, None) => (None, Origin::file(data_src.name)),
    };

    // ---- run keys
    let mut run_origins: HashMap<&'static str, Origin> = HashMap::new();
    let (mut dt, mut steps, mut every) = (None, None, None);
    if let Some(s) = &script {
        dt = s.dt();
        run_origins.insert(
            "dt",
            s.timestep
                .as_ref()
                .map_or(Origin::file(&s.file), |t| Origin::at(&s.file, t.line)),
        );
        if let Some(first) = s.runs.first() {
            steps = Some(s.total_steps() as i64);
            run_origins.insert("steps", Origin::at(&s.file, first.line));
            if s.runs.len() > 1 {
                warnings.push(format!(
                    "{}:{}: {} runs: imported as one run of {} steps (LAMMPS sets each run up \
                     again, recomputing the forces with the full-step velocities: with damping \
                     the trajectories differ slightly)",
                    s.file,
                    s.runs[1].line,
                    s.runs.len(),
                    s.total_steps()
                ));
            }
        }
        let (th, th_origin) = thermo_of(s, &mut warnings);
        run_origins.insert("snapshot_every", th_origin);
        every = match (th, steps) {
            (Some(n), _) if n > 0 => Some(n),
            (_, Some(st)) => Some(st.max(1)),
            _ => None,
        };
    }
    if let Some(p) = p {
        for (key, value, slot) in [
            ("steps", p.steps, &mut steps),
            ("snapshot_every", p.snapshot_every, &mut every),
        ] {
            if value.is_some() {
                *slot = value;
                run_origins.insert(key, Origin::file(pfile));
            }
        }
        if p.dt.is_some() {
            dt = p.dt;
            run_origins.insert("dt", Origin::file(pfile));
        }
    }
    let origin_of = |key: &str| {
        run_origins
            .get(key)
            .cloned()
            .unwrap_or_else(|| Origin::file(pfile))
    };
    if let Some(d) = dt {
        if !(d.is_finite() && d > 0.0) {
            return Err(at(
                origin_of("dt"),
                format!("dt: must be a finite number > 0, got {d}"),
            ));
        }
    }
    if let Some(s) = steps {
        if s < 0 {
            return Err(at(
                origin_of("steps"),
                format!("steps: must be >= 0, got {s}"),
            ));
        }
    }
    if let Some(e) = every {
        if e < 1 {
            return Err(at(
                origin_of("snapshot_every"),
                format!("snapshot_every: must be >= 1, got {e}"),
            ));
        }
    }

    // ---- fixed bodies with velocities
    for (k, b) in bodies.iter().enumerate() {
        if !moving[k] && (b.velocity != [0.0, 0.0] || b.omega != 0.0) {
            warnings.push(format!(
                "{}:{}: atom {} is not integrated (a fixed body) but has a velocity or angular \
                 momentum: a scene's fixed body has zero velocity, LAMMPS's damping would use it",
                data.file,
                atom_of(k).velocity_line.unwrap_or(atom_of(k).line),
                b.id
            ));
        }
    }

    let b = data.header.bounds;
    let periodic = script
        .as_ref()
        .and_then(|s| s.boundary.as_ref())
        .map_or([false, false], |bd| {
            [bd.value[0] == "p", bd.value[1] == "p"]
        });
    let scene = SceneFile {
        sim_box: (periodic[0] || periodic[1]).then_some(crate::app::scene::BoxFile {
            lo: [b.lo[0], b.lo[1]],
            hi: [b.hi[0], b.hi[1]],
            periodic,
        }),
        model: Some(model.clone()),
        params: coeffs.params,
        pair_coeff: (!coeffs.pair_coeff.is_empty()).then(|| coeffs.pair_coeff.clone()),
        gravity,
        history: coeffs.history,
        bodies: bodies
            .iter()
            .zip(&moving)
            .map(|(b, &m)| BodyFile {
                center: b.center,
                theta: None,
                vertices: b.vertices.clone(),
                rounded_radius: b.rounded_radius,
                mass: b.mass,
                velocity: Some(b.velocity),
                omega: Some(b.omega),
                izz: Some(b.izz),
                body_type: Some(i64::from(b.body_type)),
                fixed: (!m).then_some(true),
            })
            .collect(),
        steps,
        dt,
        snapshot_every: every,
    };

    // ---- validation, errors mapped back to their lines
    let mut check = scene.clone();
    if Model::from_name(&model).is_none() {
        warnings.push(format!(
            "{model_origin}: model {model}: this build's scene parser does not know it yet: \
             the scene is checked as \"fraige\" (same keys)"
        ));
        check.model = Some("fraige".into());
    }
    if let Err(e) = Scene::from_file(&check, data_src.name) {
        let (path, message) = match &e {
            SceneError::Invalid { path, message, .. } | SceneError::Parse { path, message, .. } => {
                (path.clone(), message.clone())
            }
            SceneError::Io { .. } => return Err(e.into()),
        };
        let index = |rest: &str| -> Option<(usize, String)> {
            let (k, key) = rest.split_once(']')?;
            Some((k.parse().ok()?, key.trim_start_matches('.').to_string()))
        };
        let (origin, what) = if let Some((k, key)) = path.strip_prefix("bodies[").and_then(index) {
            let origin = match (key.as_str(), order.get(k)) {
                (_, None) => Origin::file(&data.file),
                ("vertices" | "rounded_radius" | "izz", Some(_)) => {
                    Origin::at(&data.file, atom_of(k).body.line)
                }
                (v, Some(_)) if v.starts_with("velocity") || v == "omega" => Origin::at(
                    &data.file,
                    atom_of(k).velocity_line.unwrap_or(atom_of(k).line),
                ),
                (_, Some(_)) => Origin::at(&data.file, atom_of(k).line),
            };
            let id = bodies.get(k).map_or(0, |b| b.id);
            (origin, format!("atom {id}: {key}"))
        } else if let Some((k, _)) = path.strip_prefix("pair_coeff[").and_then(index) {
            let origin = coeffs
                .entry_origins
                .get(k)
                .cloned()
                .unwrap_or_else(|| coeffs.style_origin.clone());
            (origin, path)
        } else if path == "params.k_n" || path == "params.k_na" {
            (coeffs.default_origin.clone(), path)
        } else if path.starts_with("params") || path.starts_with("history") {
            (coeffs.style_origin.clone(), path)
        } else if path.starts_with("gravity") {
            (gravity_origin.clone(), path)
        } else if path == "model" {
            (model_origin.clone(), path)
        } else if path == "type" {
            (Origin::file(&data.file), path)
        } else {
            (origin_of(&path), path)
        };
        return Err(at(origin, format!("{what}: {message}")));
    }

    Ok(Imported {
        scene,
        ids: bodies.iter().map(|b| b.id).collect(),
        images: bodies.iter().map(|b| b.image).collect(),
        sim_box: ImportedBox {
            lo: [b.lo[0], b.lo[1]],
            hi: [b.hi[0], b.hi[1]],
            periodic,
        },
        warnings,
    })
}

/// Refuses the commands and fixes of `s` that the scene cannot represent and warns about the
/// ones it ignores.
fn check_script(
    s: &InputScript,
    data: &LammpsData,
    warnings: &mut Vec<String>,
) -> Result<(), ImportError> {
    let here = |line: usize| Origin::at(&s.file, line);
    for c in &s.ignored {
        match refusal(c) {
            Some(Ok(())) => {}
            Some(Err(m)) => return Err(at(here(c.line), m)),
            None => warnings.push(format!(
                "{}:{}: `{}` is not interpreted: ignored",
                s.file, c.line, c.name
            )),
        }
    }
    for f in &s.fixes {
        if let FixStyle::Other { style, .. } = &f.style {
            if style == "halt" {
                warnings.push(format!(
                    "{}:{}: fix halt is ignored: the scene runs every step",
                    s.file, f.line
                ));
            } else if !OUTPUT_FIXES.contains(&style.as_str()) {
                return Err(at(
                    here(f.line),
                    format!(
                        "fix {} {style}: not representable (a scene integrates with nve/body, \
                         enforce2d and one gravity only)",
                        f.id
                    ),
                ));
            }
        }
    }
    // Settings changed after the first run: a scene has one set for the whole run.
    if let Some(first) = s.runs.first() {
        let mut later: Vec<(usize, String)> = vec![];
        if let Some(ps) = &s.pair_style {
            later.push((ps.line, "pair_style".into()));
        }
        later.extend(s.pair_coeffs.iter().map(|c| (c.line, "pair_coeff".into())));
        if let Some(t) = &s.timestep {
            later.push((t.line, "timestep".into()));
        }
        later.extend(s.fixes.iter().map(|f| (f.line, format!("fix {}", f.id))));
        if let Some((line, what)) = later.into_iter().filter(|(l, _)| *l > first.line).min() {
            return Err(at(
                here(line),
                format!(
                    "{what} after the run at line {}: a scene has one set of settings for the \
                     whole run (split the script at the run)",
                    first.line
                ),
            ));
        }
        if let Some(w) = s
            .warnings
            .iter()
            .find(|w| w.message.contains("after the run at line"))
        {
            return Err(at(
                here(w.line),
                format!(
                    "{}: a scene has one set of settings for the whole run",
                    w.message
                ),
            ));
        }
    }
    if let Some(rd) = &s.read_data {
        let base = |p: &str| {
            std::path::Path::new(p)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
        };
        if base(&rd.value) != base(&data.file) {
            warnings.push(format!(
                "{}:{}: the script reads `{}`; importing {} instead",
                s.file, rd.line, rd.value, data.file
            ));
        }
    }
    if let Some(bd) = &s.boundary {
        for axis in &bd.value[..2] {
            if axis.starts_with('s') || axis.starts_with('m') || axis.len() > 1 {
                return Err(at(
                    here(bd.line),
                    format!(
                        "boundary {} {} {}: a scene's axis is periodic (p) or unbounded (f); \
                         shrink-wrapped or mixed boundaries are refused",
                        bd.value[0], bd.value[1], bd.value[2]
                    ),
                ));
            }
        }
        if bd.value[..2].iter().any(|a| a == "f") {
            warnings.push(format!(
                "{}:{}: boundary {} {} {}: a non-periodic axis is unbounded in the scene (LAMMPS's \
                 f loses the atoms that leave the box)",
                s.file, bd.line, bd.value[0], bd.value[1], bd.value[2]
            ));
        }
    }
    let table_err = s
        .pair_coeff_table(data.header.atom_types)
        .err()
        .map(|e| e.to_string());
    for m in check_data_against_input(data, s) {
        if Some(&m) != table_err.as_ref() {
            warnings.push(m);
        }
    }
    Ok(())
}

/// Whether each atom (data order) is integrated, from the script's `fix nve/body` commands.
fn integrated_of(
    s: &InputScript,
    data: &LammpsData,
    warnings: &mut Vec<String>,
) -> Result<Vec<bool>, ImportError> {
    let nve: Vec<_> = s
        .fixes
        .iter()
        .filter(|f| f.style == FixStyle::NveBody)
        .collect();
    if nve.is_empty() {
        warnings.push(format!(
            "{}: no fix nve/body: every body is immovable (fixed)",
            s.file
        ));
    }
    let mut out = Vec::with_capacity(data.atoms.len());
    for a in &data.atoms {
        let mut by: Option<&super::lammps_io::Fix> = None;
        for f in &nve {
            let inside = s
                .in_group(&f.group, a.id, a.atom_type)
                .ok_or_else(|| group_error(s, f))?;
            if inside {
                if let Some(first) = by {
                    return Err(at(
                        Origin::at(&s.file, f.line),
                        format!(
                            "atom {} is integrated by two fix nve/body ({} at line {} and {}): \
                             LAMMPS would move it twice per step",
                            a.id, first.id, first.line, f.id
                        ),
                    ));
                }
                by = Some(f);
            }
        }
        out.push(by.is_some());
    }
    Ok(out)
}

fn group_error(s: &InputScript, f: &super::lammps_io::Fix) -> ImportError {
    let detail = match s.groups.iter().find(|g| g.name == f.group) {
        Some(g) => format!(
            "group {} (line {}) is not defined by atom IDs or types",
            g.name, g.line
        ),
        None => format!("group {} is not defined", f.group),
    };
    at(
        Origin::at(&s.file, f.line),
        format!(
            "fix {}: cannot tell which bodies it acts on: {detail}",
            f.id
        ),
    )
}

/// The scene gravity: the acceleration every moving body gets from the script's
/// `fix gravity` commands (refused when they differ between moving bodies).
fn gravity_of(
    s: &InputScript,
    bodies: &[ImportedBody],
    moving: &[bool],
) -> Result<(Option<[f64; 2]>, Origin), ImportError> {
    let gfixes: Vec<_> = s
        .fixes
        .iter()
        .filter(|f| matches!(f.style, FixStyle::Gravity(_)))
        .collect();
    let origin = gfixes
        .first()
        .map_or(Origin::file(&s.file), |f| Origin::at(&s.file, f.line));
    if gfixes.is_empty() {
        return Ok((None, origin));
    }
    let mut first: Option<(&ImportedBody, [f64; 2])> = None;
    for (b, _) in bodies.iter().zip(moving).filter(|(_, &m)| m) {
        let g = match s.gravity_of(b.id, b.body_type) {
            Some(g) => g,
            None => {
                let f = gfixes
                    .iter()
                    .find(|f| s.in_group(&f.group, b.id, b.body_type).is_none())
                    .unwrap_or(&gfixes[0]);
                return Err(group_error(s, f));
            }
        };
        match first {
            None => first = Some((b, g)),
            Some((b0, g0)) => {
                if g0[0].to_bits() != g[0].to_bits() || g0[1].to_bits() != g[1].to_bits() {
                    let f = gfixes
                        .iter()
                        .find(|f| {
                            s.in_group(&f.group, b.id, b.body_type)
                                != s.in_group(&f.group, b0.id, b0.body_type)
                        })
                        .unwrap_or(&gfixes[0]);
                    return Err(at(
                        Origin::at(&s.file, f.line),
                        format!(
                            "fix {} gravity: atoms {} and {} (both integrated) get different \
                             gravity ({:?} and {:?}): a scene has one gravity for every moving body",
                            f.id, b0.id, b.id, g0, g
                        ),
                    ));
                }
            }
        }
    }
    Ok((first.map(|(_, g)| g).filter(|g| *g != [0.0, 0.0]), origin))
}

/// The last `thermo N` (N >= 0) of the script and its origin.
fn thermo_of(s: &InputScript, warnings: &mut Vec<String>) -> (Option<i64>, Origin) {
    let Some(c) = s.ignored.iter().rev().find(|c| c.name == "thermo") else {
        return (None, Origin::file(&s.file));
    };
    let origin = Origin::at(&s.file, c.line);
    match c.args.first().and_then(|a| a.parse::<i64>().ok()) {
        Some(n) if n >= 0 && c.args.len() == 1 => (Some(n), origin),
        _ => {
            warnings.push(format!(
                "{}:{}: thermo {}: not a step count: snapshot_every not taken from it",
                s.file,
                c.line,
                c.args.join(" ")
            ));
            (None, origin)
        }
    }
}

/// The coefficient set: from `--params` (`params`, `pair_coeff`, `history`), else from the
/// script's `pair_style` and `pair_coeff` table.
fn coefficients(
    data: &LammpsData,
    script: Option<&InputScript>,
    p: Option<&ImportParams>,
    pfile: &str,
    warnings: &mut Vec<String>,
) -> Result<Coefficients, ImportError> {
    if let Some(p) = p {
        if let Some(params) = p.params {
            let n = p.pair_coeff.as_ref().map_or(0, Vec::len);
            return Ok(Coefficients {
                params,
                pair_coeff: p.pair_coeff.clone().unwrap_or_default(),
                history: p.history,
                style_origin: Origin::file(pfile),
                default_origin: Origin::file(pfile),
                entry_origins: vec![Origin::file(pfile); n],
                wants_history: p.history.is_some(),
            });
        }
        for (key, present) in [
            ("pair_coeff", p.pair_coeff.is_some()),
            ("history", p.history.is_some()),
        ] {
            if present {
                return Err(at(
                    Origin::file(pfile),
                    format!("{key}: needs \"params\" too (they replace the script's pair_style and pair_coeff together)"),
                ));
            }
        }
    }
    let Some(s) = script else {
        return Err(at(
            Origin::file(if pfile.is_empty() { &data.file } else { pfile }),
            "params: missing: the pair style and coefficients come from --in INPUT or from \
             \"params\" in --params",
        ));
    };
    let Some(ps) = &s.pair_style else {
        return Err(at(
            Origin::file(&s.file),
            "no pair_style body/rounded/polygon (give it, or \"params\" in --params)",
        ));
    };
    let table = s.pair_coeff_table(data.header.atom_types)?;
    let style_origin = Origin::at(&s.file, ps.line);
    if !ps.history {
        for c in s.pair_coeffs.iter().filter(|c| c.k_t.is_some()) {
            warnings.push(format!(
                "{}:{}: pair_coeff: k_t without `history` in the pair_style ({style_origin}): \
                 LAMMPS ignores it: dropped",
                s.file, c.line
            ));
        }
    }
    let mut delta_ua = ps.delta_ua;
    if delta_ua < 0.0 {
        // LAMMPS replaces a negative delta_ua by 1 (the reader warned).
        delta_ua = 1.0;
    }
    let (k_n, k_na, hist_k_t, entries, default_origin) =
        coefficients_from_table(&table, ps.history, &s.file);
    let history = ps.history.then_some(HistoryFile { k_t: hist_k_t });
    Ok(Coefficients {
        params: ParamsFile {
            c_n: ps.c_n,
            c_t: ps.c_t,
            mu: ps.mu,
            delta_ua,
            cutoff: ps.cutoff,
            k_n,
            k_na,
        },
        pair_coeff: entries
            .iter()
            .map(|(c, with_k_t)| PairCoeffFile {
                types: [i64::from(c.i), i64::from(c.j)],
                k_n: c.k_n,
                k_na: c.k_na,
                k_t: if *with_k_t { c.k_t } else { None },
            })
            .collect(),
        history,
        style_origin,
        default_origin,
        entry_origins: entries
            .iter()
            .map(|(c, _)| Origin::at(&s.file, c.line))
            .collect(),
        wants_history: ps.history,
    })
}

// ---- writing a scene

#[derive(Serialize)]
struct BodyOut<'a> {
    center: [f64; 2],
    #[serde(skip_serializing_if = "Option::is_none")]
    theta: Option<f64>,
    vertices: &'a [[f64; 2]],
    rounded_radius: f64,
    mass: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    velocity: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    omega: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    izz: Option<f64>,
    #[serde(rename = "type", skip_serializing_if = "Option::is_none")]
    body_type: Option<i64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    fixed: Option<bool>,
}

#[derive(Serialize)]
struct PairCoeffOut {
    types: [i64; 2],
    k_n: f64,
    k_na: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    k_t: Option<f64>,
}

#[derive(Serialize)]
struct HistoryOut {
    #[serde(skip_serializing_if = "Option::is_none")]
    k_t: Option<f64>,
}

/// A scene file as JSON text: the keys in the order of the scene format, absent optional
/// keys left out, one body per line, numbers with round-trip precision.
pub fn scene_json(scene: &SceneFile) -> String {
    let mut out = String::from("{\n");
    let mut field = |key: &str, value: String| {
        out.push_str(&format!("  \"{key}\": {value},\n"));
    };
    if let Some(m) = &scene.model {
        field("model", j(m));
    }
    field("params", j(&scene.params));
    if let Some(pc) = &scene.pair_coeff {
        let items: Vec<String> = pc
            .iter()
            .map(|c| {
                j(&PairCoeffOut {
                    types: c.types,
                    k_n: c.k_n,
                    k_na: c.k_na,
                    k_t: c.k_t,
                })
            })
            .collect();
        field("pair_coeff", format!("[{}]", items.join(", ")));
    }
    if let Some(g) = &scene.gravity {
        field("gravity", j(g));
    }
    if let Some(h) = &scene.history {
        field("history", j(&HistoryOut { k_t: h.k_t }));
    }
    if let Some(s) = &scene.steps {
        field("steps", j(s));
    }
    if let Some(d) = &scene.dt {
        field("dt", j(d));
    }
    if let Some(e) = &scene.snapshot_every {
        field("snapshot_every", j(e));
    }
    let bodies: Vec<String> = scene
        .bodies
        .iter()
        .map(|b| {
            format!(
                "    {}",
                j(&BodyOut {
                    center: b.center,
                    theta: b.theta,
                    vertices: &b.vertices,
                    rounded_radius: b.rounded_radius,
                    mass: b.mass,
                    velocity: b.velocity,
                    omega: b.omega,
                    izz: b.izz,
                    body_type: b.body_type,
                    fixed: b.fixed,
                })
            )
        })
        .collect();
    if bodies.is_empty() {
        out.push_str("  \"bodies\": []\n}");
    } else {
        out.push_str(&format!("  \"bodies\": [\n{}\n  ]\n}}", bodies.join(",\n")));
    }
    out
}

/// Compact JSON of a plain value.
fn j<T: Serialize + ?Sized>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|_| "null".into())
}
