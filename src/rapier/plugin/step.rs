//! One step through Rapier: the force evaluation of the current state, the DEM force added
//! to the user's own forces, Rapier's step, and the rotation update.

use nalgebra::Vector2;

use super::rapier::dynamics::{
    CCDSolver, ImpulseJointSet, IntegrationParameters, IslandManager, MultibodyJointSet,
    RigidBodySet, SoftBodySet,
};
use super::rapier::geometry::{BroadPhaseBvh, ColliderSet, NarrowPhase};
use super::rapier::math::{Real, Rotation, Vector};
use super::rapier::pipeline::{EventHandler, PhysicsHooks, PhysicsPipeline};

use super::convert::{raw_body, real, to64, vec64, vec_real};
use super::hooks::DemHooks;
use super::registry::half_angle_nearest;
use super::stage::DemStage;
use crate::kernel::{PeriodicBox, Pose, Twist};
use crate::rapier::{half_turn_crossing, richardson_step, rot_of_rotor, DemError, DemRotation};

impl DemStage {
    /// Computes the kernel forces of the current Rapier state (poses and velocities) without
    /// applying them; [`Self::forces`], [`Self::contacts`] and [`Self::state`] then describe
    /// that state.
    ///
    /// Evaluating the same state again (no step, no change in Rapier since) reuses the last
    /// result, so friction-history springs advance exactly once per step.
    pub fn evaluate(&mut self, bodies: &RigidBodySet) -> Result<(), DemError> {
        self.check_periodic()?;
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
            if let Err(err) = check_grain_state(
                k,
                e.handle.body,
                self.steps,
                pose.center,
                pose.rot.x.is_finite() && pose.rot.y.is_finite(),
                Some((twist.velocity, twist.omega)),
            ) {
                self.fresh = false;
                return Err(err);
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
            let bad_grain = f
                .force
                .iter()
                .zip(&f.torque)
                .enumerate()
                .find_map(|(k, (v, t))| {
                    if !(v.x.is_finite() && v.y.is_finite()) {
                        Some((k, "force"))
                    } else if !t.is_finite() {
                        Some((k, "torque"))
                    } else {
                        None
                    }
                });
            let overflow = |what| DemError::NonFiniteEnergy {
                what,
                step: self.steps,
            };
            let refusal = if let Some((index, what)) = bad_grain {
                Some(DemError::NonFinite {
                    index,
                    body: raw_body(self.entries[index].handle.body),
                    what,
                    step: self.steps,
                })
            } else if let Some(what) = f.non_finite_total() {
                // Finite forces can come with an overflowing pair energy, or an overflowing
                // scalar law in a contact record (j_a·f_c with δ_ua near zero).
                Some(overflow(what))
            } else if self.pending_dt > 0.0 {
                // Rapier's velocities are the half-step ones, v(n−½), as the tallies need.
                let entries = &self.entries;
                let before = (self.work.w_ja, self.work.w_diss);
                self.work.advance(f, &self.twists, self.pending_dt, |k| {
                    entries.get(k).is_some_and(|e| e.dynamic)
                });
                self.work.non_finite().map(|what| {
                    (self.work.w_ja, self.work.w_diss) = before;
                    overflow(what)
                })
            } else {
                self.work.start(f);
                None
            };
            if let Some(err) = refusal {
                // Nothing is applied: the next evaluation computes again.
                self.fresh = false;
                self.evaluated = false;
                return Err(err);
            }
            if self.settings.record_contacts {
                let f = field.forces();
                self.events.evaluated(&f.contacts, &self.entries);
            }
        }
        self.pending_dt = 0.0;
        self.evaluated = true;
        self.fresh = true;
        Ok(())
    }

