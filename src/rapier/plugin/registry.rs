//! The registry of DEM grains: which colliders and bodies are grains (O(1) lookups by
//! handle), their per-grain state, and registration, unregistration and removal.
//!
//! Registration is atomic: every check runs before the sets or the stage change, so a refused
//! grain leaves both as they were. It changes, on the collider, its active hooks (+
//! `FILTER_CONTACT_PAIRS`), its mass (density 0: the grain's mass goes to the body) and, with
//! [`DemSettings::dem_group`](crate::rapier::DemSettings), its collision groups; on the body,
//! its additional mass properties, CCD and soft CCD, fast rotation, damping and sleep
//! thresholds. [`DemStage::unregister`] gives every one of them back.

use nalgebra::Vector2;

use super::rapier::dynamics::{
    ImpulseJointSet, IslandManager, MassProperties, MultibodyJointSet, RigidBody,
    RigidBodyAdditionalMassProps, RigidBodyHandle, RigidBodySet, SoftBodySet,
};
use super::rapier::geometry::{
    Collider, ColliderBuilder, ColliderHandle, ColliderSet, Group, InteractionGroups,
    InteractionTestMode,
};
use super::rapier::math::{Real, Vector};
use super::rapier::pipeline::ActiveHooks;

use super::collider::{DemCollider, DemHandle, GrainKey};
use super::convert::{raw_body, raw_collider, real, to64};
use super::shape::{collider_shape, same_shape, shape_tolerance};
use super::stage::DemStage;
use crate::kernel::Body;
use crate::rapier::{unwrap_angle, DemError};

/// A registered grain.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(super) struct Entry {
    pub(super) handle: DemHandle,
    /// Stable id of the grain (kept while it is registered): the key of its friction springs.
    pub(super) id: u64,
    /// Periods the grain was wrapped by in a periodic box.
    pub(super) image: [i32; 2],
    pub(super) body: Body,
    /// Registration angle: the reference layout of the kernel vertices.
    pub(super) theta0: f64,
    /// (cos, sin) of the registration rotation as Rapier held it.
    pub(super) z0: Vector2<f64>,
    /// Half-angle rotor of the rotation since registration (Richardson rule).
    pub(super) rotor: Vector2<f64>,
    /// (cos φ, sin φ): rotation since registration, as the forces see it.
    pub(super) rot: Vector2<f64>,
    /// Whole turns of the rotation since registration, in units of 2π (φ = 2·arg(rotor) +
    /// turns·2π; see [`Entry::phi`]).
    pub(super) turns: i64,
    /// The rotation the stage last wrote to (or read from) Rapier.
    pub(super) written: (Real, Real),
    /// Whether the half-kick start has been applied.
    pub(super) started: bool,
    pub(super) dynamic: bool,
    /// Whether the body was enabled at the last evaluation (Rapier disables a body whose
    /// state went non-finite during a step: its quarantine).
    pub(super) enabled: bool,
    /// The user's own force and torque on the body, read before the stage added the DEM force
    /// and given back after the step (Rapier keeps a user force until it is reset).
    pub(super) user_force: (Real, Real),
    pub(super) user_torque: Real,
    /// Whether the body's user force currently holds the DEM force too (between
    /// [`DemStage::prepare_step`] and [`DemStage::finish_step`]).
    pub(super) in_step: bool,
    /// What registration changed, to give back.
    pub(super) saved: Saved,
}

/// What registration changed on the collider and the body.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(super) struct Saved {
    /// The stage created the collider (`insert_body`, `attach`).
    created: bool,
    hooks: ActiveHooks,
    groups: InteractionGroups,
    /// The collider's density, if its mass came from one; else its mass properties.
    density: Option<Real>,
    collider_mass: MassProperties,
    additional: Option<RigidBodyAdditionalMassProps>,
    ccd: bool,
    soft_ccd: Real,
    fast_rotation: bool,
    linear_damping: Real,
    angular_damping: Real,
    linear_threshold: Real,
    angular_threshold: Real,
}

