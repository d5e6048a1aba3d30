//! What one force evaluation produces: per-body sums, energy, contacts, and the work tallies
//! of the non-conservative forces.

use nalgebra::Vector2;

use super::parallel::BodySums;
use crate::kernel::body::Twist;
use crate::kernel::contact::ContactRecord;

/// Output of one force evaluation, bodies in input order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Forces {
    /// Force on each body.
    pub force: Vec<Vector2<f64>>,
    /// Torque on each body (about its centre, +z).
    pub torque: Vec<f64>,
    /// Total pair energy (LAMMPS `compute pe` of the pair style).
    pub energy: f64,
    /// Every interaction, when contact recording is on.
    pub contacts: Vec<ContactRecord>,
    /// Non-conservative force of the j_a excess on each body (corrected law only).
    pub ja_force: Vec<Vector2<f64>>,
    /// Torque of the j_a excess on each body.
    pub ja_torque: Vec<f64>,
    /// Damping and friction force on each body (corrected law only).
    pub diss_force: Vec<Vector2<f64>>,
    /// Damping and friction torque on each body.
    pub diss_torque: Vec<f64>,
}

impl Forces {
    /// The per-body sums as one bundle of slices.
    pub(super) fn sums(&mut self) -> BodySums<'_> {
        BodySums {
            force: &mut self.force,
            torque: &mut self.torque,
            ja_force: &mut self.ja_force,
            ja_torque: &mut self.ja_torque,
            diss_force: &mut self.diss_force,
            diss_torque: &mut self.diss_torque,
        }
    }

    /// What of the totals is not finite although the forces may be: `pair energy`, or
    /// `contact force` (a record holding a non-finite number, e.g. an overflowing j_a·f_c);
    /// `None` if both are finite. The kernel and the Rapier stage refuse such an evaluation.
    pub fn non_finite_total(&self) -> Option<&'static str> {
        if !self.energy.is_finite() {
            Some("pair energy")
        } else if !self.contacts.iter().all(|c| c.is_finite()) {
            Some("contact force")
        } else {
            None
        }
    }

    /// Heap bytes held (the per-body arrays and the contact list).
    pub(super) fn heap_bytes(&self) -> usize {
        use crate::kernel::par::heap_bytes as h;
        h(&self.force)
            + h(&self.torque)
            + h(&self.contacts)
            + h(&self.ja_force)
            + h(&self.ja_torque)
            + h(&self.diss_force)
            + h(&self.diss_torque)
    }
}

/// Work of the non-conservative forces of the corrected law, integrated as LAMMPS does:
/// w += ½·dt·(F(n) + F(n+1))·v(n+½) (torques with ω), so that KE + PE − w_ja − w_diss is
/// conserved. Feed it every force evaluation after the first with the half-step velocities
/// the evaluation used.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WorkTally {
    /// Work of the j_a excess of the cohesive force.
    pub w_ja: f64,
    /// Work of damping and friction.
    pub w_diss: f64,
    pub(super) prev: Vec<[f64; 6]>,
}

impl WorkTally {
    /// Heap bytes held.
    pub fn memory_bytes(&self) -> usize {
        crate::kernel::par::heap_bytes(&self.prev)
    }

    /// Whether the tallies and their previous-step terms are all finite.
    pub fn is_finite(&self) -> bool {
        self.w_ja.is_finite()
            && self.w_diss.is_finite()
            && self.prev.iter().flatten().all(|x| x.is_finite())
    }

    /// The first tally that is not finite (`work of the j_a excess`, `work of damping and
    /// friction`), or `None`: a non-finite tally stays so, so one check after many steps
    /// finds it.
    pub fn non_finite(&self) -> Option<&'static str> {
        if !self.w_ja.is_finite() {
            Some("work of the j_a excess")
        } else if !self.w_diss.is_finite() {
            Some("work of damping and friction")
        } else {
            None
        }
    }

    /// Number of bodies with previous-step terms.
    pub fn terms(&self) -> usize {
        self.prev.len()
    }

    /// Forgets body `k` (removed from the force field: the bodies after it move down).
    pub fn remove_body(&mut self, k: usize) {
        if k < self.prev.len() {
            self.prev.remove(k);
        }
    }

    /// Remembers the non-conservative loads of an evaluation without adding work (the start).
    pub fn start(&mut self, forces: &Forces) {
        self.prev.clear();
        self.prev
            .extend((0..forces.force.len()).map(|k| nc_loads(forces, k)));
    }

    /// Adds the work over one step of `dt` ending at the evaluation `forces`, made with the
    /// half-step velocities `twists`; bodies for which `mobile(k)` is false do no work.
    pub fn advance(
        &mut self,
        forces: &Forces,
        twists: &[Twist],
        dt: f64,
        mobile: impl Fn(usize) -> bool,
    ) {
        let n = forces.force.len();
        if forces.ja_force.is_empty() && forces.diss_force.is_empty() {
            // A law without non-conservative tallies (the 2025 law): no work, nothing to keep.
            self.prev.clear();
            return;
        }
        self.prev.resize(n, [0.0; 6]);
        for (k, t) in twists.iter().enumerate().take(n) {
            let now = nc_loads(forces, k);
            if mobile(k) {
                let b = self.prev[k];
                let rate = |o: usize| {
                    (b[o] + now[o]) * t.velocity.x
                        + (b[o + 1] + now[o + 1]) * t.velocity.y
                        + (b[o + 2] + now[o + 2]) * t.omega
                };
                self.w_ja += 0.5 * dt * rate(0);
                self.w_diss += 0.5 * dt * rate(3);
            }
            self.prev[k] = now;
        }
    }
}

pub(super) fn nc_loads(f: &Forces, k: usize) -> [f64; 6] {
    match (f.ja_force.get(k), f.diss_force.get(k)) {
        (Some(ja), Some(d)) => [ja.x, ja.y, f.ja_torque[k], d.x, d.y, f.diss_torque[k]],
        _ => [0.0; 6],
    }
}
