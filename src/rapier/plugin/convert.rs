//! Conversions at the boundary between Rapier's `Real` and the kernel's f64, and the Rapier
//! settings and collider shapes a DEM grain needs.

use nalgebra::Vector2;

use super::rapier::dynamics::{
    IntegrationParameters, RigidBodyHandle,
};
use super::rapier::geometry::ColliderHandle;
use super::rapier::math::{Real, Vector};


#[inline]
pub(crate) fn to64(x: Real) -> f64 {
    x as f64
}

#[inline]
pub(crate) fn real(x: f64) -> Real {
    x as Real
}

#[inline]
pub(crate) fn vec64(v: Vector) -> Vector2<f64> {
    Vector2::new(to64(v.x), to64(v.y))
}

#[inline]
pub(crate) fn vec_real(v: Vector2<f64>) -> Vector {
    Vector::new(real(v.x), real(v.y))
}

pub(crate) fn raw_body(h: RigidBodyHandle) -> (u32, u32) {
    h.into_raw_parts()
}

pub(crate) fn raw_collider(h: ColliderHandle) -> (u32, u32) {
    h.into_raw_parts()
}

/// Integration parameters for DEM: one solver substep (plain semi-implicit Euler, the LAMMPS
/// position sequence), CCD off, no linear speed cap; everything else Rapier's default.
pub fn dem_integration_parameters(dt: Real) -> IntegrationParameters {
    let mut p = IntegrationParameters {
        dt,
        ..IntegrationParameters::default()
    };
    configure_integration_parameters(&mut p);
    p
}

/// Applies the DEM settings to existing integration parameters (keeps `dt` and the rest).
pub fn configure_integration_parameters(p: &mut IntegrationParameters) {
    p.num_solver_iterations = 1;
    p.max_ccd_substeps = 0;
    p.normalized_max_linear_velocity = Real::MAX;
}