/// The half-angle rotor h with h² = `r` (a unit complex) nearest `near`: the continuous
/// square root, without trigonometry. (1 + cos φ, sin φ) and (sin φ, 1 − cos φ) are both
/// parallel to the half-angle direction; the one without cancellation is used.
pub(super) fn half_angle_nearest(r: Vector2<f64>, near: Vector2<f64>) -> Vector2<f64> {
    let h = if r.x >= 0.0 {
        Vector2::new(1.0 + r.x, r.y)
    } else {
        Vector2::new(r.y, 1.0 - r.x)
    };
    let h = h * (1.0 / h.norm());
    if h.dot(&near) < 0.0 {
        -h
    } else {
        h
    }
}

impl Entry {
    /// Unwrapped rotation since registration.
    pub(super) fn phi(&self) -> f64 {
        2.0 * self.rotor.y.atan2(self.rotor.x) + self.turns as f64 * std::f64::consts::TAU
    }
}

/// Which colliders (and bodies) are DEM grains, by arena index: O(1) lookups for the hooks
/// and for registration.
#[derive(Debug, Clone, Default)]
pub(super) struct ColliderLookup {
    /// (generation, DEM index) per collider arena index; u32::MAX = not DEM.
    pub(super) slots: Vec<(u32, u32)>,
    /// The same per rigid-body arena index.
    pub(super) bodies: Vec<(u32, u32)>,
}

impl ColliderLookup {
    pub(super) fn get(&self, h: ColliderHandle) -> Option<usize> {
        let (i, g) = raw_collider(h);
        match self.slots.get(i as usize) {
            Some(&(gen, k)) if gen == g && k != u32::MAX => Some(k as usize),
            _ => None,
        }
    }

    pub(super) fn get_body(&self, h: RigidBodyHandle) -> Option<usize> {
        let (i, g) = raw_body(h);
        match self.bodies.get(i as usize) {
            Some(&(gen, k)) if gen == g && k != u32::MAX => Some(k as usize),
            _ => None,
        }
    }

    /// Adds grain `k` (O(1): registration stays linear in the number of grains).
    pub(super) fn insert(&mut self, k: usize, handle: DemHandle) {
        fn put(slots: &mut Vec<(u32, u32)>, (i, g): (u32, u32), k: usize) {
            let i = i as usize;
            if slots.len() <= i {
                slots.resize(i + 1, (0, u32::MAX));
            }
            slots[i] = (g, k as u32);
        }
        put(&mut self.slots, raw_collider(handle.collider), k);
        put(&mut self.bodies, raw_body(handle.body), k);
    }

    pub(super) fn rebuild(&mut self, entries: &[Entry]) {
        self.slots.clear();
        self.bodies.clear();
        for (k, e) in entries.iter().enumerate() {
            self.insert(k, e.handle);
        }
    }
}

/// A grain that passed every check, ready to be committed.
struct Checked {
    body: Body,
    theta0: f64,
    z0: Vector2<f64>,
    written: (Real, Real),
}

impl DemStage {
    /// The collision group of DEM colliders, checked before anything is inserted.
    pub(super) fn dem_group(&self) -> Result<Option<Group>, DemError> {
        match self.settings.dem_group {
            Some(bit) if bit > 31 => Err(DemError::BadGroup(bit)),
            Some(bit) => Ok(Some(Group::from_bits_retain(1u32 << bit))),
            None => Ok(None),
        }
    }

    /// Creates a body from `body` and its DEM collider (the shape through
    /// [`collider_shape`]), and registers them. On any error nothing is inserted.
    pub fn insert_body(
        &mut self,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        body: impl Into<RigidBody>,
        grain: DemCollider,
    ) -> Result<DemHandle, DemError> {
        let body: RigidBody = body.into();
        let checked = self.check_grain(&body, &grain)?;
        let shape = collider_shape(&grain.shape)?;
        let handle = bodies.insert(body);
        let collider =
            colliders.insert_with_parent(ColliderBuilder::new(shape).density(0.0), handle, bodies);
        Ok(self.commit(bodies, colliders, handle, collider, checked, true))
    }

