//! What makes a collider a DEM grain, the handles that name a grain, and its force.

use nalgebra::Vector2;

use super::rapier::dynamics::RigidBodyHandle;
use super::rapier::geometry::ColliderHandle;
use super::rapier::math::{Real, Vector};

use super::convert::{raw_body, raw_collider};
use super::stage::DemStage;
use crate::kernel::{Body, RoundedPolygon};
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
    /// Where the shape's centroid was in the frame of the shape it was made from
    /// ([`Self::from_shape`] re-centres on it; zero otherwise): a body placed at
    /// `p + R·centroid` puts the shape where a body at `p` put the original.
    pub centroid: Vector2<f64>,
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
            centroid: Vector2::zeros(),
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

    /// The kernel body, every field checked (the fields are public).
    pub(super) fn kernel_body(&self) -> Result<Body, DemError> {
        RoundedPolygon::new(self.shape.vertices.clone(), self.shape.rounded_radius)?;
        self.shape.validate()?;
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DemHandle {
    /// The Rapier body.
    pub body: RigidBodyHandle,
    /// Its DEM collider.
    pub collider: ColliderHandle,
}

/// The force and torque on a grain from the last force evaluation (the DEM law only: gravity
/// and the user's own forces are not included).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DemForce {
    /// Force on the grain's centre.
    pub force: Vector,
    /// Torque about its centre (+z).
    pub torque: Real,
}

/// What names a grain in the stage's queries: its [`RigidBodyHandle`], its DEM
/// [`ColliderHandle`], its [`DemHandle`], or its registration index (`usize`: the fast path,
/// but an index shifts when an earlier grain is unregistered; handles do not).
pub trait GrainKey: Copy {
    /// The grain's registration index in `stage`, if the key names a registered grain.
    fn index_in(self, stage: &DemStage) -> Option<usize>;
    /// The error for a key that names no registered grain.
    fn not_found(self) -> DemError;
}

impl GrainKey for usize {
    fn index_in(self, stage: &DemStage) -> Option<usize> {
        (self < stage.len()).then_some(self)
    }
    fn not_found(self) -> DemError {
        DemError::UnknownIndex(self)
    }
}

impl GrainKey for RigidBodyHandle {
    fn index_in(self, stage: &DemStage) -> Option<usize> {
        stage.lookup.get_body(self)
    }
    fn not_found(self) -> DemError {
        DemError::NotAGrain(format!("rigid body {:?}", raw_body(self)))
    }
}

impl GrainKey for ColliderHandle {
    fn index_in(self, stage: &DemStage) -> Option<usize> {
        stage.lookup.get(self)
    }
    fn not_found(self) -> DemError {
        DemError::NotAGrain(format!("collider {:?}", raw_collider(self)))
    }
}

impl GrainKey for DemHandle {
    fn index_in(self, stage: &DemStage) -> Option<usize> {
        let k = stage.lookup.get(self.collider)?;
        (stage.lookup.get_body(self.body) == Some(k)).then_some(k)
    }
    fn not_found(self) -> DemError {
        DemError::NotAGrain(format!(
            "rigid body {:?} with collider {:?}",
            raw_body(self.body),
            raw_collider(self.collider)
        ))
    }
}

impl DemStage {
    /// The registration index of the grain `key` names, or the error saying it names none.
    pub(super) fn index_of(&self, key: impl GrainKey) -> Result<usize, DemError> {
        key.index_in(self).ok_or_else(|| key.not_found())
    }
}
