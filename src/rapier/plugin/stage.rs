//! The DEM force stage: once per step, the kernel's forces on the grains from the current
//! Rapier poses and velocities, written as Rapier user forces.

use nalgebra::Vector2;

use super::rapier::dynamics::{
    CCDSolver, ImpulseJointSet, IntegrationParameters, IslandManager,
    MultibodyJointSet, RigidBodyHandle, RigidBodySet, SoftBodySet,
};
use super::rapier::geometry::{
    BroadPhaseBvh, ColliderHandle, ColliderSet, NarrowPhase,
};
use super::rapier::math::{Real, Rotation, Vector};
use super::rapier::pipeline::{
    EventHandler, PhysicsHooks,
    PhysicsPipeline,
};

use crate::kernel::{
    HistoryStore, PeriodicBox,
    Body, BodyState, CoeffTable, ForceField, FrictionHistory, Model, PairCoeff,
    PairStyle, Pose, Twist, WorkTally,
};
use crate::rapier::{
    half_turn_crossing, richardson_step, rot_of_rotor, CandidateReport, DemEnergies,
    DemError, DemRotation, DemSettings,
};
use super::collider::*;
use super::convert::*;
use super::hooks::DemHooks;
use super::registry::{half_angle_nearest, ColliderLookup, Entry};

/// The DEM force stage: a registry of DEM colliders and, once per step, the kernel's forces on
/// them from the current poses and velocities, written as Rapier user forces.
///
/// Candidate pairs come from the kernel's own Verlet list over the grains' current centres
/// (rebuilt whenever a grain moved more than half the skin since the last build, teleports
/// included), so no pair of the kernel's geometric rule is ever missed; Rapier's narrow-phase
/// pairs can be checked against it with [`DemStage::check_narrow_phase`]. Pair roles follow the
/// registration order (i = the lower index), as in the kernel.
#[derive(Debug, Clone)]
pub struct DemStage {
    pub(super) model: Model,
    pub(super) style: PairStyle,
    pub(super) coeffs: CoeffTable,
    pub(super) settings: DemSettings,
    pub(super) entries: Vec<Entry>,
    pub(super) lookup: ColliderLookup,
    pub(super) field: Option<ForceField>,
    /// Friction springs kept while the force field is rebuilt (keyed by grain ids).
    pub(super) kept_springs: HistoryStore,
    /// Id of the next registered grain.
    pub(super) next_id: u64,
    /// The periodic box, if any.
    pub(super) periodic: Option<PeriodicBox>,
    pub(super) poses: Vec<Pose>,
    pub(super) twists: Vec<Twist>,
    pub(super) history: Option<FrictionHistory>,
    pub(super) evaluated: bool,
    /// Whether the last evaluation describes the current state (no step since).
    pub(super) fresh: bool,
    /// Time since the last evaluation, by which friction-history springs advance at the next.
    pub(super) pending_dt: f64,
    pub(super) steps: u64,
    /// Work of the corrected law's non-conservative forces (w_ja, w_diss).
    pub(super) work: WorkTally,
}

impl DemStage {
    /// A stage with the kernel's default law (`Model::default()`), one set of coefficients for
    /// every type pair, and default settings (Richardson rotation).
    pub fn new(style: PairStyle, coeff: PairCoeff) -> Result<Self, DemError> {
        Self::with_model(Model::default(), style, coeff)
    }

    /// [`Self::new`] with a given law (e.g. `Model::Lammps2025` for LAMMPS parity).
    pub fn with_model(model: Model, style: PairStyle, coeff: PairCoeff) -> Result<Self, DemError> {
        style.validate()?;
        coeff.validate()?;
        Ok(Self::with_table(
            model,
            style,
            CoeffTable::new(1, coeff),
            DemSettings::default(),
        ))
    }

    /// Work done since the first step by the j_a excess of the cohesive force and by damping
    /// and friction (corrected law; zero for `lammps-2025`): KE + PE − w_ja − w_diss is
    /// conserved.
    pub fn work(&self) -> (f64, f64) {
        (self.work.w_ja, self.work.w_diss)
    }

