//! Changing the bodies of a live force field in place: a body added or removed keeps every
//! other body's data, the friction springs of the pairs that remain (they are keyed by the
//! bodies' stable ids) and the last forces of the others, so that a caller pouring bodies in
//! or taking them out does not reset the rest.

use super::ForceField;
use crate::kernel::body::Body;
use crate::kernel::error::KernelError;
use crate::kernel::params::{CoeffTable, PairStyle};

impl ForceField {
    /// Appends a body (vertices laid out at `reference_theta`) as body index `len()`, with the
    /// stable id `id` (friction springs are keyed by ids; without ids given before, the
    /// others keep theirs, their indices). The pair list is rebuilt at the next evaluation;
    /// the last forces get a zero entry for the new body.
    pub fn push_body(
        &mut self,
        body: &Body,
        reference_theta: f64,
        id: u64,
    ) -> Result<usize, KernelError> {
        let index = self.len();
        body.validate()
            .map_err(|source| KernelError::Body { index, source })?;
        if !reference_theta.is_finite() {
            return Err(KernelError::NotFinite {
                what: "reference angle",
                index,
            });
        }
        if self.ids.is_empty() && id != index as u64 {
            self.ids.extend(0..index as u64);
        }
        if !self.ids.is_empty() {
            self.ids.push(id);
        }
        if !self.images.is_empty() {
            self.images.push([0, 0]);
        }
        self.push_slot(body, reference_theta);
        if self.is_reordered() {
            self.body_of.push(index as u32);
            self.slot_of.push(index as u32);
        }
        let f = &mut self.forces;
        if f.force.len() == index {
            f.force.push(Default::default());
            f.torque.push(0.0);
            if f.ja_force.len() == index {
                f.ja_force.push(Default::default());
                f.ja_torque.push(0.0);
                f.diss_force.push(Default::default());
                f.diss_torque.push(0.0);
            }
        }
        self.neighbors.invalidate();
        Ok(index)
    }

    /// Removes body `k`: the bodies after it move down by one index (their order, and so the
    /// roles of their pairs, is kept). The last forces lose the body's entry and its contact
    /// records; its springs go at the next evaluation. The pair list is rebuilt then.
    pub fn remove_body(&mut self, k: usize) -> Result<(), KernelError> {
        let n = self.len();
        if k >= n {
            return Err(KernelError::Index { index: k, len: n });
        }
        let s = self.slot_of.get(k).map_or(k, |&s| s as usize);
        // Per-slot data.
        self.rounded.remove(s);
        self.enclosing.remove(s);
        self.bound.remove(s);
        self.reach.remove(s);
        self.body_type.remove(s);
        let (v0, v1) = (
            self.vertex_start[s] as usize,
            self.vertex_start[s + 1] as usize,
        );
        let count = (v1 - v0) as u32;
        self.reference.drain(v0..v1);
        self.world.drain(v0..v1);
        self.edges.drain(v0..v1);
        self.vertex_start.remove(s + 1);
        for v in &mut self.vertex_start[s + 1..] {
            *v -= count;
        }
        if self.centers.len() > s {
            self.centers.remove(s);
        }
        self.slot_twists.clear();
        if self.is_reordered() {
            self.body_of.remove(s);
            for b in &mut self.body_of {
                if *b as usize > k {
                    *b -= 1;
                }
            }
            self.slot_of.clear();
            self.slot_of.resize(n - 1, 0);
            for (slot, &b) in self.body_of.iter().enumerate() {
                self.slot_of[b as usize] = slot as u32;
            }
        }
        // Per-body data.
        if self.ids.len() > k {
            self.ids.remove(k);
        }
        if self.images.len() > k {
            self.images.remove(k);
        }
        let f = &mut self.forces;
        fn drop_at<T>(v: &mut Vec<T>, k: usize) {
            if v.len() > k {
                v.remove(k);
            }
        }
        drop_at(&mut f.force, k);
        drop_at(&mut f.torque, k);
        drop_at(&mut f.ja_force, k);
        drop_at(&mut f.ja_torque, k);
        drop_at(&mut f.diss_force, k);
        drop_at(&mut f.diss_torque, k);
        f.contacts.retain(|c| c.body_a != k && c.body_b != k);
        for c in &mut f.contacts {
            c.body_a -= (c.body_a > k) as usize;
            c.body_b -= (c.body_b > k) as usize;
        }
        self.neighbors.invalidate();
        Ok(())
    }

    /// Replaces the pair-style parameters, checked; the pair list is rebuilt at the next
    /// evaluation (the cutoff is part of every pair's reach). Springs are kept.
    pub fn set_style(&mut self, style: PairStyle) -> Result<(), KernelError> {
        style.validate()?;
        self.style = style;
        self.neighbors.invalidate();
        Ok(())
    }

    /// Replaces the per type pair coefficients, checked. Springs are kept.
    pub fn set_coeffs(&mut self, coeffs: CoeffTable) -> Result<(), KernelError> {
        coeffs.validate()?;
        self.coeffs = coeffs;
        Ok(())
    }

    /// Changes the Verlet skin (finite, >= 0); the pair list is rebuilt at the next
    /// evaluation.
    pub fn set_skin(&mut self, skin: f64) -> Result<(), KernelError> {
        if !(skin.is_finite() && skin >= 0.0) {
            return Err(KernelError::Skin(skin));
        }
        self.neighbors.skin = skin;
        self.neighbors.invalidate();
        Ok(())
    }
}
