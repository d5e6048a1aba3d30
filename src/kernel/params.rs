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

/// Why a [`CoeffTable`] refused a type pair or a value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CoeffError {
    /// Type 0 (types are 1-based, as in LAMMPS).
    #[error("pair_coeff {i} {j}: types are 1-based, got type 0")]
    ZeroType {
        /// First type.
        i: u32,
        /// Second type.
        j: u32,
    },
    /// A type above the table's declared number of types.
    #[error("pair_coeff {i} {j}: type {} is above the table's {ntypes} types", (*i).max(*j))]
    UnknownType {
        /// First type.
        i: u32,
        /// Second type.
        j: u32,
        /// Declared number of types.
        ntypes: usize,
    },
    /// A coefficient out of its range.
    #[error("pair_coeff {i} {j}: {source}")]
    Value {
        /// First type.
        i: u32,
        /// Second type.
        j: u32,
        /// The range it breaks.
        source: ParamError,
    },
    /// The default (`pair_coeff * *`) out of its range.
    #[error("pair_coeff * *: {0}")]
    Default(ParamError),
}

/// Largest explicit type for which [`CoeffTable::get`] reads a dense table (64² entries,
/// 64 KB); above it, a binary search over the explicit entries.
const DENSE_TYPES: u32 = 64;

/// Symmetric table of [`PairCoeff`] by body type (types are 1-based as in LAMMPS): a
/// default (`pair_coeff * *`) and the type pairs set explicitly.
///
/// Memory is proportional to the explicit entries, whatever the type numbers (any `u32`
/// type works: the table for types up to 4,000,000,000 with one entry is a few bytes), and
/// clones share it (copy on write), so each force field built from a table costs nothing.
/// [`Self::get`] never hashes: a pair with a type above every explicit one is the default
/// after one comparison; below, an index into a dense table when every explicit type is at
/// most 64, else a binary search over the sorted entries.
#[derive(Debug, Clone)]
pub struct CoeffTable {
    /// Declared number of types: [`Self::set`] accepts types `1..=ntypes`.
    ntypes: usize,
    default: PairCoeff,
    /// Largest type in an explicit entry (0 if none).
    max_explicit: u32,
    data: std::sync::Arc<CoeffData>,
}

#[derive(Debug, Clone, Default, PartialEq)]
struct CoeffData {
    /// Explicit entries by key (lower type << 32 | higher type), sorted.
    entries: Vec<(u64, PairCoeff)>,
    /// `max_explicit²` entries when `max_explicit <= DENSE_TYPES`, else empty.
    dense: Vec<PairCoeff>,
}

#[inline]
fn pair_key(i: u32, j: u32) -> (u32, u32, u64) {
    let (a, b) = if i <= j { (i, j) } else { (j, i) };
    (a, b, (u64::from(a) << 32) | u64::from(b))
}

impl PartialEq for CoeffTable {
    fn eq(&self, other: &Self) -> bool {
        self.ntypes == other.ntypes
            && self.default == other.default
            && self.data.entries == other.data.entries
    }
}

impl CoeffTable {
    /// A table for types `1..=ntypes` (at least 1), every pair set to `default`. Allocates
    /// nothing, whatever `ntypes`; `default` is checked by [`Self::validate`] (and by
    /// `ForceField::try_new`), not here: see [`Self::try_new`].
    pub fn new(ntypes: usize, default: PairCoeff) -> Self {
        Self {
            ntypes: ntypes.max(1),
            default,
            max_explicit: 0,
            data: std::sync::Arc::new(CoeffData::default()),
        }
    }

    /// [`Self::new`] with `default` checked (k_n > 0, k_na >= 0, both finite).
    pub fn try_new(ntypes: usize, default: PairCoeff) -> Result<Self, CoeffError> {
        default.validate().map_err(CoeffError::Default)?;
        Ok(Self::new(ntypes, default))
    }

    /// Number of types the table accepts in [`Self::set`] (its declared `ntypes`).
    pub fn num_types(&self) -> usize {
        self.ntypes
    }

    /// Raises the number of declared types to `ntypes` (never lowers it); allocates nothing.
    pub fn reserve_types(&mut self, ntypes: usize) {
        self.ntypes = self.ntypes.max(ntypes);
    }

    /// The default coefficients (`pair_coeff * *`), of every pair without an entry.
    pub fn default_coeff(&self) -> PairCoeff {
        self.default
    }

