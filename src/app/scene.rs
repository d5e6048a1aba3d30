//! Scene files: the JSON format shared by the CLI, the tests, the LAMMPS oracle and the
//! benchmarks (contract: `scene-format.md`). Unknown keys are errors; every number is checked.

use std::path::Path;

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::kernel::{
    Body, BodyState, CoeffTable, ForceField, FrictionHistory, Model, PairCoeff, PairStyle,
    PeriodicBox, RotationRule, RoundedPolygon, Simulation,
};

/// What is wrong with a scene, and where.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// File name.
        file: String,
        /// Underlying error.
        source: std::io::Error,
    },
    /// Malformed JSON, unknown key, missing key or wrong type.
    #[error("{file}: {path}: {message}")]
    Parse {
        /// File name.
        file: String,
        /// Key path in the document (e.g. `bodies[3].mass`).
        path: String,
        /// What the parser said.
        message: String,
    },
    /// A value out of its valid range.
    #[error("{file}: {path}: {message}")]
    Invalid {
        /// File name.
        file: String,
        /// Key path (e.g. `bodies[2].vertices`).
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// `params` of a scene file: the pair style and the default `pair_coeff * *`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamsFile {
    /// Normal damping.
    pub c_n: f64,
    /// Tangential damping.
    pub c_t: f64,
    /// Friction coefficient.
    pub mu: f64,
    /// Contact-length scale.
    pub delta_ua: f64,
    /// Cohesion range.
    pub cutoff: f64,
    /// Default normal stiffness.
    pub k_n: f64,
    /// Default cohesive stiffness.
    pub k_na: f64,
}

/// One `pair_coeff` entry of a scene file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairCoeffFile {
    /// The type pair (symmetric), 1-based.
    pub types: [i64; 2],
    /// Normal stiffness.
    pub k_n: f64,
    /// Cohesive stiffness.
    pub k_na: f64,
    /// Tangential spring stiffness of friction history (with `history` only; ≥ 0; default
    /// 2/7 of this entry's k_n, as LAMMPS).
    #[serde(default)]
    pub k_t: Option<f64>,
}

/// `history` of a scene file: friction history (`lammps-develop`, `fraige`), LAMMPS's
/// `history` keyword.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct HistoryFile {
    /// Tangential spring stiffness; default 2/7·k_n of each type pair.
    #[serde(default)]
    pub k_t: Option<f64>,
}

/// `box` of a scene file: a box with periodic axes (no key: open space).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxFile {
    /// Lower corner.
    pub lo: [f64; 2],
    /// Upper corner.
    pub hi: [f64; 2],
    /// Which axes (x, y) are periodic (a non-periodic axis stays unbounded).
    pub periodic: [bool; 2],
}

/// One body of a scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyFile {
    /// Centre of mass, the body-frame origin.
    pub center: [f64; 2],
    /// Orientation (rad).
    #[serde(default)]
    pub theta: Option<f64>,
    /// Body-frame vertices in perimeter order.
    pub vertices: Vec<[f64; 2]>,
    /// Rounded radius.
    pub rounded_radius: f64,
    /// Mass.
    pub mass: f64,
    /// Velocity.
    #[serde(default)]
    pub velocity: Option<[f64; 2]>,
    /// Angular velocity.
    #[serde(default)]
    pub omega: Option<f64>,
    /// Moment of inertia about the centre (default: uniform shape).
    #[serde(default)]
    pub izz: Option<f64>,
    /// Type, >= 1.
    #[serde(default, rename = "type")]
    pub body_type: Option<i64>,
    /// Immovable body.
    #[serde(default)]
    pub fixed: Option<bool>,
}

