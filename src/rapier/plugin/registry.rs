//! The registry of DEM grains: which colliders and bodies are grains (O(1) lookups by
//! handle), their per-grain state, and registration and removal.

use nalgebra::Vector2;

use super::rapier::dynamics::{
    MassProperties, RigidBody, RigidBodyHandle, RigidBodySet,
};
use super::rapier::geometry::{
    ColliderBuilder, ColliderHandle, ColliderSet, Group, InteractionGroups,
    InteractionTestMode,
};
use super::rapier::math::{Real, Vector};
use super::rapier::pipeline::ActiveHooks;

use crate::kernel::Body;
use crate::rapier::{
    unwrap_angle,
    DemError,
};
use super::collider::*;
use super::convert::*;
use super::stage::DemStage;

#[derive(Debug, Clone)]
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

impl DemStage {
    /// The collision group of DEM colliders, checked before anything is inserted.
    pub(super) fn dem_group(&self) -> Result<Option<Group>, DemError> {
        match self.settings.dem_group {
            Some(bit) if bit > 31 => Err(DemError::BadGroup(bit)),
            Some(bit) => Ok(Some(Group::from_bits_retain(1u32 << bit))),
            None => Ok(None),
        }
    }

    /// Creates a body from `body` and its DEM collider, and registers them.
    pub fn insert_body(
        &mut self,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        body: impl Into<RigidBody>,
        grain: DemCollider,
    ) -> Result<DemHandle, DemError> {
        self.dem_group()?;
        let kb = grain.kernel_body()?;
        let shape = collider_shape(&grain.shape)?;
        let body: RigidBody = body.into();
        self.check_finite_body(&body)?;
        let handle = bodies.insert(body);
        let collider =
            colliders.insert_with_parent(ColliderBuilder::new(shape).density(0.0), handle, bodies);
        self.register(bodies, colliders, handle, collider, kb, grain.angle)
    }

    /// Gives an existing body a DEM collider and registers it.
    pub fn attach(
        &mut self,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        body: RigidBodyHandle,
        grain: DemCollider,
    ) -> Result<DemHandle, DemError> {
        self.dem_group()?;
        if !bodies.contains(body) {
            return Err(DemError::UnknownBody(raw_body(body)));
        }
        if self.index_of_body(body).is_some() {
            return Err(DemError::AlreadyRegistered(raw_body(body)));
        }
        let kb = grain.kernel_body()?;
        let shape = collider_shape(&grain.shape)?;
        let collider =
            colliders.insert_with_parent(ColliderBuilder::new(shape).density(0.0), body, bodies);
        self.register(bodies, colliders, body, collider, kb, grain.angle)
    }

    /// Registers an existing collider (attached to a body, at the body-frame origin) as the DEM
    /// grain `grain`; its own Rapier shape is kept for contacts with ordinary colliders.
    pub fn register_collider(
        &mut self,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        collider: ColliderHandle,
        grain: DemCollider,
    ) -> Result<DemHandle, DemError> {
        self.dem_group()?;
        let co = colliders
            .get(collider)
            .ok_or(DemError::UnknownCollider(raw_collider(collider)))?;
        let body = co
            .parent()
            .ok_or(DemError::NoParent(raw_collider(collider)))?;
        if self.index_of_body(body).is_some() {
            return Err(DemError::AlreadyRegistered(raw_body(body)));
        }
        let kb = grain.kernel_body()?;
        self.register(bodies, colliders, body, collider, kb, grain.angle)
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

    pub(super) fn register(
        &mut self,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        body: RigidBodyHandle,
        collider: ColliderHandle,
        kb: Body,
        angle: Option<f64>,
    ) -> Result<DemHandle, DemError> {
        let dem_group = self.dem_group()?;
        if let Some(rb) = bodies.get(body) {
            self.check_finite_body(rb)?;
        }
        if let Some(co) = colliders.get_mut(collider) {
            co.set_active_hooks(co.active_hooks() | ActiveHooks::FILTER_CONTACT_PAIRS);
            co.set_density(0.0);
            if let Some(g) = dem_group {
                let old = co.collision_groups();
                co.set_collision_groups(InteractionGroups::new(
                    g,
                    old.filter.difference(g),
                    InteractionTestMode::And,
                ));
            }
        }
        let rb = bodies
            .get_mut(body)
            .ok_or(DemError::UnknownBody(raw_body(body)))?;
        rb.set_additional_mass_properties(
            MassProperties::new(Vector::ZERO, real(kb.mass), real(kb.izz)),
            true,
        );
        rb.recompute_mass_properties_from_colliders(colliders);
        rb.enable_ccd(false);
        rb.set_soft_ccd_prediction(0.0);
        rb.set_allow_fast_rotation(true);
        rb.set_linear_damping(0.0);
        rb.set_angular_damping(0.0);
        let act = rb.activation_mut();
        act.normalized_linear_threshold = -1.0;
        act.angular_threshold = -1.0;
        rb.wake_up(true);
        let z = *rb.rotation();
        let z0 = Vector2::new(to64(z.re), to64(z.im));
        let from_rapier = z0.y.atan2(z0.x);
        let theta0 = match angle {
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
        let dynamic = rb.is_dynamic();
        let id = self.next_id;
        self.next_id += 1;
        self.entries.push(Entry {
            handle: DemHandle { body, collider },
            id,
            image: [0, 0],
            body: Body {
                fixed: !dynamic,
                ..kb
            },
            theta0,
            z0,
            rotor: Vector2::new(1.0, 0.0),
            rot: Vector2::new(1.0, 0.0),
            turns: 0,
            written: (z.re, z.im),
            started: false,
            dynamic,
            enabled: rb.is_enabled(),
        });
        self.lookup
            .insert(self.entries.len() - 1, DemHandle { body, collider });
        self.invalidate_field();
        Ok(DemHandle { body, collider })
    }

    /// Unregisters the grain of `body` (the Rapier body and collider stay; the collider keeps
    /// its hook flag, harmlessly). Returns false if it was not registered.
    pub fn unregister(&mut self, body: RigidBodyHandle) -> bool {
        match self.index_of_body(body) {
            Some(k) => {
                self.entries.remove(k);
                self.lookup.rebuild(&self.entries);
                self.invalidate_field();
                true
            }
            None => false,
        }
    }
}
