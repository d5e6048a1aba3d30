//! The force field's memory of its past: the memory order of the per-body data and the
//! Verlet list's anchors. Neither changes a force by itself, but both decide how later
//! evaluations go (the order in which pairs are summed, when the list is rebuilt and, in a
//! periodic box, which body of a pair through the boundary plays i), so a run restored from
//! a checkpoint must restore them to go on bit for bit.

use nalgebra::Vector2;

use super::ForceField;
use crate::kernel::error::KernelError;

/// What a force field remembers of its past evaluations (see the module doc).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FieldMemory {
    /// Body of each memory slot (empty: slot = body index).
    pub body_of: Vec<u32>,
    /// Centres at the last Verlet build, by memory slot (empty: no list yet).
    pub anchors: Vec<[f64; 2]>,
}

impl ForceField {
    /// The memory order and the Verlet anchors, for a checkpoint.
    pub fn memory(&self) -> FieldMemory {
        FieldMemory {
            body_of: self.body_of.clone(),
            anchors: self
                .neighbors
                .anchors()
                .iter()
                .map(|a| [a.x, a.y])
                .collect(),
        }
    }

    /// Lays the per-body data out in `memory`'s order and rebuilds the Verlet list at its
    /// anchors (the list the field had when `memory` was taken: the list is a function of the
    /// anchors). Refused, with nothing changed, unless `body_of` is empty or a permutation of
    /// the bodies and the anchors are empty or one finite point per body.
    pub fn restore_memory(&mut self, memory: &FieldMemory) -> Result<(), KernelError> {
        let n = self.len();
        let bad = |detail: String| Err(KernelError::Checkpoint(detail));
        if !memory.body_of.is_empty() {
            if memory.body_of.len() != n {
                return bad(format!(
                    "memory order of {} slots for {n} bodies",
                    memory.body_of.len()
                ));
            }
            let mut seen = vec![false; n];
            for &b in &memory.body_of {
                match seen.get_mut(b as usize) {
                    Some(s) if !*s => *s = true,
                    _ => return bad(format!("memory order is not a permutation (body {b})")),
                }
            }
        }
        if !memory.anchors.is_empty() {
            if memory.anchors.len() != n {
                return bad(format!(
                    "{} Verlet anchors for {n} bodies",
                    memory.anchors.len()
                ));
            }
            if let Some(k) = memory
                .anchors
                .iter()
                .position(|a| !(a[0].is_finite() && a[1].is_finite()))
            {
                return bad(format!("Verlet anchor {k} is not finite"));
            }
        }
        // The slot that holds body b now, then the order that moves it to its saved slot.
        let slot_now = |b: u32| self.slot_of.get(b as usize).copied().unwrap_or(b);
        let order: Vec<u32> = if memory.body_of.is_empty() {
            (0..n as u32).map(slot_now).collect()
        } else {
            memory.body_of.iter().map(|&b| slot_now(b)).collect()
        };
        self.permute_slots(&order);
        self.neighbors.invalidate();
        if !memory.anchors.is_empty() {
            let anchors: Vec<Vector2<f64>> = memory
                .anchors
                .iter()
                .map(|a| Vector2::new(a[0], a[1]))
                .collect();
            self.neighbors
                .build(&anchors, &self.reach[..n], self.style.cutoff);
        }
        Ok(())
    }
}
