//! What the stage reports about the last evaluation: forces, contacts, synchronised states,
//! energies, and the cross-check of Rapier's narrow phase.

use nalgebra::Vector2;

use super::rapier::dynamics::RigidBodySet;
use super::rapier::geometry::NarrowPhase;
use super::rapier::math::{Real, Vector};

use super::collider::{DemForce, GrainKey};
use super::contact::{DemContact, DemContactId};
use super::convert::{raw_body, real, to64, vec64, vec_real};
use super::stage::DemStage;
use super::step::{check_dt, check_gravity};
use crate::kernel::BodyState;
use crate::rapier::{CandidateReport, DemEnergies, DemError};

impl DemStage {
    /// Pair forces and torques of the last evaluation (after a step: the forces that step
    /// applied), grains in registration order: the fast path by index; `None` before the
    /// first evaluation. [`Self::force`] takes a handle.
    pub fn forces(&self) -> Option<&crate::kernel::Forces> {
        self.field
            .as_ref()
            .filter(|_| self.evaluated)
            .map(|f| f.forces())
    }

    /// The DEM force and torque on the grain `key` names, from the last evaluation (after a
    /// step: what that step applied; gravity and the user's forces not included).
    /// [`DemError::NotEvaluated`] before the grain's first evaluation.
    pub fn force(&self, key: impl GrainKey) -> Result<DemForce, DemError> {
        let k = self.index_of(key)?;
        let f = self.forces().ok_or(DemError::NotEvaluated)?;
        match (f.force.get(k), f.torque.get(k)) {
            (Some(v), Some(&t)) if k < f.force.len() => Ok(DemForce {
                force: vec_real(*v),
                torque: real(t),
            }),
            _ => Err(DemError::NotEvaluated),
        }
    }

    /// Pair energy of the last evaluation.
    pub fn pair_energy(&self) -> f64 {
        self.forces().map_or(0.0, |f| f.energy)
    }

    /// Candidate pairs of the last evaluation, (i, j) registration indices with i < j.
    pub fn candidate_pairs(&self) -> &[(u32, u32)] {
        self.field.as_ref().map_or(&[], |f| f.neighbors().pairs())
    }

    /// How many times the candidate list was rebuilt.
    pub fn candidate_rebuilds(&self) -> u64 {
        self.field.as_ref().map_or(0, |f| f.neighbors().builds())
    }

