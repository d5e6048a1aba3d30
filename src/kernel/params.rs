//! Force-law parameters: the pair style (global) and the per-type-pair coefficients.

use serde::{Deserialize, Serialize};

/// Which force law the kernel evaluates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
pub enum Model {
    /// Exactly what LAMMPS 22 Jul 2025 `pair_style body/rounded/polygon` computes, quirks included.
    #[serde(rename = "lammps-2025")]
    Lammps2025,
    /// Exactly what the rewritten LAMMPS pair style (LAMMPS develop, the `history` keyword)
    /// computes: nearest-point geometry, contacts and cohesive-zone interactions, one friction
    /// force or one tangential spring per pair, work tallies.
    #[serde(rename = "lammps-develop")]
    LammpsDevelop,
    /// The default: the rewritten LAMMPS law with the project's documented corrections
    /// (`develop::Corrections::FRAIGE`).
    #[default]
    #[serde(rename = "fraige")]
    Fraige,
}

impl Model {
    /// The scene-file name of the model.
    pub fn name(self) -> &'static str {
        match self {
            Model::Lammps2025 => "lammps-2025",
            Model::LammpsDevelop => "lammps-develop",
            Model::Fraige => "fraige",
        }
    }

    /// Whether the law tallies the work of its non-conservative forces (`w_ja`, `w_diss`) and
    /// can keep friction history: the rewritten LAMMPS law and its corrected form.
    pub fn has_work_tallies(self) -> bool {
        !matches!(self, Model::Lammps2025)
    }

    /// Every model, in the order of the README's table.
    pub const ALL: [Model; 3] = [Model::Lammps2025, Model::LammpsDevelop, Model::Fraige];

    /// Parses a scene-file model name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "lammps-2025" => Some(Model::Lammps2025),
            "lammps-develop" => Some(Model::LammpsDevelop),
            "fraige" => Some(Model::Fraige),
            _ => None,
        }
    }
}

/// Global parameters of `pair_style body/rounded/polygon c_n c_t mu delta_ua cutoff`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairStyle {
    /// Normal damping coefficient c_n (force per velocity).
    pub c_n: f64,
    /// Tangential damping coefficient c_t.
    pub c_t: f64,
    /// Friction coefficient mu.
    pub mu: f64,
    /// Contact-length scale delta_ua used in the j_a scaling.
    pub delta_ua: f64,
    /// Cohesion range r_c, in surface separation.
    pub cutoff: f64,
}

/// Per type pair stiffnesses, `pair_coeff I J k_n k_na`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairCoeff {
    /// Normal (repulsive) stiffness k_n.
    pub k_n: f64,
    /// Cohesive stiffness k_na.
    pub k_na: f64,
}

/// A parameter out of its valid range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} = {value} is invalid: must be {rule}")]
pub struct ParamError {
    /// Parameter name.
    pub name: &'static str,
    /// The offending value.
    pub value: f64,
    /// The rule it breaks.
    pub rule: &'static str,
}

fn check(name: &'static str, value: f64, ok: bool, rule: &'static str) -> Result<(), ParamError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ParamError { name, value, rule })
    }
}

impl PairStyle {
    /// Checks every parameter's range (c_n, c_t, mu, cutoff >= 0; delta_ua > 0; all finite).
    pub fn validate(&self) -> Result<(), ParamError> {
        check("c_n", self.c_n, self.c_n >= 0.0, "finite and >= 0")?;
        check("c_t", self.c_t, self.c_t >= 0.0, "finite and >= 0")?;
        check("mu", self.mu, self.mu >= 0.0, "finite and >= 0")?;
        check(
            "delta_ua",
            self.delta_ua,
            self.delta_ua > 0.0,
            "finite and > 0",
        )?;
        check("cutoff", self.cutoff, self.cutoff >= 0.0, "finite and >= 0")
    }
}

impl PairCoeff {
    /// Checks k_n > 0 and k_na >= 0, both finite.
    pub fn validate(&self) -> Result<(), ParamError> {
        check("k_n", self.k_n, self.k_n > 0.0, "finite and > 0")?;
        check("k_na", self.k_na, self.k_na >= 0.0, "finite and >= 0")
    }
}

/// Symmetric table of [`PairCoeff`] by body type (types are 1-based as in LAMMPS).
#[derive(Debug, Clone, PartialEq)]
pub struct CoeffTable {
    ntypes: usize,
    table: Vec<PairCoeff>,
}

impl CoeffTable {
    /// A table for types `1..=ntypes`, every pair set to `default`.
    pub fn new(ntypes: usize, default: PairCoeff) -> Self {
        let ntypes = ntypes.max(1);
        Self {
            ntypes,
            table: vec![default; ntypes * ntypes],
        }
    }

    /// Number of types the table holds.
    pub fn num_types(&self) -> usize {
        self.ntypes
    }

    /// Sets the coefficients of the type pair (i, j) and (j, i); returns false for an unknown type.
    pub fn set(&mut self, i: u32, j: u32, c: PairCoeff) -> bool {
        let (i, j) = (i as usize, j as usize);
        if i == 0 || j == 0 || i > self.ntypes || j > self.ntypes {
            return false;
        }
        self.table[(i - 1) * self.ntypes + (j - 1)] = c;
        self.table[(j - 1) * self.ntypes + (i - 1)] = c;
        true
    }

    /// Coefficients of the type pair (i, j); types out of range fall back to type 1.
    #[inline]
    pub fn get(&self, i: u32, j: u32) -> PairCoeff {
        let clamp = |t: u32| (t as usize).clamp(1, self.ntypes) - 1;
        self.table[clamp(i) * self.ntypes + clamp(j)]
    }
}

/// Friction history (`lammps-develop`, `fraige`): one tangential spring per pair of bodies
/// (LAMMPS's `history` keyword).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrictionHistory {
    /// Tangential stiffness (≥ 0) of every type pair without an entry in `per_type`; `None` =
    /// 2/7·k_n of the pair (LAMMPS's default). As in LAMMPS, a type pair given its own
    /// coefficients should get its own `per_type` entry (the scene parser adds 2/7 of its k_n
    /// when the entry names no `k_t`).
    pub k_t: Option<f64>,
    /// Per type pair overrides `((I, J), k_t)`, symmetric.
    pub per_type: Vec<((u32, u32), f64)>,
}

impl FrictionHistory {
    /// The tangential stiffness of a type pair with normal stiffness `k_n`.
    pub fn k_t_for(&self, i: u32, j: u32, k_n: f64) -> f64 {
        self.per_type
            .iter()
            .rev()
            .find(|((a, b), _)| (*a, *b) == (i, j) || (*a, *b) == (j, i))
            .map(|(_, k)| *k)
            .or(self.k_t)
            .unwrap_or(2.0 / 7.0 * k_n)
    }
}