    /// The explicit entries `((I, J), coeffs)` with I <= J, in increasing order.
    pub fn entries(&self) -> impl Iterator<Item = ((u32, u32), PairCoeff)> + '_ {
        self.data
            .entries
            .iter()
            .map(|&(k, c)| (((k >> 32) as u32, k as u32), c))
    }

    /// Sets the coefficients of the type pair (i, j) and (j, i); returns false (and changes
    /// nothing) for a type 0, a type above [`Self::num_types`] or a value out of range (see
    /// [`Self::try_set`] for why).
    pub fn set(&mut self, i: u32, j: u32, c: PairCoeff) -> bool {
        self.try_set(i, j, c).is_ok()
    }

    /// A table of types `1..=ntypes` with `default` and the given entries, checked, set in
    /// order (a later entry of the same pair replaces an earlier one), in O(k log k) for k
    /// entries (a loop of [`Self::set`] costs O(k²) when the entries come in descending order).
    pub fn with_entries(
        ntypes: usize,
        default: PairCoeff,
        entries: impl IntoIterator<Item = ((u32, u32), PairCoeff)>,
    ) -> Result<Self, CoeffError> {
        let mut t = Self::try_new(ntypes, default)?;
        let mut list = Vec::new();
        for ((i, j), c) in entries {
            t.check_entry(i, j, c)?;
            list.push((pair_key(i, j).2, c));
        }
        // Stable: equal keys keep their order, and the last of them wins.
        list.sort_by_key(|e| e.0);
        let mut kept: Vec<(u64, PairCoeff)> = Vec::with_capacity(list.len());
        for e in list {
            match kept.last_mut() {
                Some(last) if last.0 == e.0 => *last = e,
                _ => kept.push(e),
            }
        }
        t.max_explicit = kept.iter().map(|e| e.0 as u32).max().unwrap_or(0);
        let data = std::sync::Arc::make_mut(&mut t.data);
        data.entries = kept;
        t.rebuild_dense();
        Ok(t)
    }

    fn check_entry(&self, i: u32, j: u32, c: PairCoeff) -> Result<(), CoeffError> {
        if i == 0 || j == 0 {
            return Err(CoeffError::ZeroType { i, j });
        }
        if i.max(j) as usize > self.ntypes {
            return Err(CoeffError::UnknownType {
                i,
                j,
                ntypes: self.ntypes,
            });
        }
        c.validate()
            .map_err(|source| CoeffError::Value { i, j, source })
    }

    /// The dense table over the explicit types, if they are all <= [`DENSE_TYPES`].
    fn rebuild_dense(&mut self) {
        let (max, default) = (self.max_explicit, self.default);
        let data = std::sync::Arc::make_mut(&mut self.data);
        data.dense = Vec::new();
        if max <= DENSE_TYPES {
            let n = max as usize;
            let mut dense = vec![default; n * n];
            for &(key, c) in &data.entries {
                let (a, b) = ((key >> 32) as usize - 1, (key as u32) as usize - 1);
                dense[a * n + b] = c;
                dense[b * n + a] = c;
            }
            data.dense = dense;
        }
    }

    /// [`Self::set`] that says why it refuses.
    pub fn try_set(&mut self, i: u32, j: u32, c: PairCoeff) -> Result<(), CoeffError> {
        self.check_entry(i, j, c)?;
        let (_, b, key) = pair_key(i, j);
        let data = std::sync::Arc::make_mut(&mut self.data);
        match data.entries.binary_search_by_key(&key, |e| e.0) {
            Ok(k) => data.entries[k].1 = c,
            Err(k) => data.entries.insert(k, (key, c)),
        }
        self.max_explicit = self.max_explicit.max(b);
        // At most 64² entries, rebuilt.
        self.rebuild_dense();
        Ok(())
    }

    /// Checks the default and every entry (k_n > 0, k_na >= 0, all finite).
    pub fn validate(&self) -> Result<(), CoeffError> {
        self.default.validate().map_err(CoeffError::Default)?;
        for ((i, j), c) in self.entries() {
            c.validate()
                .map_err(|source| CoeffError::Value { i, j, source })?;
        }
        Ok(())
    }

    /// Coefficients of the type pair (i, j): its entry, else the default (also for type 0
    /// and types above [`Self::num_types`]).
    #[inline]
    pub fn get(&self, i: u32, j: u32) -> PairCoeff {
        let (a, b, key) = pair_key(i, j);
        if b > self.max_explicit || a == 0 {
            return self.default;
        }
        let data = &*self.data;
        if !data.dense.is_empty() {
            let n = self.max_explicit as usize;
            return data.dense[(a as usize - 1) * n + (b as usize - 1)];
        }
        match data.entries.binary_search_by_key(&key, |e| e.0) {
            Ok(k) => data.entries[k].1,
            Err(_) => self.default,
        }
    }

    /// Heap bytes held (shared by the clones).
    pub fn memory_bytes(&self) -> usize {
        super::par::heap_bytes(&self.data.entries) + super::par::heap_bytes(&self.data.dense)
    }
}

