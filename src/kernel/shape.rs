//! Rounded polygons: the grain shapes of the Fraige model.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// Why a vertex list is not a valid rounded polygon.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShapeError {
    /// The vertex list is empty.
    #[error("the vertex list is empty")]
    Empty,
    /// A coordinate or the rounded radius is NaN or infinite.
    #[error("vertex {0} has a non-finite coordinate")]
    NonFiniteVertex(usize),
    /// The rounded radius is negative or not finite.
    #[error("rounded_radius must be finite and >= 0, got {0}")]
    BadRoundedRadius(f64),
    /// A disk (single vertex) whose vertex is not the body-frame origin.
    #[error("a disk's single vertex must be [0, 0], got [{0}, {1}]")]
    DiskOffCentre(f64, f64),
    /// Two vertices coincide.
    #[error("vertices {0} and {1} coincide")]
    RepeatedVertex(usize, usize),
    /// A polygon with zero area (all vertices collinear).
    #[error("the polygon has zero area (collinear vertices)")]
    ZeroArea,
    /// The polygon is not strictly convex (or self-intersects) at a vertex.
    #[error("the polygon is not strictly convex at vertex {0} (non-convex, self-intersecting or collinear)")]
    NotConvex(usize),
    /// More vertices than [`RoundedPolygon::MAX_VERTICES`].
    #[error("{0} vertices: at most {max} are allowed", max = RoundedPolygon::MAX_VERTICES)]
    TooManyVertices(usize),
    /// `enclosing_radius` does not match the vertices (the public field was set by hand).
    #[error("enclosing_radius is {got}, the vertices give {expected}")]
    BadEnclosingRadius {
        /// What the vertices give.
        expected: f64,
        /// The field's value.
        got: f64,
    },
}

/// A rounded polygon in its body frame: the Minkowski sum of a convex core polygon and a disk.
///
/// One vertex is a disk (its vertex is the body-frame origin), two vertices a rod (a
/// stadium), three or more a strictly convex polygon in perimeter order, either winding.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoundedPolygon {
    /// Core vertices in the body frame, perimeter order.
    pub vertices: Vec<Vector2<f64>>,
    /// Radius of the disk swept along the core (the rounding).
    pub rounded_radius: f64,
    /// Largest distance of a core vertex from the body-frame origin (LAMMPS `er`);
    /// for a disk it equals the rounded radius, as in LAMMPS.
    pub enclosing_radius: f64,
}

impl RoundedPolygon {
    /// Most core vertices a shape may have (2^20; checking a shape costs O(n log n)).
    pub const MAX_VERTICES: usize = 1 << 20;

    /// Builds and validates a rounded polygon from body-frame vertices.
    pub fn new(vertices: Vec<Vector2<f64>>, rounded_radius: f64) -> Result<Self, ShapeError> {
        if !(rounded_radius.is_finite() && rounded_radius >= 0.0) {
            return Err(ShapeError::BadRoundedRadius(rounded_radius));
        }
        if vertices.is_empty() {
            return Err(ShapeError::Empty);
        }
        if vertices.len() > Self::MAX_VERTICES {
            return Err(ShapeError::TooManyVertices(vertices.len()));
        }
        for (k, v) in vertices.iter().enumerate() {
            if !(v.x.is_finite() && v.y.is_finite()) {
                return Err(ShapeError::NonFiniteVertex(k));
            }
        }
        if let Some((a, b)) = first_repeat(&vertices) {
            return Err(ShapeError::RepeatedVertex(a, b));
        }
        let n = vertices.len();
        if n == 1 && (vertices[0].x != 0.0 || vertices[0].y != 0.0) {
            return Err(ShapeError::DiskOffCentre(vertices[0].x, vertices[0].y));
        }
        if n >= 3 {
            check_strictly_convex(&vertices)?;
        }
        let enclosing_radius = if n == 1 {
            rounded_radius
        } else {
            vertices.iter().map(|v| v.norm()).fold(0.0, f64::max)
        };
        Ok(Self {
            vertices,
            rounded_radius,
            enclosing_radius,
        })
    }