/// A scene file as written on disk.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Force-law name.
    #[serde(default)]
    pub model: Option<String>,
    /// Pair style and default coefficients.
    pub params: ParamsFile,
    /// Per type pair coefficients.
    #[serde(default)]
    pub pair_coeff: Option<Vec<PairCoeffFile>>,
    /// Gravity acceleration.
    #[serde(default)]
    pub gravity: Option<[f64; 2]>,
    /// Friction history (`lammps-develop`, `fraige`).
    #[serde(default)]
    pub history: Option<HistoryFile>,
    /// A box with periodic axes (none: open space).
    #[serde(default, rename = "box")]
    pub sim_box: Option<BoxFile>,
    /// The bodies.
    pub bodies: Vec<BodyFile>,
    /// Number of steps (run, record, bench).
    #[serde(default)]
    pub steps: Option<i64>,
    /// Time step.
    #[serde(default)]
    pub dt: Option<f64>,
    /// Snapshot interval in steps.
    #[serde(default)]
    pub snapshot_every: Option<i64>,
}

/// Run settings of a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSpec {
    /// Number of steps.
    pub steps: u64,
    /// Time step.
    pub dt: f64,
    /// Snapshot interval in steps.
    pub snapshot_every: u64,
}

/// A validated scene, ready for the kernel.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Force law.
    pub model: Model,
    /// Pair style.
    pub style: PairStyle,
    /// Per type pair coefficients.
    pub coeffs: CoeffTable,
    /// Gravity acceleration on non-fixed bodies.
    pub gravity: Vector2<f64>,
    /// Static bodies, input order.
    pub bodies: Vec<Body>,
    /// Initial states, input order.
    pub states: Vec<BodyState>,
    /// Friction history (`lammps-develop`, `fraige`).
    pub history: Option<FrictionHistory>,
    /// The periodic box (none, or no periodic axis: open space).
    pub periodic: Option<PeriodicBox>,
    default_coeff: PairCoeff,
    pair_coeff_entries: Vec<(u32, u32, PairCoeff)>,
    steps: Option<i64>,
    dt: Option<f64>,
    snapshot_every: Option<i64>,
}

/// Parses a JSON document (an object) into `T`, refusing duplicate and unknown keys, with
/// errors that name the key path (and line and column) in `file`.
pub fn parse_document<T: serde::de::DeserializeOwned>(
    text: &str,
    file: &str,
) -> Result<T, SceneError> {
    let parse = |path: &str, message: String| SceneError::Parse {
        file: file.to_string(),
        path: path.to_string(),
        message,
    };
    let value: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| parse("document", format!("malformed JSON: {e}")))?;
    if !value.is_object() {
        return Err(parse(
            "document",
            "the document must be a JSON object".into(),
        ));
    }
    // Deserialise from the text itself (not the parsed value), so that duplicate keys are
    // refused too and messages keep their line and column.
    drop(value);
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        parse(
            if path == "." { "document" } else { &path },
            e.into_inner().to_string(),
        )
    })
}

/// Reads a file as text, with the error naming it.
pub fn read_text(path: &Path) -> Result<String, SceneError> {
    std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        file: path.display().to_string(),
        source,
    })
}

struct Ctx<'a> {
    file: &'a str,
}