    /// Puts the grains in a periodic box (`None`: open space): DEM pairs across a periodic
    /// boundary come from the kernel's periodic list (with the roles LAMMPS gives them), and
    /// after each step a dynamic grain that left the box is teleported back by a period
    /// (`set_translation`: Rapier updates its broad phase for it, about the cost of a user
    /// moving a body), its image count kept ([`Self::image`]). Ordinary Rapier colliders do
    /// not see the images: a collider within reach of a periodic boundary meets grains only on
    /// its own side ([`Self::periodic_reach_violations`] lists them). The grains already
    /// registered are wrapped into the box at the next step.
    pub fn set_periodic_box(&mut self, pbox: Option<PeriodicBox>) {
        self.periodic = pbox.filter(|b| b.any_periodic());
        self.invalidate_field();
    }

    /// The periodic box, if any.
    pub fn periodic(&self) -> Option<&PeriodicBox> {
        self.periodic.as_ref()
    }

    /// The periods grain `k` has been wrapped by since registration (LAMMPS's image flags);
    /// [0, 0] in open space.
    pub fn image(&self, k: usize) -> [i32; 2] {
        self.entries.get(k).map_or([0, 0], |e| e.image)
    }

    /// Sets the image counts of the grains (registration order; for a world built from a
    /// scene whose centres were wrapped into the box first).
    pub fn set_images(&mut self, images: &[[i32; 2]]) {
        for (e, &im) in self.entries.iter_mut().zip(images) {
            e.image = im;
        }
    }

    /// The ordinary (non-DEM) colliders whose bounding box comes within the grains' reach
    /// (the largest grain's bounding radius + the cutoff) of a periodic boundary: grains across
    /// that boundary do not see them. Empty without a periodic box.
    pub fn periodic_reach_violations(
        &self,
        colliders: &ColliderSet,
    ) -> Vec<ColliderHandle> {
        let Some(pbox) = self.periodic else {
            return Vec::new();
        };
        let reach = self
            .entries
            .iter()
            .map(|e| e.body.shape.bounding_radius())
            .fold(0.0, f64::max)
            + self.style.cutoff;
        colliders
            .iter()
            .filter(|(h, _)| self.lookup.get(*h).is_none())
            .filter(|(_, c)| {
                let aabb = c.compute_aabb();
                let (lo, hi) = (vec64(aabb.mins), vec64(aabb.maxs));
                (0..2).any(|a| {
                    pbox.periodic[a]
                        && (lo[a] < pbox.lo[a] + reach || hi[a] > pbox.hi[a] - reach)
                })
            })
            .map(|(h, _)| h)
            .collect()
    }

    /// Teleports every dynamic grain that left the periodic box back into it by a period.
    fn wrap_grains(&mut self, pbox: &PeriodicBox, bodies: &mut RigidBodySet) {
        for (k, e) in self.entries.iter_mut().enumerate() {
            if !e.dynamic {
                continue;
            }
            let Some(rb) = bodies.get_mut(e.handle.body) else {
                continue;
            };
            let mut x = vec64(rb.translation());
            if pbox.wrap_step(&mut x, &mut e.image) {
                rb.set_translation(vec_real(x), false);
                if let Some(f) = self.field.as_mut() {
                    f.set_image(k, e.image);
                }
            }
        }
    }

    /// Whether the force field exists (it is built at the first evaluation after a change).
    #[cfg_attr(not(feature = "cli"), allow(dead_code))]
    pub(crate) fn has_field(&self) -> bool {
        self.field.is_some()
    }

    /// The thread pool of the force stage, once the field exists and if it runs on several
    /// threads.
    #[cfg_attr(not(feature = "cli"), allow(dead_code))]
    pub(crate) fn pool(&self) -> Option<std::sync::Arc<crate::kernel::par::Pool>> {
        self.field.as_ref().and_then(|f| f.pool())
    }

    /// The force law.
    pub fn model(&self) -> Model {
        self.model
    }

    /// [`Self::with_table`] with the style, the coefficients and the settings checked
    /// ([`PairStyle::validate`], [`CoeffTable::validate`], [`DemSettings::validate`]).
    pub fn try_with_table(
        model: Model,
        style: PairStyle,
        coeffs: CoeffTable,
        settings: DemSettings,
    ) -> Result<Self, DemError> {
        style.validate()?;
        coeffs.validate()?;
        settings.validate()?;
        Ok(Self::with_table(model, style, coeffs, settings))
    }

