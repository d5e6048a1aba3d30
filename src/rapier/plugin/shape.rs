//! The one conversion between the kernel's rounded polygons and parry's shapes (the parry
//! that the precision's Rapier crate re-exports), both ways.
//!
//! | parry shape | rounded polygon |
//! |---|---|
//! | `Ball` (radius r) | disk: one vertex at the origin, rounding r |
//! | `Capsule` (segment a–b, radius r) | rod: the segment, rounding r (a = b: a disk) |
//! | `Segment` | rod of rounding 0 |
//! | `Cuboid` (half extents) | rectangle of rounding 0 |
//! | `RoundCuboid` | rectangle core, rounding = the border radius |
//! | `Triangle`, `RoundTriangle` | triangle core (rounding 0 or the border radius) |
//! | `ConvexPolygon`, `RoundConvexPolygon` | the polygon's points, counter-clockwise (rounding 0 or the border radius) |
//!
//! A grain's body-frame origin is its centre of mass: a shape is re-centred on the centroid
//! of its core (the disk's centre, the segment's middle, the polygon's area centroid,
//! rounding ignored as in [`RoundedPolygon::default_izz`]); [`DemCollider::centroid`] keeps
//! where that centroid was in the shape's own frame.

use nalgebra::Vector2;

use super::rapier::geometry::{ConvexPolygon, RoundShape, SharedShape};
use super::rapier::math::{Real, Vector};

use super::collider::DemCollider;
use super::convert::{real, vec64, vec_real};
use crate::kernel::RoundedPolygon;
use crate::rapier::DemError;

/// The Rapier collider shape of a rounded polygon: a ball, a capsule, a segment, or a (round)
/// convex polygon with the vertices as given, counter-clockwise (parry's orientation), in the
/// body frame. [`DemCollider::from_shape`] converts it back to the same polygon.
pub fn collider_shape(shape: &RoundedPolygon) -> Result<SharedShape, DemError> {
    let rr = real(shape.rounded_radius);
    let v = &shape.vertices;
    match v.len() {
        0 => Err(DemError::BadShape("empty vertex list".into())),
        1 if rr > 0.0 => Ok(SharedShape::ball(rr)),
        1 => Err(DemError::BadShape(
            "a disk of radius 0 has no Rapier collider".into(),
        )),
        2 if rr > 0.0 => Ok(SharedShape::capsule(vec_real(v[0]), vec_real(v[1]), rr)),
        2 => Ok(SharedShape::segment(vec_real(v[0]), vec_real(v[1]))),
        n => {
            let mut pts: Vec<Vector> = v.iter().map(|&p| vec_real(p)).collect();
            if signed_area2(v) < 0.0 {
                pts.reverse();
            }
            // Every vertex kept (parry's default constructor drops nearly collinear ones, which
            // a many-vertex polygon has in f32), so that the conversion back is exact.
            let polygon = ConvexPolygon::from_convex_polyline_unmodified(pts).ok_or_else(|| {
                DemError::BadShape(format!(
                    "parry cannot build a convex polygon from these {n} vertices (nearly collinear?)"
                ))
            })?;
            Ok(if rr > 0.0 {
                SharedShape::new(RoundShape {
                    inner_shape: polygon,
                    border_radius: rr,
                })
            } else {
                SharedShape::new(polygon)
            })
        }
    }
}