    /// Gives an existing body a DEM collider (the shape through [`collider_shape`]) and
    /// registers it. Refused (nothing changed) if the body is unknown, already a grain, or has
    /// another collider with mass (the body's mass must be the grain's).
    pub fn attach(
        &mut self,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        body: RigidBodyHandle,
        grain: DemCollider,
    ) -> Result<DemHandle, DemError> {
        let rb = bodies
            .get(body)
            .ok_or(DemError::UnknownBody(raw_body(body)))?;
        if self.lookup.get_body(body).is_some() {
            return Err(DemError::AlreadyRegistered(raw_body(body)));
        }
        let checked = self.check_grain(rb, &grain)?;
        check_other_colliders(rb, colliders, None)?;
        let shape = collider_shape(&grain.shape)?;
        let collider =
            colliders.insert_with_parent(ColliderBuilder::new(shape).density(0.0), body, bodies);
        Ok(self.commit(bodies, colliders, body, collider, checked, true))
    }

    /// Registers an existing collider as the DEM grain `grain`; its own Rapier shape is kept
    /// for contacts with ordinary colliders. Refused (nothing changed) unless the collider has
    /// a parent body that is not a grain yet, its shape placed at its offset from the body is
    /// the grain's shape (the body origin is the grain's centre of mass; see
    /// [`DemCollider::from_shape`] to make the grain from the collider's shape), and the
    /// body's other colliders have no mass.
    pub fn register_collider(
        &mut self,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        collider: ColliderHandle,
        grain: DemCollider,
    ) -> Result<DemHandle, DemError> {
        let co = colliders
            .get(collider)
            .ok_or(DemError::UnknownCollider(raw_collider(collider)))?;
        let body = co
            .parent()
            .ok_or(DemError::NoParent(raw_collider(collider)))?;
        if self.lookup.get_body(body).is_some() {
            return Err(DemError::AlreadyRegistered(raw_body(body)));
        }
        let rb = bodies
            .get(body)
            .ok_or(DemError::UnknownBody(raw_body(body)))?;
        let checked = self.check_grain(rb, &grain)?;
        check_collider_shape(co, collider, &grain)?;
        check_other_colliders(rb, colliders, Some(collider))?;
        Ok(self.commit(bodies, colliders, body, collider, checked, false))
    }

    /// Every check of a grain to be registered on `rb`, before anything changes.
    fn check_grain(&self, rb: &RigidBody, grain: &DemCollider) -> Result<Checked, DemError> {
        self.dem_group()?;
        let body = grain.kernel_body()?;
        self.check_finite_body(rb)?;
        if !rb.locked_axes().is_empty() {
            return Err(DemError::LockedAxes);
        }
        let z = *rb.rotation();
        let z0 = Vector2::new(to64(z.re), to64(z.im));
        let from_rapier = z0.y.atan2(z0.x);
        let theta0 = match grain.angle {
            Some(a) => {
                let d = unwrap_angle(a, from_rapier) - a;
                let tol = if (Real::EPSILON as f64) < 1e-10 {
                    1e-9
                } else {
                    1e-5
                };
                if !a.is_finite() || d.abs() > tol {
                    return Err(DemError::AngleMismatch {
                        given: a,
                        rapier: from_rapier,
                    });
                }
                a
            }
            None => from_rapier,
        };
        Ok(Checked {
            body,
            theta0,
            z0,
            written: (z.re, z.im),
        })
    }

    /// A grain to be registered must have a finite state in Rapier's precision (a position
    /// beyond ±3.4e38 is infinite in f32).
    fn check_finite_body(&self, rb: &RigidBody) -> Result<(), DemError> {
        let finite = |v: Vector| v.x.is_finite() && v.y.is_finite();
        let z = rb.rotation();
        let what = if !finite(rb.translation()) {
            "position"
        } else if !(z.re.is_finite() && z.im.is_finite()) {
            "rotation"
        } else if !finite(rb.linvel()) {
            "velocity"
        } else if !rb.angvel().is_finite() {
            "angular velocity"
        } else {
            return Ok(());
        };
        Err(DemError::NonFiniteInput {
            index: self.entries.len(),
            what,
        })
    }