    /// A stage with a given law, per type pair table and settings, unchecked:
    /// [`Self::try_with_table`] checks them now; otherwise the first evaluation (or step)
    /// returns the error of a parameter out of range.
    pub fn with_table(
        model: Model,
        style: PairStyle,
        coeffs: CoeffTable,
        settings: DemSettings,
    ) -> Self {
        Self {
            model,
            style,
            coeffs,
            settings,
            entries: Vec::new(),
            lookup: ColliderLookup::default(),
            field: None,
            kept_springs: HistoryStore::default(),
            next_id: 0,
            periodic: None,
            poses: Vec::new(),
            twists: Vec::new(),
            history: None,
            evaluated: false,
            fresh: false,
            pending_dt: 0.0,
            steps: 0,
            work: WorkTally::default(),
        }
    }

    /// The settings.
    pub fn settings(&self) -> &DemSettings {
        &self.settings
    }

    /// Changes the settings (takes effect at the next step).
    pub fn set_settings(&mut self, settings: DemSettings) {
        self.settings = settings;
        self.invalidate_field();
    }

    /// Sets the friction history (`lammps-develop`, `fraige`; ignored by the 2025 law), checked
    /// ([`FrictionHistory::validate_for`]: stiffnesses finite and >= 0); a refused one changes
    /// nothing. The springs of the pairs that touch are kept.
    pub fn set_friction_history(
        &mut self,
        history: Option<FrictionHistory>,
    ) -> Result<(), DemError> {
        if let Some(h) = &history {
            h.validate_for(self.model)?;
        }
        self.history = history;
        self.invalidate_field();
        Ok(())
    }

    /// Sets the coefficients of the type pair (i, j), any types >= 1 (the table grows by one
    /// entry, not by the largest type squared); refuses type 0 and values out of range
    /// ([`DemError::Coeff`]), changing nothing.
    pub fn set_pair_coeff(&mut self, i: u32, j: u32, coeff: PairCoeff) -> Result<(), DemError> {
        self.coeffs.reserve_types(i.max(j) as usize);
        self.coeffs.try_set(i, j, coeff)?;
        self.invalidate_field();
        Ok(())
    }

    /// Number of registered grains.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True if no grain is registered.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Steps taken through [`Self::step`] or [`Self::finish_step`].
    pub fn step_count(&self) -> u64 {
        self.steps
    }

    /// Handles of the grain with registration index `k`.
    pub fn handle(&self, k: usize) -> Option<DemHandle> {
        self.entries.get(k).map(|e| e.handle)
    }

    /// Registration index of a DEM collider.
    pub fn index_of_collider(&self, collider: ColliderHandle) -> Option<usize> {
        self.lookup.get(collider)
    }

    /// Registration index of a DEM body.
    pub fn index_of_body(&self, body: RigidBodyHandle) -> Option<usize> {
        self.lookup.get_body(body)
    }

    /// The kernel body (shape, mass, izz, type) of grain `k`.
    pub fn body(&self, k: usize) -> Option<&Body> {
        self.entries.get(k).map(|e| &e.body)
    }