/// Twice the signed area of a polygon (positive counter-clockwise).
fn signed_area2(v: &[Vector2<f64>]) -> f64 {
    let n = v.len();
    (0..n)
        .map(|k| {
            let (a, b) = (v[k], v[(k + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum()
}

/// The centroid of a core: the disk's centre, the rod's middle, the polygon's area centroid.
pub(super) fn core_centroid(v: &[Vector2<f64>]) -> Vector2<f64> {
    match v.len() {
        0 => Vector2::zeros(),
        1 => v[0],
        2 => (v[0] + v[1]) * 0.5,
        n => {
            let (mut a2, mut c) = (0.0, Vector2::zeros());
            for k in 0..n {
                let (p, q) = (v[k], v[(k + 1) % n]);
                let cross = p.x * q.y - q.x * p.y;
                a2 += cross;
                c += (p + q) * cross;
            }
            if a2 != 0.0 {
                c / (3.0 * a2)
            } else {
                v.iter().sum::<Vector2<f64>>() / n as f64
            }
        }
    }
}

/// The core vertices and the rounding of a parry shape, in the shape's own frame.
fn core_of(shape: &SharedShape) -> Result<(Vec<Vector2<f64>>, f64), DemError> {
    let s = shape.as_ref();
    let pts = |p: &[Vector]| p.iter().map(|&q| vec64(q)).collect::<Vec<_>>();
    let rect = |h: Vector| {
        let (x, y) = (h.x as f64, h.y as f64);
        vec![
            Vector2::new(-x, -y),
            Vector2::new(x, -y),
            Vector2::new(x, y),
            Vector2::new(-x, y),
        ]
    };
    if let Some(b) = s.as_ball() {
        Ok((vec![Vector2::zeros()], b.radius as f64))
    } else if let Some(c) = s.as_capsule() {
        let (a, b) = (vec64(c.segment.a), vec64(c.segment.b));
        let r = c.radius as f64;
        Ok((if a == b { vec![a] } else { vec![a, b] }, r))
    } else if let Some(g) = s.as_segment() {
        Ok((vec![vec64(g.a), vec64(g.b)], 0.0))
    } else if let Some(c) = s.as_cuboid() {
        Ok((rect(c.half_extents), 0.0))
    } else if let Some(c) = s.as_round_cuboid() {
        Ok((rect(c.inner_shape.half_extents), c.border_radius as f64))
    } else if let Some(t) = s.as_triangle() {
        Ok((pts(&[t.a, t.b, t.c]), 0.0))
    } else if let Some(t) = s.as_round_triangle() {
        let t2 = &t.inner_shape;
        Ok((pts(&[t2.a, t2.b, t2.c]), t.border_radius as f64))
    } else if let Some(p) = s.as_convex_polygon() {
        Ok((pts(p.points()), 0.0))
    } else if let Some(p) = s.as_round_convex_polygon() {
        Ok((pts(p.inner_shape.points()), p.border_radius as f64))
    } else {
        Err(DemError::UnsupportedShape(format!("{:?}", s.shape_type())))
    }
}

impl DemCollider {
    /// A type-1 grain of mass `mass` with the shape of a Rapier collider shape (see the table
    /// of [the module](self)), re-centred on the centroid of its core, with the default moment
    /// of inertia; [`DemCollider::centroid`] is where that centroid was in the shape's frame.
    /// Shapes without a rounded-polygon equivalent (compounds, meshes, half-spaces,
    /// heightfields, voxels) are [`DemError::UnsupportedShape`].
    pub fn from_shape(shape: &SharedShape, mass: f64) -> Result<Self, DemError> {
        let (mut vertices, rounded) = core_of(shape)?;
        let c = core_centroid(&vertices);
        for v in &mut vertices {
            *v -= c;
        }
        if vertices.len() == 1 {
            // The disk's centre, exactly.
            vertices[0] = Vector2::zeros();
        }
        let polygon = RoundedPolygon::new(vertices, rounded)?;
        Ok(Self {
            centroid: c,
            ..Self::new(polygon, mass)
        })
    }
}

/// Whether two rounded polygons are the same shape within `tol`: the same rounding and the
/// same vertices, up to where the vertex list starts and its orientation (O(n)).
pub(super) fn same_shape(a: &RoundedPolygon, b: &RoundedPolygon, tol: f64) -> bool {
    let (va, vb) = (&a.vertices, &b.vertices);
    let n = va.len();
    if n != vb.len() || (a.rounded_radius - b.rounded_radius).abs() > tol || n == 0 {
        return false;
    }
    let close = |p: Vector2<f64>, q: Vector2<f64>| (p - q).norm() <= tol;
    // The vertex of b nearest a's first vertex fixes the shift; both orientations are tried.
    let start = (0..n)
        .min_by(|&i, &j| {
            (vb[i] - va[0])
                .norm_squared()
                .total_cmp(&(vb[j] - va[0]).norm_squared())
        })
        .unwrap_or(0);
    let forward = (0..n).all(|k| close(va[k], vb[(start + k) % n]));
    let backward = (0..n).all(|k| close(va[k], vb[(start + n - k) % n]));
    forward || backward
}

/// The tolerance of [`same_shape`] for a shape of size `size`: a few roundings of Rapier's
/// `Real`.
pub(super) fn shape_tolerance(size: f64) -> f64 {
    64.0 * (Real::EPSILON as f64) * size.max(1.0)
}