    /// Registers a checked grain (infallible: the handles exist), saving what it changes.
    fn commit(
        &mut self,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        body: RigidBodyHandle,
        collider: ColliderHandle,
        c: Checked,
        created: bool,
    ) -> DemHandle {
        let dem_group = self.dem_group().ok().flatten();
        let co = &mut colliders[collider];
        let density = co.density();
        let collider_mass = co.mass_properties();
        let from_density = co.shape().mass_properties(density) == collider_mass;
        let (hooks, groups) = (co.active_hooks(), co.collision_groups());
        co.set_active_hooks(hooks | ActiveHooks::FILTER_CONTACT_PAIRS);
        co.set_density(0.0);
        if let Some(g) = dem_group {
            co.set_collision_groups(InteractionGroups::new(
                g,
                groups.filter.difference(g),
                InteractionTestMode::And,
            ));
        }
        let rb = &mut bodies[body];
        let act = *rb.activation();
        let saved = Saved {
            created,
            hooks,
            groups,
            density: from_density.then_some(density),
            collider_mass,
            additional: rb.mass_properties().additional_local_mprops.as_deref().copied(),
            ccd: rb.is_ccd_enabled(),
            soft_ccd: rb.soft_ccd_prediction(),
            fast_rotation: rb.is_fast_rotation_allowed(),
            linear_damping: rb.linear_damping(),
            angular_damping: rb.angular_damping(),
            linear_threshold: act.normalized_linear_threshold,
            angular_threshold: act.angular_threshold,
        };
        rb.set_additional_mass_properties(
            MassProperties::new(Vector::ZERO, real(c.body.mass), real(c.body.izz)),
            true,
        );
        rb.recompute_mass_properties_from_colliders(colliders);
        let rb = &mut bodies[body];
        rb.enable_ccd(false);
        rb.set_soft_ccd_prediction(0.0);
        rb.set_allow_fast_rotation(true);
        rb.set_linear_damping(0.0);
        rb.set_angular_damping(0.0);
        let act = rb.activation_mut();
        act.normalized_linear_threshold = -1.0;
        act.angular_threshold = -1.0;
        rb.wake_up(true);
        let dynamic = rb.is_dynamic();
        let handle = DemHandle { body, collider };
        let id = self.next_id;
        self.next_id += 1;
        let entry = Entry {
            handle,
            id,
            image: [0, 0],
            body: Body {
                fixed: !dynamic,
                ..c.body
            },
            theta0: c.theta0,
            z0: c.z0,
            rotor: Vector2::new(1.0, 0.0),
            rot: Vector2::new(1.0, 0.0),
            turns: 0,
            written: c.written,
            started: false,
            dynamic,
            enabled: rb.is_enabled(),
            user_force: (0.0, 0.0),
            user_torque: 0.0,
            in_step: false,
            saved,
        };
        self.push_entry(entry);
        handle
    }

    /// Unregisters the grain `key` names and gives back what registration changed: on the
    /// collider its active hooks, collision groups and mass (its density, or its mass
    /// properties; a collider the stage created gets the grain's mass and moment of inertia,
    /// so the body goes on as an ordinary rigid body of the same mass), on the body its
    /// additional mass properties (none given back as zero ones), CCD, soft CCD, fast
    /// rotation, damping and sleep thresholds. The body and the collider stay in the sets.
    /// The friction springs of the grain's pairs go; every other grain keeps its springs.
    pub fn unregister(
        &mut self,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        key: impl GrainKey,
    ) -> Result<DemHandle, DemError> {
        let k = self.index_of(key)?;
        let e = self.remove_entry(k);
        let s = &e.saved;
        if let Some(co) = colliders.get_mut(e.handle.collider) {
            co.set_active_hooks(s.hooks);
            co.set_collision_groups(s.groups);
            if s.created {
                co.set_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    real(e.body.mass),
                    real(e.body.izz),
                ));
            } else {
                match s.density {
                    Some(d) => co.set_density(d),
                    None => co.set_mass_properties(s.collider_mass),
                }
            }
        }
        if let Some(rb) = bodies.get_mut(e.handle.body) {
            match s.additional {
                Some(RigidBodyAdditionalMassProps::MassProps(p)) => {
                    rb.set_additional_mass_properties(p, true)
                }
                Some(RigidBodyAdditionalMassProps::Mass(m)) => rb.set_additional_mass(m, true),
                None => rb.set_additional_mass_properties(MassProperties::default(), true),
            }
            rb.enable_ccd(s.ccd);
            rb.set_soft_ccd_prediction(s.soft_ccd);
            rb.set_allow_fast_rotation(s.fast_rotation);
            rb.set_linear_damping(s.linear_damping);
            rb.set_angular_damping(s.angular_damping);
            let act = rb.activation_mut();
            act.normalized_linear_threshold = s.linear_threshold;
            act.angular_threshold = s.angular_threshold;
            if e.in_step {
                rb.reset_forces(false);
                rb.reset_torques(false);
                rb.add_force(Vector::new(e.user_force.0, e.user_force.1), false);
                rb.add_torque(e.user_torque, false);
            }
            rb.recompute_mass_properties_from_colliders(colliders);
        }
        Ok(e.handle)
    }

    /// Removes the grain `key` names from the stage and its body, with its colliders, from
    /// Rapier's sets (the arguments of `RigidBodySet::remove`); returns the removed body. The
    /// other grains keep their springs.
    #[allow(clippy::too_many_arguments)]
    pub fn remove_body(
        &mut self,
        key: impl GrainKey,
        bodies: &mut RigidBodySet,
        islands: &mut IslandManager,
        colliders: &mut ColliderSet,
        impulse_joints: &mut ImpulseJointSet,
        multibody_joints: &mut MultibodyJointSet,
        soft_bodies: &mut SoftBodySet,
    ) -> Result<RigidBody, DemError> {
        let k = self.index_of(key)?;
        let handle = self.entries[k].handle;
        if !bodies.contains(handle.body) {
            return Err(DemError::MissingBody(raw_body(handle.body)));
        }
        self.remove_entry(k);
        bodies
            .remove(
                handle.body,
                islands,
                colliders,
                impulse_joints,
                multibody_joints,
                soft_bodies,
                true,
            )
            .ok_or(DemError::MissingBody(raw_body(handle.body)))
    }
}

