//! What makes a collider a DEM grain, its handles, and the contacts the stage reports.


use super::rapier::dynamics::RigidBodyHandle;
use super::rapier::geometry::ColliderHandle;
use super::rapier::math::{Real, Vector};

use crate::kernel::{
    Body, ContactKind, RoundedPolygon,
};
use crate::rapier::DemError;

/// What makes a collider a DEM grain: its rounded-polygon shape, mass, moment of inertia and
/// type (the kernel law is the stage's).
#[derive(Debug, Clone, PartialEq)]
pub struct DemCollider {
    /// Shape in the body frame; the body-frame origin is the centre of mass.
    pub shape: RoundedPolygon,
    /// Mass (> 0); Rapier's collider density is set to zero and this mass given to the body.
    pub mass: f64,
    /// Moment of inertia about the centre; `None` = the shape's default (rounding ignored).
    pub izz: Option<f64>,
    /// Type (>= 1), selects the pair coefficients.
    pub body_type: u32,
    /// The body's current angle, if known exactly (for example from a scene file): reported
    /// angles continue from it; must agree with the Rapier rotation.
    pub angle: Option<f64>,
}

impl DemCollider {
    /// A type-1 grain of the given shape and mass with the default moment of inertia.
    pub fn new(shape: RoundedPolygon, mass: f64) -> Self {
        Self {
            shape,
            mass,
            izz: None,
            body_type: 1,
            angle: None,
        }
    }

    /// Sets the moment of inertia (builder).
    pub fn izz(mut self, izz: f64) -> Self {
        self.izz = Some(izz);
        self
    }

    /// Sets the type (builder).
    pub fn body_type(mut self, body_type: u32) -> Self {
        self.body_type = body_type;
        self
    }

    /// Sets the exact current angle (builder).
    pub fn angle(mut self, angle: f64) -> Self {
        self.angle = Some(angle);
        self
    }

    pub(super) fn kernel_body(&self) -> Result<Body, DemError> {
        // The fields are public: validate the shape again.
        RoundedPolygon::new(self.shape.vertices.clone(), self.shape.rounded_radius)?;
        let izz = self
            .izz
            .unwrap_or_else(|| self.shape.default_izz(self.mass));
        let b = Body {
            shape: self.shape.clone(),
            mass: self.mass,
            izz,
            body_type: self.body_type,
            fixed: false,
        };
        b.validate()?;
        Ok(b)
    }
}

/// The handles of a registered DEM grain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct DemHandle {
    /// The Rapier body.
    pub body: RigidBodyHandle,
    /// Its DEM collider.
    pub collider: ColliderHandle,
}

/// One interaction of the last force evaluation, with Rapier handles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemContact {
    /// Kind of interaction.
    pub kind: ContactKind,
    /// Collider owning `point1` (the vertex owner for vertex–edge).
    pub collider1: ColliderHandle,
    /// The other collider.
    pub collider2: ColliderHandle,
    /// Body of `collider1`.
    pub body1: RigidBodyHandle,
    /// Body of `collider2`.
    pub body2: RigidBodyHandle,
    /// Point on body 1's core (vertex or disk centre).
    pub point1: Vector,
    /// Point on body 2's core (vertex, foot point on the edge, or disk centre).
    pub point2: Vector,
    /// Surface separation (negative = overlap).
    pub separation: Real,
    /// Normal part of the force on body 1 (zero if not applied).
    pub normal_force: Vector,
    /// Tangential part of the force on body 1 (zero if not applied).
    pub tangential_force: Vector,
    /// Whether the law applied this interaction's force.
    pub applied: bool,
}