    /// Checks a shape whose public fields may have been set by hand: the vertices and the
    /// rounded radius as [`Self::new`] checks them, and `enclosing_radius` as it computes it.
    pub fn validate(&self) -> Result<(), ShapeError> {
        let checked = Self::new(self.vertices.clone(), self.rounded_radius)?;
        if checked.enclosing_radius != self.enclosing_radius {
            return Err(ShapeError::BadEnclosingRadius {
                expected: checked.enclosing_radius,
                got: self.enclosing_radius,
            });
        }
        Ok(())
    }

    /// A disk of the given radius.
    pub fn disk(radius: f64) -> Result<Self, ShapeError> {
        Self::new(vec![Vector2::zeros()], radius)
    }

    /// A rod (stadium) of core length `length` along the body x axis, centred on the origin.
    pub fn rod(length: f64, rounded_radius: f64) -> Result<Self, ShapeError> {
        let h = 0.5 * length;
        Self::new(
            vec![Vector2::new(-h, 0.0), Vector2::new(h, 0.0)],
            rounded_radius,
        )
    }

    /// A `width` × `height` rectangle core centred on the origin.
    pub fn rectangle(width: f64, height: f64, rounded_radius: f64) -> Result<Self, ShapeError> {
        let (w, h) = (0.5 * width, 0.5 * height);
        Self::new(
            vec![
                Vector2::new(-w, -h),
                Vector2::new(w, -h),
                Vector2::new(w, h),
                Vector2::new(-w, h),
            ],
            rounded_radius,
        )
    }

    /// A regular `n`-gon core with circumradius `circumradius`, one vertex on the +x axis.
    pub fn regular(n: usize, circumradius: f64, rounded_radius: f64) -> Result<Self, ShapeError> {
        if n > Self::MAX_VERTICES {
            return Err(ShapeError::TooManyVertices(n));
        }
        let verts = (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                Vector2::new(circumradius * a.cos(), circumradius * a.sin())
            })
            .collect();
        Self::new(verts, rounded_radius)
    }

    /// Number of core vertices.
    pub fn num_vertices(&self) -> usize {
        self.vertices.len()
    }

    /// Number of core edges: 0 for a disk, 1 for a rod, n otherwise (LAMMPS convention).
    pub fn num_edges(&self) -> usize {
        edge_count(self.vertices.len())
    }

    /// True for a single-vertex shape.
    pub fn is_disk(&self) -> bool {
        self.vertices.len() == 1
    }

    /// LAMMPS `radius`: the centre-based reach, `enclosing + rounded` (just `rounded` for a disk).
    pub fn bounding_radius(&self) -> f64 {
        if self.is_disk() {
            self.rounded_radius
        } else {
            self.enclosing_radius + self.rounded_radius
        }
    }

    /// Moment of inertia about the body-frame origin for mass `mass` (scene-format default):
    /// uniform disk, uniform thin rod, or uniform lamina of the core polygon.
    pub fn default_izz(&self, mass: f64) -> f64 {
        let v = &self.vertices;
        match v.len() {
            1 => 0.5 * mass * self.rounded_radius * self.rounded_radius,
            2 => {
                let l2 = (v[1] - v[0]).norm_squared();
                let mid = 0.5 * (v[0] + v[1]);
                mass * (l2 / 12.0 + mid.norm_squared())
            }
            n => {
                // Lamina about the origin: sum over the triangles (0, a, b).
                let (mut area2, mut j) = (0.0, 0.0);
                for k in 0..n {
                    let a = v[k];
                    let b = v[(k + 1) % n];
                    let cross = a.x * b.y - b.x * a.y;
                    area2 += cross;
                    j += cross * (a.dot(&a) + a.dot(&b) + b.dot(&b));
                }
                mass * j / (6.0 * area2)
            }
        }
    }

    /// Edges as vertex-index pairs, in LAMMPS order.
    pub fn edges(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        let n = self.vertices.len();
        (0..self.num_edges()).map(move |e| (e, (e + 1) % n))
    }
}