/// The body's other colliders must have no mass: Rapier's mass of the body would then differ
/// from the grain's.
fn check_other_colliders(
    rb: &RigidBody,
    colliders: &ColliderSet,
    except: Option<ColliderHandle>,
) -> Result<(), DemError> {
    for &h in rb.colliders() {
        if Some(h) == except {
            continue;
        }
        if let Some(co) = colliders.get(h) {
            let m = co.mass();
            if m != 0.0 {
                return Err(DemError::MassiveCollider {
                    collider: raw_collider(h),
                    mass: to64(m),
                });
            }
        }
    }
    Ok(())
}

/// The collider's shape, placed at its offset from the body, must be the grain's shape.
fn check_collider_shape(
    co: &Collider,
    handle: ColliderHandle,
    grain: &DemCollider,
) -> Result<(), DemError> {
    let mismatch = |detail: String| DemError::ShapeMismatch {
        collider: raw_collider(handle),
        detail,
    };
    let from = DemCollider::from_shape(co.shared_shape(), 1.0)
        .map_err(|e| mismatch(format!("its shape has no rounded-polygon form ({e})")))?;
    // The collider's core in the body frame: its offset applied to the re-centred core.
    let (t, z) = match co.position_wrt_parent() {
        Some(p) => (p.translation, p.rotation),
        None => return Err(DemError::NoParent(raw_collider(handle))),
    };
    let (c, s) = (to64(z.re), to64(z.im));
    let place = |v: Vector2<f64>| {
        let v = v + from.centroid;
        Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y) + Vector2::new(to64(t.x), to64(t.y))
    };
    let mut placed = from.shape.clone();
    for v in &mut placed.vertices {
        *v = place(*v);
    }
    let centre = place(Vector2::zeros());
    let tol = shape_tolerance(grain.shape.bounding_radius());
    if centre.norm() > tol {
        return Err(mismatch(format!(
            "its core's centroid is at ({}, {}) in the body frame, but a grain's centre of mass \
             is the body origin (offset the collider by the opposite, or make the grain with \
             DemCollider::from_shape)",
            centre.x, centre.y
        )));
    }
    if !same_shape(&placed, &grain.shape, tol) {
        return Err(mismatch(format!(
            "its core ({} vertices, rounding {}) is not the grain's ({} vertices, rounding {})",
            placed.vertices.len(),
            placed.rounded_radius,
            grain.shape.vertices.len(),
            grain.shape.rounded_radius
        )));
    }
    Ok(())
}