    /// The interactions of the last evaluation, with both grains' handles, the normal, the
    /// contact point and the pair's id (empty unless `record_contacts` is on).
    pub fn contacts(&self) -> impl Iterator<Item = DemContact> + '_ {
        let records = self.forces().map_or(&[][..], |f| &f.contacts[..]);
        records.iter().filter_map(move |c| {
            let a = self.entries.get(c.body_a)?;
            let b = self.entries.get(c.body_b)?;
            Some(DemContact {
                id: DemContactId::new(a.id, b.id, c.shift),
                kind: c.kind,
                collider1: a.handle.collider,
                collider2: b.handle.collider,
                body1: a.handle.body,
                body2: b.handle.body,
                normal: vec_real(c.normal),
                point: vec_real(c.point),
                point1: vec_real(c.point_a),
                point2: vec_real(c.point_b),
                separation: real(c.separation),
                normal_force: vec_real(c.force_normal),
                tangential_force: vec_real(c.force_tangential),
                applied: c.applied,
            })
        })
    }

    /// The kernel contact records of the last evaluation (body indices = registration order).
    pub fn contact_records(&self) -> &[crate::kernel::ContactRecord] {
        self.forces().map_or(&[], |f| &f.contacts)
    }

    /// State of the grain `key` names as LAMMPS reports it: centre, continuous angle, and
    /// velocities synchronised to the full step, v(n) = u(n) + ½dt·F(n)/m (likewise ω), with
    /// F(n) the DEM force of the last [`Self::evaluate`] (call it first) plus gravity plus the
    /// user's own force on the body. Before a grain's first step the velocities are Rapier's
    /// as given.
    pub fn state(
        &self,
        key: impl GrainKey,
        bodies: &RigidBodySet,
        gravity: Vector,
        dt: Real,
    ) -> Result<BodyState, DemError> {
        let k = self.index_of(key)?;
        let e = &self.entries[k];
        check_dt(dt)?;
        check_gravity(gravity)?;
        let rb = bodies
            .get(e.handle.body)
            .ok_or(DemError::MissingBody(raw_body(e.handle.body)))?;
        let mut velocity = vec64(rb.linvel());
        let mut omega = to64(rb.angvel());
        if rb.is_fixed() {
            velocity = Vector2::zeros();
            omega = 0.0;
        } else if e.dynamic && e.started {
            let f = self
                .forces()
                .filter(|f| self.fresh && k < f.force.len())
                .ok_or(DemError::NotEvaluated)?;
            let half = 0.5 * to64(dt);
            let g = vec64(gravity) * (e.body.mass * to64(rb.gravity_scale()));
            // Between steps the body's user force is the user's own (see `finish_step`).
            let (user, user_torque) = if e.in_step {
                (
                    Vector2::new(to64(e.user_force.0), to64(e.user_force.1)),
                    to64(e.user_torque),
                )
            } else {
                (vec64(rb.user_force()), to64(rb.user_torque()))
            };
            velocity += (f.force[k] + user + g) * (half / e.body.mass);
            omega += (f.torque[k] + user_torque) * (half / e.body.izz);
        }
        let state = BodyState {
            center: vec64(rb.translation()),
            theta: e.theta0 + e.phi(),
            velocity,
            omega,
        };
        // A state the user made non-finite (a velocity set before the first step, ...) or
        // that overflows in the synchronisation is an error, not NaN in the output.
        super::step::check_grain_state(
            k,
            e.handle.body,
            self.steps,
            state.center,
            state.theta.is_finite(),
            Some((state.velocity, state.omega)),
        )?;
        Ok(state)
    }

    /// Synchronised states of all grains into `out` (cleared first; reuses its capacity), from
    /// the last [`Self::evaluate`].
    pub fn states_into(
        &self,
        bodies: &RigidBodySet,
        gravity: Vector,
        dt: Real,
        out: &mut Vec<BodyState>,
    ) -> Result<(), DemError> {
        out.clear();
        for k in 0..self.entries.len() {
            out.push(self.state(k, bodies, gravity, dt)?);
        }
        Ok(())
    }

    /// Energies of the current state: evaluates the forces, then sums the kinetic energy of
    /// the dynamic grains with synchronised velocities.
    pub fn energies(
        &mut self,
        bodies: &RigidBodySet,
        gravity: Vector,
        dt: Real,
    ) -> Result<DemEnergies, DemError> {
        check_dt(dt)?;
        check_gravity(gravity)?;
        self.evaluate(bodies)?;
        let mut e = DemEnergies {
            pair: self.pair_energy(),
            ..DemEnergies::default()
        };
        for k in 0..self.entries.len() {
            let b = &self.entries[k].body;
            if b.fixed {
                continue;
            }
            let s = self.state(k, bodies, gravity, dt)?;
            e.translational += 0.5 * b.mass * s.velocity.norm_squared();
            e.rotational += 0.5 * b.izz * s.omega * s.omega;
            if !(e.translational.is_finite() && e.rotational.is_finite()) {
                // Finite velocities whose kinetic energy overflows.
                return Err(DemError::NonFinite {
                    index: k,
                    body: raw_body(self.entries[k].handle.body),
                    what: "kinetic energy",
                    step: self.steps,
                });
            }
        }
        Ok(e)
    }

    /// Checks Rapier's narrow-phase pairs against the kernel: every pair with an interaction in
    /// the last evaluation, and at least one dynamic grain, should be a Rapier contact pair
    /// (Rapier never pairs two non-dynamic bodies). Needs `record_contacts`, and
    /// `DemSettings::dem_group: None` (with the DEM collision group Rapier lists no grain pair
    /// at all, by design).
    pub fn check_narrow_phase(&self, narrow_phase: &NarrowPhase) -> CandidateReport {
        let mut rapier_pairs: Vec<(u32, u32)> = narrow_phase
            .contact_pairs()
            .filter_map(|p| {
                let a = self.lookup.get(p.collider1)? as u32;
                let b = self.lookup.get(p.collider2)? as u32;
                Some((a.min(b), a.max(b)))
            })
            .collect();
        rapier_pairs.sort_unstable();
        rapier_pairs.dedup();
        let mut interacting: Vec<(u32, u32)> = self
            .contact_records()
            .iter()
            .filter(|c| c.separation <= self.style.cutoff)
            .filter(|c| {
                let dynamic = |k: usize| self.entries.get(k).is_some_and(|e| e.dynamic);
                dynamic(c.body_a) || dynamic(c.body_b)
            })
            .map(|c| {
                let (a, b) = (c.body_a as u32, c.body_b as u32);
                (a.min(b), a.max(b))
            })
            .collect();
        interacting.sort_unstable();
        interacting.dedup();
        let missing = interacting
            .iter()
            .filter(|p| rapier_pairs.binary_search(p).is_err())
            .count();
        CandidateReport {
            kernel_candidates: self.candidate_pairs().len(),
            interacting: interacting.len(),
            rapier_pairs: rapier_pairs.len(),
            missing_in_rapier: missing,
        }
    }
}