    /// The force stage of one step: evaluates the forces of the current state and adds them
    /// to the user's own force and torque of every dynamic grain (Rapier keeps a user force
    /// until it is reset; [`Self::finish_step`] gives the user's back). The first step of a
    /// grain applies half of its DEM force, of the user's force and of Rapier's gravity: the
    /// half-kick start of velocity Verlet, every force treated alike.
    pub fn prepare_step(&mut self, bodies: &mut RigidBodySet, gravity: Vector) -> Result<(), DemError> {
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
            if !e.in_step {
                let u = rb.user_force();
                e.user_force = (u.x, u.y);
                e.user_torque = rb.user_torque();
            }
            let user = Vector2::new(to64(e.user_force.0), to64(e.user_force.1));
            let user_torque = to64(e.user_torque);
            let (mut force, mut torque) = (f.force[k] + user, f.torque[k] + user_torque);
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
            e.in_step = true;
        }
        Ok(())
    }

    /// After `PhysicsPipeline::step`: gives every grain its user's force back, and with
    /// [`DemRotation::Richardson`] replaces Rapier's rotation of every dynamic grain by the
    /// LAMMPS Richardson update with the step's angular velocity; tracks the continuous
    /// angles; wraps the grains into the periodic box.
    pub fn finish_step(&mut self, bodies: &mut RigidBodySet, dt: Real) -> Result<(), DemError> {
        let dt = check_dt(dt)?;
        let richardson = self.settings.rotation == DemRotation::Richardson;
        let mut quarantined = None;
        for (k, e) in self.entries.iter_mut().enumerate() {
            let Some(rb) = bodies.get_mut(e.handle.body) else {
                return Err(DemError::MissingBody(raw_body(e.handle.body)));
            };
            // Rapier rolls back and disables a body whose state went non-finite in the step
            // (its quarantine): the run blew up.
            if e.dynamic && e.enabled && !rb.is_enabled() && quarantined.is_none() {
                quarantined = Some(k);
            }
            if e.in_step {
                rb.reset_forces(false);
                rb.reset_torques(false);
                rb.add_force(Vector::new(e.user_force.0, e.user_force.1), false);
                rb.add_torque(e.user_torque, false);
                e.in_step = false;
            }
            if !(e.dynamic && richardson) {
                continue;
            }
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
        if let Some(index) = quarantined {
            return Err(DemError::NonFinite {
                index,
                body: raw_body(self.entries[index].handle.body),
                what: "state (Rapier rolled the grain back and disabled it)",
                step: self.steps,
            });
        }
        // A state that went non-finite in the step without Rapier's quarantine (an overflow of
        // the rotation update, of a velocity the user set) is the same error: the lowest grain.
        for (k, e) in self.entries.iter().enumerate() {
            let Some(rb) = bodies.get(e.handle.body) else {
                continue;
            };
            let z = rb.rotation();
            // A fixed grain's velocities are not used (zero to the law).
            let velocity = (!rb.is_fixed()).then(|| (vec64(rb.linvel()), to64(rb.angvel())));
            check_grain_state(
                k,
                e.handle.body,
                self.steps,
                vec64(rb.translation()),
                z.re.is_finite() && z.im.is_finite(),
                velocity,
            )?;
        }
        Ok(())
    }

    /// One DEM step through Rapier: force stage, `PhysicsPipeline::step` with the DEM hooks
    /// (chaining `hooks`), the rotation update, and the DEM pairs' events: started and stopped
    /// pairs go to `events` as Rapier collision events (with no Rapier contact pair: DEM pairs
    /// have none), and every event of the step, force events included, stays in
    /// [`Self::events`]. Replaces the user's `pipeline.step` call.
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
            self.events.collect(colliders);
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
            let done = self.finish_step(bodies, params.dt);
            self.events.deliver(bodies, colliders, events);
            done
        })
    }

    /// For a step made by hand ([`Self::prepare_step`], `PhysicsPipeline::step`,
    /// [`Self::finish_step`]): finds the DEM pairs' events of the last evaluation
    /// ([`Self::events`]) and gives the started and stopped pairs to `handler` as Rapier
    /// collision events, as [`Self::step`] does.
    pub fn emit_events(
        &mut self,
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
        handler: &dyn EventHandler,
    ) {
        self.events.collect(colliders);
        self.events.deliver(bodies, colliders, handler);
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
}

/// dt as f64, if finite and > 0.
pub(super) fn check_dt(dt: Real) -> Result<f64, DemError> {
    let dt = to64(dt);
    if dt.is_finite() && dt > 0.0 {
        Ok(dt)
    } else {
        Err(DemError::BadTimeStep(dt))
    }
}

/// Gravity must be finite.
pub(super) fn check_gravity(gravity: Vector) -> Result<(), DemError> {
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

/// `DemError::NonFinite` for grain `index` (rigid body `body`, at stage step `step`) naming
/// the first part of its state that is not finite: `position`, `rotation`, `velocity` or
/// `angular velocity` (`velocity` and ω as `None` for a grain whose velocities are not used).
pub(super) fn check_grain_state(
    index: usize,
    body: super::rapier::dynamics::RigidBodyHandle,
    step: u64,
    center: Vector2<f64>,
    rotation_finite: bool,
    velocity: Option<(Vector2<f64>, f64)>,
) -> Result<(), DemError> {
    let finite2 = |v: Vector2<f64>| v.x.is_finite() && v.y.is_finite();
    let what = if !finite2(center) {
        "position"
    } else if !rotation_finite {
        "rotation"
    } else {
        match velocity {
            Some((v, _)) if !finite2(v) => "velocity",
            Some((_, omega)) if !omega.is_finite() => "angular velocity",
            _ => return Ok(()),
        }
    };
    Err(DemError::NonFinite {
        index,
        body: raw_body(body),
        what,
        step,
    })
}
