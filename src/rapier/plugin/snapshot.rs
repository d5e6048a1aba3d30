//! Snapshot and restore of a stage (feature `serde`): `DemStage` implements `Serialize` and
//! `Deserialize`, so that a world saved with Rapier's own serde (`serde-serialize`) and the
//! stage next to it runs on, once restored, exactly as it would have.
//!
//! Saved: the law, style, coefficients, settings, friction history and periodic box; every
//! grain (handles, stable id, kernel body, registration angle, rotation state, image count,
//! half-kick state, the user's force, what registration changed); the friction springs, the
//! work tallies with their previous-step loads, the step count, the time by which the springs
//! advance at the next evaluation, the next grain id, the pairs' event state and the Verlet
//! list's anchors. Not saved: the force field, rebuilt at the first evaluation after a restore
//! with its Verlet list at the saved anchors (the list is a function of them, so it is the
//! same list, rebuilt at the same steps: bitwise the same forces, and in a periodic box the
//! same roles for the pairs through the boundary).

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::events::EventState;
use super::registry::{ColliderLookup, Entry};
use super::stage::DemStage;
use crate::kernel::{
    CoeffTable, FieldMemory, FrictionHistory, HistoryStore, Model, PairCoeff, PairStyle, PeriodicBox, Spring,
    WorkTally,
};
use crate::rapier::DemSettings;

/// The saved form of a stage.
#[derive(Serialize, Deserialize)]
struct Saved {
    /// Format version of this struct.
    version: u32,
    model: Model,
    style: PairStyle,
    coeff_types: usize,
    coeff_default: PairCoeff,
    coeff_entries: Vec<((u32, u32), PairCoeff)>,
    settings: DemSettings,
    history: Option<FrictionHistory>,
    periodic: Option<PeriodicBox>,
    entries: Vec<Entry>,
    springs: Vec<Spring>,
    next_id: u64,
    pending_dt: f64,
    steps: u64,
    work: WorkTally,
    events: EventState,
    /// The force field's Verlet anchors (none before the first evaluation).
    memory: Option<FieldMemory>,
}

const VERSION: u32 = 1;

impl Serialize for DemStage {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        Saved {
            version: VERSION,
            model: self.model,
            style: self.style,
            coeff_types: self.coeffs.num_types(),
            coeff_default: self.coeffs.default_coeff(),
            coeff_entries: self.coeffs.entries().collect(),
            settings: self.settings,
            history: self.history.clone(),
            periodic: self.periodic,
            entries: self.entries.clone(),
            springs: self.springs().springs().to_vec(),
            next_id: self.next_id,
            pending_dt: self.pending_dt,
            steps: self.steps,
            work: self.work.clone(),
            events: self.events.clone(),
            memory: self
                .field
                .as_ref()
                .map(|f| f.memory())
                .or_else(|| self.kept_memory.clone()),
        }
        .serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for DemStage {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let s = Saved::deserialize(deserializer)?;
        if s.version != VERSION {
            return Err(D::Error::custom(format!(
                "DemStage snapshot version {} (this build reads {VERSION})",
                s.version
            )));
        }
        let coeffs = CoeffTable::with_entries(s.coeff_types, s.coeff_default, s.coeff_entries)
            .map_err(|e| D::Error::custom(format!("DemStage snapshot: {e}")))?;
        s.style
            .validate()
            .map_err(|e| D::Error::custom(format!("DemStage snapshot: {e}")))?;
        s.settings
            .validate()
            .map_err(|e| D::Error::custom(format!("DemStage snapshot: {e}")))?;
        if let Some(h) = &s.history {
            h.validate_for(s.model)
                .map_err(|e| D::Error::custom(format!("DemStage snapshot: {e}")))?;
        }
        for (k, e) in s.entries.iter().enumerate() {
            e.body
                .validate()
                .map_err(|err| D::Error::custom(format!("DemStage snapshot: grain {k}: {err}")))?;
            if e.id >= s.next_id {
                return Err(D::Error::custom(format!(
                    "DemStage snapshot: grain {k} has id {} but the next id is {}",
                    e.id, s.next_id
                )));
            }
        }
        let mut ids: Vec<u64> = s.entries.iter().map(|e| e.id).collect();
        ids.sort_unstable();
        if ids.windows(2).any(|w| w[0] == w[1]) {
            return Err(D::Error::custom("DemStage snapshot: two grains share an id"));
        }
        let mut lookup = ColliderLookup::default();
        lookup.rebuild(&s.entries);
        let mut springs = HistoryStore::default();
        springs.set(s.springs);
        let mut stage = DemStage::with_table(s.model, s.style, coeffs, s.settings);
        stage.history = s.history;
        stage.periodic = s.periodic;
        stage.entries = s.entries;
        stage.lookup = lookup;
        stage.kept_springs = springs;
        stage.next_id = s.next_id;
        stage.evaluated = false;
        stage.pending_dt = s.pending_dt;
        stage.steps = s.steps;
        stage.work = s.work;
        stage.events = s.events;
        stage.kept_memory = s.memory;
        Ok(stage)
    }
}