impl Ctx<'_> {
    fn invalid(&self, path: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::Invalid {
            file: self.file.to_string(),
            path: path.into(),
            message: message.into(),
        }
    }
    fn finite(&self, path: &str, v: f64) -> Result<f64, SceneError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.invalid(path, format!("{v} is not a finite number")))
        }
    }
    fn at_least(&self, path: &str, v: f64, min: f64, strict: bool) -> Result<f64, SceneError> {
        let v = self.finite(path, v)?;
        let ok = if strict { v > min } else { v >= min };
        if ok {
            Ok(v)
        } else {
            let op = if strict { ">" } else { ">=" };
            Err(self.invalid(path, format!("must be {op} {min}, got {v}")))
        }
    }
    fn vec2(&self, path: &str, v: [f64; 2]) -> Result<Vector2<f64>, SceneError> {
        Ok(Vector2::new(
            self.finite(&format!("{path}[0]"), v[0])?,
            self.finite(&format!("{path}[1]"), v[1])?,
        ))
    }
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self, SceneError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_json(&text, &file)
    }

    /// Parses and validates scene JSON; `file` names the source in error messages.
    pub fn from_json(text: &str, file: &str) -> Result<Self, SceneError> {
        let raw: SceneFile = parse_document(text, file)?;
        Self::from_file(&raw, file)
    }

    /// Validates an in-memory scene file.
    pub fn from_file(raw: &SceneFile, file: &str) -> Result<Self, SceneError> {
        let cx = Ctx { file };
        let model = match raw.model.as_deref() {
            None => Model::default(),
            Some(name) => Model::from_name(name).ok_or_else(|| {
                cx.invalid(
                    "model",
                    format!(
                        "unknown model {name:?} (known: \"fraige\", \"lammps-develop\", \"lammps-2025\")"
                    ),
                )
            })?,
        };
        let p = &raw.params;
        let style = PairStyle {
            c_n: cx.at_least("params.c_n", p.c_n, 0.0, false)?,
            c_t: cx.at_least("params.c_t", p.c_t, 0.0, false)?,
            mu: cx.at_least("params.mu", p.mu, 0.0, false)?,
            delta_ua: cx.at_least("params.delta_ua", p.delta_ua, 0.0, true)?,
            cutoff: cx.at_least("params.cutoff", p.cutoff, 0.0, false)?,
        };
        let default = PairCoeff {
            k_n: cx.at_least("params.k_n", p.k_n, 0.0, true)?,
            k_na: cx.at_least("params.k_na", p.k_na, 0.0, false)?,
        };
        let gravity = match raw.gravity {
            Some(g) => cx.vec2("gravity", g)?,
            None => Vector2::zeros(),
        };
        let mut max_type = 1i64;
        let mut bodies = Vec::with_capacity(raw.bodies.len());
        let mut states = Vec::with_capacity(raw.bodies.len());
        for (k, b) in raw.bodies.iter().enumerate() {
            let at = |key: &str| format!("bodies[{k}].{key}");
            let center = cx.vec2(&at("center"), b.center)?;
            let theta = cx.finite(&at("theta"), b.theta.unwrap_or(0.0))?;
            let mut verts = Vec::with_capacity(b.vertices.len());
            for (v, xy) in b.vertices.iter().enumerate() {
                verts.push(cx.vec2(&format!("bodies[{k}].vertices[{v}]"), *xy)?);
            }
            let rr = cx.at_least(&at("rounded_radius"), b.rounded_radius, 0.0, false)?;
            let shape = RoundedPolygon::new(verts, rr)
                .map_err(|e| cx.invalid(at("vertices"), e.to_string()))?;
            let mass = cx.at_least(&at("mass"), b.mass, 0.0, true)?;
            let izz = match b.izz {
                Some(i) => cx.at_least(&at("izz"), i, 0.0, true)?,
                None => {
                    let i = shape.default_izz(mass);
                    if !(i.is_finite() && i > 0.0) {
                        return Err(cx.invalid(
                            at("izz"),
                            format!("the default moment of inertia is {i} (a disk with rounded_radius 0?): give izz > 0"),
                        ));
                    }
                    i
                }
            };
            let body_type = b.body_type.unwrap_or(1);
            if !(1..=u32::MAX as i64).contains(&body_type) {
                return Err(cx.invalid(
                    at("type"),
                    format!("must be an integer from 1 to {}, got {body_type}", u32::MAX),
                ));
            }
            max_type = max_type.max(body_type);
            let fixed = b.fixed.unwrap_or(false);
            let velocity = match b.velocity {
                Some(v) => cx.vec2(&at("velocity"), v)?,
                None => Vector2::zeros(),
            };
            let omega = cx.finite(&at("omega"), b.omega.unwrap_or(0.0))?;
            bodies.push(Body {
                shape,
                mass,
                izz,
                body_type: body_type as u32,
                fixed,
            });
            states.push(BodyState {
                center,
                theta,
                velocity: if fixed { Vector2::zeros() } else { velocity },
                omega: if fixed { 0.0 } else { omega },
            });
        }
        let entries = raw.pair_coeff.as_deref().unwrap_or(&[]);
        for (k, e) in entries.iter().enumerate() {
            for (s, &t) in e.types.iter().enumerate() {
                if !(1..=u32::MAX as i64).contains(&t) {
                    return Err(cx.invalid(
                        format!("pair_coeff[{k}].types[{s}]"),
                        format!("must be an integer from 1 to {}, got {t}", u32::MAX),
                    ));
                }
                max_type = max_type.max(t);
            }
        }
        let mut history = match raw.history {
            None => None,
            Some(h) => {
                if !model.has_work_tallies() {
                    return Err(cx.invalid(
                        "history",
                        "friction history needs \"model\": \"fraige\" or \"lammps-develop\"",
                    ));
                }
                let k_t = match h.k_t {
                    Some(k) => Some(cx.at_least("history.k_t", k, 0.0, false)?),
                    None => None,
                };
                Some(FrictionHistory {
                    k_t,
                    per_type: vec![],
                })
            }
        };
        let mut pair_coeff_entries = Vec::with_capacity(entries.len());
        for (k, e) in entries.iter().enumerate() {
            let c = PairCoeff {
                k_n: cx.at_least(&format!("pair_coeff[{k}].k_n"), e.k_n, 0.0, true)?,
                k_na: cx.at_least(&format!("pair_coeff[{k}].k_na"), e.k_na, 0.0, false)?,
            };
            pair_coeff_entries.push((e.types[0] as u32, e.types[1] as u32, c));
            let path = format!("pair_coeff[{k}].k_t");
            if e.k_t.is_some() && history.is_none() {
                return Err(cx.invalid(path, "k_t needs a top-level \"history\""));
            }
            if let Some(h) = history.as_mut() {
                // As LAMMPS: an entry without k_t gets 2/7 of its own k_n (not history.k_t).
                let k_t = match e.k_t {
                    Some(k_t) => cx.at_least(&path, k_t, 0.0, false)?,
                    None => 2.0 / 7.0 * c.k_n,
                };
                h.per_type
                    .push(((e.types[0] as u32, e.types[1] as u32), k_t));
            }
        }
        let periodic = match raw.sim_box {
            None => None,
            Some(b) => {
                let v = |what: &str, p: [f64; 2]| cx.vec2(&format!("box.{what}"), p);
                let pbox = PeriodicBox::new(v("lo", b.lo)?, v("hi", b.hi)?, b.periodic)
                    .map_err(|e| cx.invalid("box", e.to_string()))?;
                // A box far smaller than the interaction reach would need a square number of
                // images per body: refused above 64 periods per reach.
                let reach = 2.0
                    * bodies
                        .iter()
                        .map(|b| b.shape.bounding_radius())
                        .fold(0.0, f64::max)
                    + style.cutoff;
                let l = pbox.length();
                for (a, axis) in [(0, "x"), (1, "y")] {
                    if pbox.periodic[a]
                        && reach / l[a] > crate::kernel::periodic::MAX_IMAGES_PER_AXIS as f64
                    {
                        return Err(cx.invalid(
                            "box",
                            format!(
                                "the periodic {axis} length {} is below 1/64 of the interaction reach {reach}: too many images",
                                l[a]
                            ),
                        ));
                    }
                }
                pbox.any_periodic().then_some(pbox)
            }
        };
        // Checked above; in O(k log k) for k entries.
        let coeffs = CoeffTable::with_entries(
            max_type as usize,
            default,
            pair_coeff_entries.iter().map(|&(i, j, c)| ((i, j), c)),
        )
        .map_err(|e| cx.invalid("pair_coeff", e.to_string()))?;
        Ok(Scene {
            model,
            style,
            coeffs,
            gravity,
            bodies,
            states,
            history,
            periodic,
            default_coeff: default,
            pair_coeff_entries,
            steps: raw.steps,
            dt: raw.dt,
            snapshot_every: raw.snapshot_every,
        })
    }

    /// The default `pair_coeff * *` (the `k_n`, `k_na` of `params`).
    pub fn default_coeff(&self) -> PairCoeff {
        self.default_coeff
    }

    /// The `pair_coeff` entries as written in the file, in file order: `(I, J, coeffs)`.
    pub fn pair_coeff_entries(&self) -> &[(u32, u32, PairCoeff)] {
        &self.pair_coeff_entries
    }

    /// The file's `steps` key, unvalidated (see [`Scene::run_spec`]).
    pub fn steps(&self) -> Option<i64> {
        self.steps
    }

    /// The file's `dt` key, unvalidated (see [`Scene::run_spec`]).
    pub fn dt(&self) -> Option<f64> {
        self.dt
    }

    /// The run settings, required by `run`, `record` and `bench`.
    pub fn run_spec(&self, file: &str) -> Result<RunSpec, SceneError> {
        let cx = Ctx { file };
        let steps = self
            .steps
            .ok_or_else(|| cx.invalid("steps", "missing: required to run"))?;
        if steps < 0 {
            return Err(cx.invalid("steps", format!("must be >= 0, got {steps}")));
        }
        let dt = self
            .dt
            .ok_or_else(|| cx.invalid("dt", "missing: required to run"))?;
        let dt = cx.at_least("dt", dt, 0.0, true)?;
        if !(steps as f64 * dt).is_finite() {
            return Err(cx.invalid(
                "dt",
                format!("{steps} steps of {dt} overflow the time (steps × dt must be finite)"),
            ));
        }
        let every = self
            .snapshot_every
            .ok_or_else(|| cx.invalid("snapshot_every", "missing: required to run"))?;
        if every < 1 {
            return Err(cx.invalid("snapshot_every", format!("must be >= 1, got {every}")));
        }
        Ok(RunSpec {
            steps: steps as u64,
            dt,
            snapshot_every: every as u64,
        })
    }

    /// A kernel force field for this scene, vertices laid out at the initial angles.
    pub fn force_field(&self, skin: f64) -> ForceField {
        let thetas: Vec<f64> = self.states.iter().map(|s| s.theta).collect();
        let mut field = ForceField::new(
            self.model,
            self.style,
            self.coeffs.clone(),
            &self.bodies,
            &thetas,
            skin,
        );
        field.history = self.history.clone();
        field.set_periodic(self.periodic);
        field
    }

    /// The initial states with the centres wrapped into the periodic box (as LAMMPS's
    /// read_data does), and their image counts; the states as given in open space.
    pub fn wrapped_states(&self) -> (Vec<BodyState>, Vec<[i32; 2]>) {
        let mut images = vec![[0, 0]; self.states.len()];
        let mut states = self.states.clone();
        if let Some(pbox) = &self.periodic {
            for (s, im) in states.iter_mut().zip(&mut images) {
                s.center = pbox.wrap_initial(s.center, im);
            }
        }
        (states, images)
    }

    /// A default Verlet skin for runs: a fifth of the mean bounding radius (never zero).
    pub fn default_skin(&self) -> f64 {
        let n = self.bodies.len().max(1) as f64;
        let mean = self
            .bodies
            .iter()
            .map(|b| b.shape.bounding_radius())
            .sum::<f64>()
            / n;
        (0.2 * mean).max(1e-3 * self.style.cutoff.max(1.0))
    }

    /// A kernel simulation of this scene.
    pub fn simulation(&self, dt: f64, rotation: RotationRule) -> Simulation {
        Simulation::new(
            self.bodies.clone(),
            &self.states,
            self.force_field(self.default_skin()),
            dt,
            self.gravity,
            rotation,
        )
    }
}
