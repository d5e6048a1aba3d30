//! Conversions at the boundary between Rapier's `Real` and the kernel's f64, and the Rapier
//! settings and collider shapes a DEM grain needs.

use nalgebra::Vector2;

use super::rapier::dynamics::{
    IntegrationParameters, RigidBodyHandle,
};
use super::rapier::geometry::{
    ColliderHandle, SharedShape,
};
use super::rapier::math::{Real, Vector};

use crate::kernel::RoundedPolygon;
use crate::rapier::DemError;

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

/// The Rapier collider shape of a rounded polygon: ball, capsule, or round convex polygon
/// (counter-clockwise, as parry needs), in the body frame.
pub fn collider_shape(shape: &RoundedPolygon) -> Result<SharedShape, DemError> {
    let rr = real(shape.rounded_radius);
    let v = &shape.vertices;
    match v.len() {
        0 => Err(DemError::BadShape("empty vertex list".into())),
        1 => Ok(SharedShape::ball(rr)),
        2 => Ok(SharedShape::capsule(vec_real(v[0]), vec_real(v[1]), rr)),
        n => {
            let mut area2 = 0.0;
            for k in 0..n {
                let (a, b) = (v[k], v[(k + 1) % n]);
                area2 += a.x * b.y - b.x * a.y;
            }
            let mut pts: Vec<Vector> = v.iter().map(|&p| vec_real(p)).collect();
            if area2 < 0.0 {
                pts.reverse();
            }
            let built = if rr > 0.0 {
                SharedShape::round_convex_polyline(pts, rr)
            } else {
                SharedShape::convex_polyline(pts)
            };
            built.ok_or_else(|| {
                DemError::BadShape(format!(
                    "parry cannot build a convex polygon from these {n} vertices (nearly collinear?)"
                ))
            })
        }
    }
}