/// The first pair (a, b), a < b, of coinciding vertices in lexicographic order (the pair a
/// double loop finds first), in O(n log n). The coordinates are finite.
fn first_repeat(v: &[Vector2<f64>]) -> Option<(usize, usize)> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    let key = |k: usize| (v[k].x, v[k].y);
    // == semantics (−0 equals 0): partial_cmp, total on finite numbers.
    let cmp = |a: &usize, b: &usize| {
        key(*a)
            .partial_cmp(&key(*b))
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(a.cmp(b))
    };
    order.sort_unstable_by(cmp);
    let mut best: Option<(usize, usize)> = None;
    let mut k = 0;
    while k < order.len() {
        let mut end = k + 1;
        while end < order.len() && v[order[end]] == v[order[k]] {
            end += 1;
        }
        if end - k > 1 {
            // Sorted by index within the group: its first two.
            let pair = (order[k], order[k + 1]);
            best = Some(best.map_or(pair, |b| b.min(pair)));
        }
        k = end;
    }
    best
}

/// Edge count for a vertex count (0, 1, or n).
pub(crate) fn edge_count(n: usize) -> usize {
    match n {
        0 | 1 => 0,
        2 => 1,
        n => n,
    }
}

fn check_strictly_convex(v: &[Vector2<f64>]) -> Result<(), ShapeError> {
    let n = v.len();
    let mut area2 = 0.0;
    for k in 0..n {
        let a = v[k];
        let b = v[(k + 1) % n];
        area2 += a.x * b.y - b.x * a.y;
    }
    let scale = v.iter().map(|p| p.norm_squared()).fold(0.0, f64::max);
    if area2.abs() <= 1e-14 * scale.max(f64::MIN_POSITIVE) {
        return Err(ShapeError::ZeroArea);
    }
    let sign = area2.signum();
    // Every turn must have the winding's sign, and the total turning must be one revolution
    // (rules out star-shaped self-intersections whose turns all have one sign).
    let mut turning = 0.0;
    for k in 0..n {
        let a = v[(k + n - 1) % n];
        let b = v[k];
        let c = v[(k + 1) % n];
        let e1 = b - a;
        let e2 = c - b;
        let cross = e1.x * e2.y - e1.y * e2.x;
        if cross * sign <= 1e-14 * e1.norm() * e2.norm() {
            return Err(ShapeError::NotConvex(k));
        }
        turning += cross.atan2(e1.dot(&e2)).abs();
    }
    if (turning - std::f64::consts::TAU).abs() > 1e-6 {
        return Err(ShapeError::NotConvex(0));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_inertia_matches_lammps_example() {
        // data.squares: side 4, m = 1 -> 1*16/6 = 2.6667
        let s = RoundedPolygon::rectangle(4.0, 4.0, 0.25).unwrap();
        approx::assert_relative_eq!(s.default_izz(1.0), 16.0 / 6.0, epsilon = 1e-12);
        approx::assert_relative_eq!(s.enclosing_radius, 8f64.sqrt(), epsilon = 1e-15);
    }

    #[test]
    fn rejects_bad_shapes() {
        let v = |x, y| Vector2::new(x, y);
        assert_eq!(
            RoundedPolygon::new(vec![v(0.0, 0.0), v(1.0, 0.0), v(2.0, 0.0)], 0.1),
            Err(ShapeError::ZeroArea)
        );
        assert!(matches!(
            RoundedPolygon::new(
                vec![v(0.0, 0.0), v(2.0, 0.0), v(1.0, 0.2), v(1.0, 2.0)],
                0.1
            ),
            Err(ShapeError::NotConvex(_))
        ));
        // a pentagram: all turns one sign, but two revolutions
        let star: Vec<_> = (0..5)
            .map(|k| {
                let a = std::f64::consts::TAU * (2 * k) as f64 / 5.0;
                v(a.cos(), a.sin())
            })
            .collect();
        assert!(RoundedPolygon::new(star, 0.1).is_err());
        assert_eq!(
            RoundedPolygon::new(vec![v(0.1, 0.0)], 0.1),
            Err(ShapeError::DiskOffCentre(0.1, 0.0))
        );
        assert!(RoundedPolygon::new(vec![], 0.1).is_err());
        assert!(RoundedPolygon::disk(-1.0).is_err());
    }
}