/// Friction history (`lammps-develop`, `fraige`): one tangential spring per pair of bodies
/// (LAMMPS's `history` keyword).
///
/// The stiffnesses must be finite and >= 0 ([`Self::validate`]; 0 is valid: the spring then
/// never pulls).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FrictionHistory {
    /// Tangential stiffness (≥ 0) of every type pair without an entry in `per_type`; `None` =
    /// 2/7·k_n of the pair (LAMMPS's default). As in LAMMPS, a type pair given its own
    /// coefficients should get its own `per_type` entry (the scene parser adds 2/7 of its k_n
    /// when the entry names no `k_t`).
    pub k_t: Option<f64>,
    /// Per type pair overrides `((I, J), k_t)`, symmetric.
    pub per_type: Vec<((u32, u32), f64)>,
}

/// Why friction-history parameters are invalid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HistoryError {
    /// A stiffness that is not finite and >= 0.
    #[error(
        "friction history: {} must be finite and >= 0, got {value}",
        k_t_label(types)
    )]
    BadStiffness {
        /// The type pair of a `per_type` entry; `None` for the global `k_t`.
        types: Option<(u32, u32)>,
        /// The value.
        value: f64,
    },
    /// A `per_type` entry with type 0 (types are 1-based).
    #[error("friction history: per_type[{index}] names type pair {types:?}: types are 1-based")]
    ZeroType {
        /// Index in `per_type`.
        index: usize,
        /// Its type pair.
        types: (u32, u32),
    },
}

fn k_t_label(types: &Option<(u32, u32)>) -> String {
    match types {
        None => "k_t".to_string(),
        Some((i, j)) => format!("k_t of type pair ({i}, {j})"),
    }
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

    /// Checks every stiffness (finite and >= 0) and every type (>= 1).
    pub fn validate(&self) -> Result<(), HistoryError> {
        let ok = |k: f64| k.is_finite() && k >= 0.0;
        if let Some(k) = self.k_t.filter(|&k| !ok(k)) {
            return Err(HistoryError::BadStiffness {
                types: None,
                value: k,
            });
        }
        for (index, &((i, j), k)) in self.per_type.iter().enumerate() {
            if i == 0 || j == 0 {
                return Err(HistoryError::ZeroType {
                    index,
                    types: (i, j),
                });
            }
            if !ok(k) {
                return Err(HistoryError::BadStiffness {
                    types: Some((i, j)),
                    value: k,
                });
            }
        }
        Ok(())
    }

    /// [`Self::validate`], for the law `model` (every law takes any valid history; the
    /// `lammps-2025` law ignores it).
    pub fn validate_for(&self, model: Model) -> Result<(), HistoryError> {
        // Every law takes k_t >= 0 (0: the spring never pulls); the 2025 law ignores history.
        let _ = model;
        self.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coeff_table_matches_a_plain_map() {
        let d = PairCoeff {
            k_n: 100.0,
            k_na: 2.0,
        };
        let mut model = std::collections::BTreeMap::new();
        let mut t = CoeffTable::new(u32::MAX as usize, d);
        let mut s = 7u64;
        let mut rnd = |n: u32| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            1 + ((s >> 33) % u64::from(n)) as u32
        };
        // Types below, at and above the dense limit, then far beyond it.
        for (round, top) in [(0, 10), (1, 64), (2, 65), (3, 300), (4, u32::MAX - 1)] {
            for _ in 0..40 {
                let (i, j) = (rnd(top), rnd(top));
                let c = PairCoeff {
                    k_n: f64::from(round * 1000 + i),
                    k_na: f64::from(j),
                };
                assert!(t.set(i, j, c));
                model.insert((i.min(j), i.max(j)), c);
            }
            for _ in 0..2000 {
                let (i, j) = (rnd(top.saturating_add(5)), rnd(top.saturating_add(5)));
                let want = model.get(&(i.min(j), i.max(j))).copied().unwrap_or(d);
                assert_eq!(t.get(i, j), want, "({i}, {j})");
            }
            for (&(i, j), &c) in &model {
                assert_eq!((t.get(i, j), t.get(j, i)), (c, c));
            }
        }
        assert_eq!(t.entries().count(), model.len());
        assert!(t.memory_bytes() < 64 * 1024 + 32 * model.len());
        assert_eq!(t.get(0, 5), d);
        // refusals change nothing
        let before = t.clone();
        assert!(!t.set(0, 1, d));
        assert!(!t.set(
            1,
            1,
            PairCoeff {
                k_n: 0.0,
                k_na: 0.0
            }
        ));
        assert!(!t.set(
            1,
            1,
            PairCoeff {
                k_n: 1.0,
                k_na: f64::NAN
            }
        ));
        let mut small = CoeffTable::new(3, d);
        assert_eq!(
            small.try_set(4, 1, d),
            Err(CoeffError::UnknownType {
                i: 4,
                j: 1,
                ntypes: 3
            })
        );
        assert_eq!(t, before);
    }
}
