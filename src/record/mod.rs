//! Recording runs: plain state structs that kernel and Rapier runs both fill, and (with the
//! `rerun` feature) a Rerun `.rrd` recorder fed by them.

use crate::kernel::{BodyState, ContactRecord, RoundedPolygon};

/// What does not change during a run: shapes, types, which bodies are walls, the parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneInfo {
    /// Shape of each body (body frame), input order.
    pub shapes: Vec<RoundedPolygon>,
    /// Type of each body.
    pub body_types: Vec<u32>,
    /// Fixed (wall) flag of each body.
    pub fixed: Vec<bool>,
    /// Time step.
    pub dt: f64,
    /// Human-readable description of the parameters (logged once as a text document).
    pub description: String,
}

/// One snapshot of a run.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// Step number.
    pub step: u64,
    /// Simulated time.
    pub time: f64,
    /// Body states, input order (theta is the absolute body-frame angle).
    pub bodies: &'a [BodyState],
    /// Interactions of the last force evaluation (may be empty).
    pub contacts: &'a [ContactRecord],
    /// Translational kinetic energy.
    pub kinetic_translational: f64,
    /// Rotational kinetic energy.
    pub kinetic_rotational: f64,
    /// Pair potential energy.
    pub pair_energy: f64,
}

impl Frame<'_> {
    /// Total energy KE + PE.
    pub fn total_energy(&self) -> f64 {
        self.kinetic_translational + self.kinetic_rotational + self.pair_energy
    }

    /// Number of interactions whose force was applied.
    pub fn num_contacts(&self) -> usize {
        self.contacts.iter().filter(|c| c.applied).count()
    }

    /// Largest overlap (−separation) among the interactions, 0 if none overlaps.
    pub fn max_overlap(&self) -> f64 {
        self.contacts
            .iter()
            .map(|c| -c.separation)
            .fold(0.0, f64::max)
    }
}