    /// Hooks for `PhysicsPipeline::step` when stepping by hand
    /// ([`Self::prepare_step`], step, [`Self::finish_step`]).
    pub fn hooks(&self) -> DemHooks<'_> {
        DemHooks {
            lookup: &self.lookup,
            inner: &(),
        }
    }

    /// Hooks that chain the user's own hooks for every pair that is not DEM–DEM.
    pub fn hooks_with<'a>(&'a self, inner: &'a dyn PhysicsHooks) -> DemHooks<'a> {
        DemHooks {
            lookup: &self.lookup,
            inner,
        }
    }


    /// Drops the force field (it is rebuilt at the next evaluation), keeping its springs.
    pub(super) fn invalidate_field(&mut self) {
        if let Some(f) = self.field.take() {
            self.kept_springs = f.springs().clone();
        }
    }

    /// The friction springs of the last evaluation, keyed by grain ids ([`Self::grain_id`]).
    pub fn springs(&self) -> &HistoryStore {
        self.field.as_ref().map_or(&self.kept_springs, |f| f.springs())
    }

    /// The stable id of the grain with registration index `k`: the key of its friction
    /// springs, kept while the grain stays registered whatever is registered or removed.
    pub fn grain_id(&self, k: usize) -> Option<u64> {
        self.entries.get(k).map(|e| e.id)
    }

    pub(super) fn ensure_field(&mut self) -> Result<(), DemError> {
        if self.field.is_some() {
            return Ok(());
        }
        self.settings.validate()?;
        let bodies: Vec<Body> = self.entries.iter().map(|e| e.body.clone()).collect();
        let thetas: Vec<f64> = self.entries.iter().map(|e| e.theta0).collect();
        let skin = self.settings.verlet_skin.unwrap_or_else(|| {
            let n = bodies.len().max(1) as f64;
            let mean = bodies
                .iter()
                .map(|b| b.shape.bounding_radius())
                .sum::<f64>()
                / n;
            (0.2 * mean).max(1e-3 * self.style.cutoff.max(1.0))
        });
        let mut field = ForceField::try_new(
            self.model,
            self.style,
            self.coeffs.clone(),
            &bodies,
            &thetas,
            skin,
        )?;
        field.record_contacts = self.settings.record_contacts;
        // The stage reports candidate pairs by grain index: keep the memory order.
        field.reorder = crate::kernel::forces::Reorder::Never;
        field.set_history(self.history.clone())?;
        field.set_threads(self.settings.threads);
        field.set_ids(self.entries.iter().map(|e| e.id).collect());
        field.set_periodic(self.periodic);
        for (k, e) in self.entries.iter().enumerate() {
            if e.image != [0, 0] {
                field.set_image(k, e.image);
            }
        }
        *field.springs_mut() = std::mem::take(&mut self.kept_springs);
        self.field = Some(field);
        self.fresh = false;
        self.poses
            .resize(self.entries.len(), Pose::at(Vector2::zeros()));
        self.twists.resize(self.entries.len(), Twist::default());
        self.poses.truncate(self.entries.len());
        self.twists.truncate(self.entries.len());
        Ok(())
    }

    /// Computes the kernel forces of the current Rapier state (poses and velocities) without
    /// applying them; [`Self::forces`], [`Self::contacts`] and [`Self::state`] then describe
    /// that state.
    ///
    /// Evaluating the same state again (no step, no change in Rapier since) reuses the last
    /// result, so friction-history springs advance exactly once per step.
    pub fn evaluate(&mut self, bodies: &RigidBodySet) -> Result<(), DemError> {
        self.ensure_field()?;
        let mut same = self.fresh;
        for (k, e) in self.entries.iter_mut().enumerate() {
            let rb = bodies
                .get(e.handle.body)
                .ok_or(DemError::MissingBody(raw_body(e.handle.body)))?;
            e.dynamic = rb.is_dynamic();
            e.enabled = rb.is_enabled();
            e.body.fixed = !e.dynamic;
            let z = *rb.rotation();
            if (z.re, z.im) != e.written {
                // Rapier's rotation is authoritative (Rapier's rule, a kinematic body, or
                // a rotation the user set): the rotation since registration is z·conj(z0).
                let (c, s) = (to64(z.re), to64(z.im));
                let r = Vector2::new(c * e.z0.x + s * e.z0.y, s * e.z0.x - c * e.z0.y);
                let r = r * (1.0 / r.norm_squared().sqrt());
                let old = e.rotor;
                e.rotor = half_angle_nearest(r, old);
                e.turns += half_turn_crossing(old, e.rotor);
                e.rot = r;
                e.written = (z.re, z.im);
            }
            let pose = Pose {
                center: vec64(rb.translation()),
                rot: e.rot,
            };
            let twist = if rb.is_fixed() {
                Twist::default()
            } else {
                Twist {
                    velocity: vec64(rb.linvel()),
                    omega: to64(rb.angvel()),
                }
            };
            let finite2 = |v: Vector2<f64>| v.x.is_finite() && v.y.is_finite();
            let bad = if !finite2(pose.center) {
                Some("position")
            } else if !finite2(pose.rot) {
                Some("rotation")
            } else if !finite2(twist.velocity) {
                Some("velocity")
            } else if !twist.omega.is_finite() {
                Some("angular velocity")
            } else {
                None
            };
            if let Some(what) = bad {
                self.fresh = false;
                return Err(DemError::NonFinite {
                    index: k,
                    body: raw_body(e.handle.body),
                    what,
                    step: self.steps,
                });
            }
            same &= self.poses[k] == pose && self.twists[k] == twist;
            self.poses[k] = pose;
            self.twists[k] = twist;
        }
        if same {
            return Ok(());
        }
        if let Some(field) = self.field.as_mut() {
            field.history_dt = self.pending_dt;
            let f = field.compute(&self.poses, &self.twists);
            let bad = f.force.iter().zip(&f.torque).enumerate().find_map(|(k, (v, t))| {
                if !(v.x.is_finite() && v.y.is_finite()) {
                    Some((k, "force"))
                } else if !t.is_finite() {
                    Some((k, "torque"))
                } else {
                    None
                }
            });
            if let Some((index, what)) = bad {
                // Nothing is applied: the next evaluation computes again.
                self.fresh = false;
                self.evaluated = false;
                return Err(DemError::NonFinite {
                    index,
                    body: raw_body(self.entries[index].handle.body),
                    what,
                    step: self.steps,
                });
            }
            // Rapier's velocities are the half-step ones, v(n−½), as the tallies need.
            if self.pending_dt > 0.0 {
                let entries = &self.entries;
                self.work.advance(field.forces(), &self.twists, self.pending_dt, |k| {
                    entries.get(k).is_some_and(|e| e.dynamic)
                });
            } else {
                self.work.start(field.forces());
            }
        }
        self.pending_dt = 0.0;
        self.evaluated = true;
        self.fresh = true;
        Ok(())
    }

    /// The force stage of one step: evaluates the forces of the current state and writes them
    /// as the user force and torque of every dynamic grain (replacing what was there). The
    /// first step of a grain applies half its force (and cancels half of Rapier's gravity), the
    /// half-kick start of velocity Verlet.
    pub fn prepare_step(
        &mut self,
        bodies: &mut RigidBodySet,
        gravity: Vector,
    ) -> Result<(), DemError> {
        check_gravity(gravity)?;
        self.evaluate(bodies)?;
        let Some(field) = self.field.as_ref() else {
            return Ok(());
        };
        let f = field.forces();
        for (k, e) in self.entries.iter_mut().enumerate() {
            if !e.dynamic {
                continue;
            }
            let Some(rb) = bodies.get_mut(e.handle.body) else {
                return Err(DemError::MissingBody(raw_body(e.handle.body)));
            };
            let (mut force, mut torque) = (f.force[k], f.torque[k]);
            if !e.started {
                let g = vec64(gravity) * (e.body.mass * to64(rb.gravity_scale()));
                force = force * 0.5 - g * 0.5;
                torque *= 0.5;
                e.started = true;
            }
            rb.reset_forces(false);
            rb.reset_torques(false);
            rb.add_force(vec_real(force), false);
            rb.add_torque(real(torque), false);
        }
        Ok(())
    }

    /// After `PhysicsPipeline::step`: with [`DemRotation::Richardson`], replaces Rapier's
    /// rotation of every dynamic grain by the LAMMPS Richardson update with the step's angular
    /// velocity; tracks the continuous angles.
    pub fn finish_step(&mut self, bodies: &mut RigidBodySet, dt: Real) -> Result<(), DemError> {
        let dt = check_dt(dt)?;
        let richardson = self.settings.rotation == DemRotation::Richardson;
        let mut quarantined = None;
        for (k, e) in self.entries.iter_mut().enumerate() {
            // Rapier rolls back and disables a body whose state went non-finite in the step
            // (its quarantine): the run blew up.
            if let Some(rb) = bodies.get(e.handle.body) {
                if e.dynamic && e.enabled && !rb.is_enabled() && quarantined.is_none() {
                    quarantined = Some(k);
                }
            }
            if !(e.dynamic && richardson) {
                if !bodies.contains(e.handle.body) {
                    return Err(DemError::MissingBody(raw_body(e.handle.body)));
                }
                continue;
            }
            let Some(rb) = bodies.get_mut(e.handle.body) else {
                return Err(DemError::MissingBody(raw_body(e.handle.body)));
            };
            let omega = to64(rb.angvel());
            let old = e.rotor;
            e.rotor = richardson_step(old, omega * dt * 0.5);
            e.turns += half_turn_crossing(old, e.rotor);
            e.rot = rot_of_rotor(e.rotor);
            let (c0, s0) = (e.z0.x, e.z0.y);
            let (c, s) = (e.rot.x, e.rot.y);
            let z = Rotation::from_cos_sin_unchecked(real(c0 * c - s0 * s), real(s0 * c + c0 * s));
            e.written = (z.re, z.im);
            rb.set_rotation(z, false);
        }
        if let Some(pbox) = self.periodic {
            self.wrap_grains(&pbox, bodies);
        }
        self.steps += 1;
        self.fresh = false;
        self.pending_dt = dt;
        match quarantined {
            None => Ok(()),
            Some(index) => Err(DemError::NonFinite {
                index,
                body: raw_body(self.entries[index].handle.body),
                what: "state (Rapier rolled the grain back and disabled it)",
                step: self.steps,
            }),
        }
    }

    /// One DEM step through Rapier: force stage, `PhysicsPipeline::step` with the DEM hooks
    /// (chaining `hooks`), and the rotation update. Replaces the user's `pipeline.step` call.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        pipeline: &mut PhysicsPipeline,
        gravity: Vector,
        params: &IntegrationParameters,
        islands: &mut IslandManager,
        broad_phase: &mut BroadPhaseBvh,
        narrow_phase: &mut NarrowPhase,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        impulse_joints: &mut ImpulseJointSet,
        multibody_joints: &mut MultibodyJointSet,
        soft_bodies: &mut SoftBodySet,
        ccd_solver: &mut CCDSolver,
        hooks: &dyn PhysicsHooks,
        events: &dyn EventHandler,
    ) -> Result<(), DemError> {
        check_dt(params.dt)?;
        // On a DEM pool, the whole step runs on it, the other workers polling through
        // Rapier's serial step (see `SceneWorld::steps_timed`).
        let pool = self.field.as_ref().and_then(|f| f.pool());
        crate::kernel::par::in_pool_awake(pool.as_deref(), || {
            self.prepare_step(bodies, gravity)?;
            let dem_hooks = DemHooks {
                lookup: &self.lookup,
                inner: hooks,
            };
            pipeline.step(
                gravity,
                params,
                islands,
                broad_phase,
                narrow_phase,
                bodies,
                colliders,
                impulse_joints,
                multibody_joints,
                soft_bodies,
                ccd_solver,
                &dem_hooks,
                events,
            );
            self.finish_step(bodies, params.dt)
        })
    }

    /// Pair forces and torques of the last evaluation (after a step: the forces that step
    /// applied), grains in registration order; `None` before the first evaluation.
    pub fn forces(&self) -> Option<&crate::kernel::Forces> {
        self.field
            .as_ref()
            .filter(|_| self.evaluated)
            .map(|f| f.forces())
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

    /// The interactions of the last evaluation (empty unless `record_contacts` is on).
    pub fn contacts(&self) -> impl Iterator<Item = DemContact> + '_ {
        let records = self.forces().map_or(&[][..], |f| &f.contacts[..]);
        records.iter().filter_map(move |c| {
            let a = self.entries.get(c.body_a)?.handle;
            let b = self.entries.get(c.body_b)?.handle;
            Some(DemContact {
                kind: c.kind,
                collider1: a.collider,
                collider2: b.collider,
                body1: a.body,
                body2: b.body,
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

    /// State of grain `k` as LAMMPS reports it: centre, continuous angle, and velocities
    /// synchronised to the full step, v(n) = u(n) + ½dt·F(n)/m (likewise ω), with F(n) from
    /// the last [`Self::evaluate`] (call it first) plus gravity. Before a grain's first step
    /// the velocities are Rapier's as given.
    pub fn state(
        &self,
        k: usize,
        bodies: &RigidBodySet,
        gravity: Vector,
        dt: Real,
    ) -> Result<BodyState, DemError> {
        let e = self.entries.get(k).ok_or(DemError::UnknownIndex(k))?;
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
                .filter(|_| self.fresh)
                .ok_or(DemError::NotEvaluated)?;
            let half = 0.5 * to64(dt);
            let g = vec64(gravity) * (e.body.mass * to64(rb.gravity_scale()));
            velocity += (f.force[k] + g) * (half / e.body.mass);
            omega += f.torque[k] * (half / e.body.izz);
        }
        Ok(BodyState {
            center: vec64(rb.translation()),
            theta: e.theta0 + e.phi(),
            velocity,
            omega,
        })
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

/// dt as f64, if finite and > 0.
fn check_dt(dt: Real) -> Result<f64, DemError> {
    let dt = to64(dt);
    if dt.is_finite() && dt > 0.0 {
        Ok(dt)
    } else {
        Err(DemError::BadTimeStep(dt))
    }
}

fn check_gravity(gravity: Vector) -> Result<(), DemError> {
    for g in [gravity.x, gravity.y] {
        if !g.is_finite() {
            return Err(DemError::Param(crate::kernel::ParamError {
                name: "gravity",
                value: to64(g),
                rule: "finite",
            }));
        }
    }
    Ok(())
}
