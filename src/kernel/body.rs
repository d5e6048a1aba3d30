//! Bodies: the static description of a grain and its dynamic state.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::shape::{RoundedPolygon, ShapeError};

/// Why a body is not valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BodyError {
    /// Mass not finite and > 0.
    #[error("mass must be finite and > 0, got {0}")]
    BadMass(f64),
    /// Moment of inertia not finite and > 0.
    #[error("izz must be finite and > 0, got {0}")]
    BadInertia(f64),
    /// Type 0 (types are 1-based).
    #[error("type must be >= 1, got {0}")]
    BadType(u32),
    /// A state component is NaN or infinite.
    #[error("{0} is not finite")]
    NonFinite(&'static str),
    /// The shape is invalid (its public fields were set by hand).
    #[error("bad shape: {0}")]
    Shape(ShapeError),
}

/// A grain's static data: shape, mass, moment of inertia about its centre, type, fixed flag.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Shape in the body frame; the body-frame origin is the centre of mass.
    pub shape: RoundedPolygon,
    /// Mass (> 0, also for fixed bodies).
    pub mass: f64,
    /// Moment of inertia about the centre (> 0).
    pub izz: f64,
    /// Type (>= 1), selects the pair coefficients.
    pub body_type: u32,
    /// An immovable body (a wall): it never moves and has zero velocity.
    pub fixed: bool,
}

impl Body {
    /// A type-1 mobile body with the default moment of inertia of its shape.
    pub fn new(shape: RoundedPolygon, mass: f64) -> Result<Self, BodyError> {
        let izz = shape.default_izz(mass);
        let b = Self {
            shape,
            mass,
            izz,
            body_type: 1,
            fixed: false,
        };
        b.validate()?;
        Ok(b)
    }

    /// Sets the moment of inertia (builder).
    pub fn with_izz(mut self, izz: f64) -> Self {
        self.izz = izz;
        self
    }

    /// Sets the type (builder).
    pub fn with_type(mut self, body_type: u32) -> Self {
        self.body_type = body_type;
        self
    }

    /// Makes the body fixed (builder).
    pub fn fixed(mut self, fixed: bool) -> Self {
        self.fixed = fixed;
        self
    }

    /// Checks shape, mass, inertia and type.
    pub fn validate(&self) -> Result<(), BodyError> {
        self.shape.validate().map_err(BodyError::Shape)?;
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(BodyError::BadMass(self.mass));
        }
        if !(self.izz.is_finite() && self.izz > 0.0) {
            return Err(BodyError::BadInertia(self.izz));
        }
        if self.body_type == 0 {
            return Err(BodyError::BadType(0));
        }
        Ok(())
    }
}

/// A grain's dynamic state as users see it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct BodyState {
    /// Centre of mass (the body-frame origin) in space.
    pub center: Vector2<f64>,
    /// Orientation angle (rad), continuous (not wrapped).
    pub theta: f64,
    /// Translational velocity.
    pub velocity: Vector2<f64>,
    /// Angular velocity about +z.
    pub omega: f64,
}

impl BodyState {
    /// A body at rest at `center` with angle `theta`.
    pub fn at(center: Vector2<f64>, theta: f64) -> Self {
        Self {
            center,
            theta,
            ..Default::default()
        }
    }

    /// Checks that every component is finite.
    pub fn validate(&self) -> Result<(), BodyError> {
        if !(self.center.x.is_finite() && self.center.y.is_finite()) {
            return Err(BodyError::NonFinite("center"));
        }
        if !self.theta.is_finite() {
            return Err(BodyError::NonFinite("theta"));
        }
        if !(self.velocity.x.is_finite() && self.velocity.y.is_finite()) {
            return Err(BodyError::NonFinite("velocity"));
        }
        if !self.omega.is_finite() {
            return Err(BodyError::NonFinite("omega"));
        }
        Ok(())
    }
}

/// Position and rotation of a body as the force loop needs it.
///
/// `rot = (cos φ, sin φ)` rotates the body's *reference* vertices (the shape laid out at the
/// reference angle given to [`super::ForceField::new`]): vertex k is at
/// `center + R(rot)·reference_k`. Keeping the reference layout lets the kernel reproduce
/// LAMMPS, which rotates the data-file vertices, to the last bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Centre of mass.
    pub center: Vector2<f64>,
    /// Unit rotation (cos φ, sin φ) relative to the reference layout.
    pub rot: Vector2<f64>,
}

impl Pose {
    /// A pose at `center` in the reference orientation.
    pub fn at(center: Vector2<f64>) -> Self {
        Self {
            center,
            rot: Vector2::new(1.0, 0.0),
        }
    }
}

/// Translational and angular velocity of a body.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist {
    /// Centre-of-mass velocity.
    pub velocity: Vector2<f64>,
    /// Angular velocity about +z.
    pub omega: f64,
}

/// Space-frame layout of body-frame vertices at angle `theta`, in the operation order the
/// oracle uses to write LAMMPS data files: (cos θ·x − sin θ·y, sin θ·x + cos θ·y).
pub fn rotate_vertex(v: Vector2<f64>, theta: f64) -> Vector2<f64> {
    let (s, c) = theta.sin_cos();
    Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}
