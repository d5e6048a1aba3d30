//! Contact geometry, one function per contact kind: disk–disk, vertex–vertex, vertex–edge.
//!
//! These functions only measure; what a law does with the measurement lives in the
//! model modules (e.g. [`super::lammps2025`]).

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// Kind of a pair interaction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ContactKind {
    /// Two disks, centre to centre.
    DiskDisk,
    /// A vertex of one body against a vertex of the other.
    VertexVertex,
    /// A vertex of one body against the interior of an edge of the other.
    VertexEdge,
}

/// One interaction of the last force evaluation, for inspection and drawing force chains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactRecord {
    /// Kind of interaction.
    pub kind: ContactKind,
    /// Body owning `point_a` (the vertex owner for vertex–edge).
    pub body_a: usize,
    /// The other body.
    pub body_b: usize,
    /// Point on body a's centerline (vertex, or disk centre).
    pub point_a: Vector2<f64>,
    /// Point on body b's centerline (vertex, foot point on the edge, or disk centre).
    pub point_b: Vector2<f64>,
    /// Surface separation R (negative = overlap).
    pub separation: f64,
    /// Scalar normal-law force f(R), positive repulsive, before any scaling.
    pub normal_law: f64,
    /// Normal part of the force applied on body a (zero if not applied).
    pub force_normal: Vector2<f64>,
    /// Tangential part of the force applied on body a (zero if not applied).
    pub force_tangential: Vector2<f64>,
    /// Whether the force was applied (the 2025 law drops some interactions).
    pub applied: bool,
    /// The pair's friction spring ξ after this evaluation, seen from `body_a` (zero without
    /// history, or when the pair does not touch and its spring is dropped).
    pub spring: Vector2<f64>,
    /// Unit normal from body b toward body a: the direction of a repulsive force on body a
    /// (zero for two disks at one centre).
    pub normal: Vector2<f64>,
    /// The contact point: midway between the two rounded surfaces along the normal.
    pub point: Vector2<f64>,
    /// In a periodic box, the periods between the unwrapped bodies of the pair (body b's image
    /// as seen from body a); [0, 0] in open space. With the two bodies' ids it is the key of the
    /// pair's friction spring ([`crate::kernel::Spring`]).
    pub shift: [i32; 2],
}

impl ContactRecord {
    /// Whether every number of the record is finite (a record of finite forces can still
    /// hold an overflowing scalar law, e.g. j_a·f_c with δ_ua near zero).
    pub fn is_finite(&self) -> bool {
        let v = |v: Vector2<f64>| v.x.is_finite() && v.y.is_finite();
        v(self.point_a)
            && v(self.point_b)
            && self.separation.is_finite()
            && self.normal_law.is_finite()
            && v(self.force_normal)
            && v(self.force_tangential)
            && v(self.spring)
            && v(self.normal)
            && v(self.point)
    }
}

/// The point midway between two rounded surfaces: core points `p_a`, `p_b` with rounding radii
/// `r_a`, `r_b`, unit normal `n` from b toward a.
#[inline]
pub fn surface_midpoint(
    p_a: Vector2<f64>,
    p_b: Vector2<f64>,
    n: Vector2<f64>,
    r_a: f64,
    r_b: f64,
) -> Vector2<f64> {
    let m = ((p_a - n * r_a) + (p_b + n * r_b)) * 0.5;
    if m.x.is_finite() && m.y.is_finite() {
        m
    } else {
        // Points near ±f64::MAX: the sum overflows, its halves do not.
        p_a * 0.5 - n * (0.5 * r_a) + (p_b * 0.5 + n * (0.5 * r_b))
    }
}

/// The unit vector along `delta` (zero for a zero vector).
#[inline]
pub fn unit_or_zero(delta: Vector2<f64>) -> Vector2<f64> {
    let d = delta.norm();
    if d > 0.0 {
        delta / d
    } else {
        Vector2::zeros()
    }
}

/// Surface measurement between two centerline points: δ = a − b, its length, and R.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gap {
    /// δ = point on the first body − point on the second.
    pub delta: Vector2<f64>,
    /// |δ|.
    pub dist: f64,
    /// Surface separation |δ| − (rr_a + rr_b).
    pub separation: f64,
}

/// Disk–disk: centre to centre.
#[inline]
pub fn disk_disk(x_i: Vector2<f64>, x_j: Vector2<f64>, contact_dist: f64) -> Gap {
    vertex_vertex(x_i, x_j, contact_dist)
}

/// Vertex–vertex: vertex `p_a` against vertex `p_b`, `contact_dist` = rr_a + rr_b.
#[inline]
pub fn vertex_vertex(p_a: Vector2<f64>, p_b: Vector2<f64>, contact_dist: f64) -> Gap {
    let delta = p_a - p_b;
    let dist = delta.norm();
    Gap {
        delta,
        dist,
        separation: dist - contact_dist,
    }
}

/// Which feature of an edge (P1, P2) a vertex interacts with (LAMMPS 2025 rule).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EdgeFeature {
    /// Out of range.
    None,
    /// The interior of the edge, at foot point `foot` (on the centerline).
    Interior {
        /// Foot point h of the vertex on the edge's line.
        foot: Vector2<f64>,
        /// Distance |p − h| to the edge's infinite line.
        dist: f64,
    },
    /// The first end vertex P1, within reach: the vertex–vertex measurement p − P1.
    Start(Gap),
    /// The second end vertex P2, within reach: the vertex–vertex measurement p − P2.
    End(Gap),
}

/// An edge's length and direction, computed once per force evaluation (|w| = √(w·w),
/// ŵ = w/|w| with w = P2 − P1, in the operation order of the 2025 binary). The vector w itself
/// is recomputed from the end points where needed (the same subtraction, so the same bits):
/// 24 bytes per edge instead of 40 in the hot arrays.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EdgeGeom {
    /// |w|.
    pub len: f64,
    /// ŵ = w / |w| (zero for a zero-length edge).
    pub dir: Vector2<f64>,
}

impl EdgeGeom {
    /// Geometry of the edge from `p1` to `p2`.
    #[inline]
    pub fn new(p1: Vector2<f64>, p2: Vector2<f64>) -> Self {
        let w = p2 - p1;
        let len = w.norm();
        let dir = if len > 0.0 { w / len } else { Vector2::zeros() };
        Self { len, dir }
    }
}

/// Vertex–edge classification as the 2025 binary does it.
///
/// Distance to the edge's *infinite line* first (out of reach beyond `contact_dist + cutoff`),
/// then the edge parameter t from one coordinate: the first of x, y whose edge component exceeds
/// `eps_rmin` in magnitude (this coordinate choice decides end cases to the last bit). For an edge
/// shorter than that in both coordinates LAMMPS reads an uninitialised value; we use the
/// exact projection parameter instead (documented behaviour). t in [0, 1] is the interior;
/// beyond the ends, the end vertex if it is within `contact_dist + cutoff`.
///
/// A conservative pre-test (squared distances, with slack far above rounding) rejects
/// vertices that are certainly out of reach before the exact arithmetic runs; it never
/// changes a result.
#[inline]
pub fn vertex_edge(
    p: Vector2<f64>,
    p1: Vector2<f64>,
    p2: Vector2<f64>,
    edge: &EdgeGeom,
    contact_dist: f64,
    cutoff: f64,
    eps_rmin: f64,
) -> EdgeFeature {
    if edge.len <= 0.0 {
        return EdgeFeature::None;
    }
    let reach = contact_dist + cutoff;
    let u = p - p1;
    // Pre-test 1: farther than reach + |w| from P1 means out of reach of every feature.
    let far = reach + edge.len;
    if u.norm_squared() > far * far * (1.0 + 1e-9) {
        return EdgeFeature::None;
    }
    // Pre-test 2: the line distance |u × ŵ| well beyond reach (slack covers its rounding).
    let line = (u.x * edge.dir.y - u.y * edge.dir.x).abs();
    if line > reach + 1e-9 * (u.x.abs() + u.y.abs() + reach) {
        return EdgeFeature::None;
    }
    let w = p2 - p1;
    let m = u.dot(&w) / edge.len;
    let foot = p1 + edge.dir * m;
    let dist = (foot - p).norm();
    if dist > reach {
        return EdgeFeature::None;
    }
    let t = if w.x.abs() > eps_rmin {
        (foot.x - p1.x) / w.x
    } else if w.y.abs() > eps_rmin {
        (foot.y - p1.y) / w.y
    } else {
        m / edge.len
    };
    if (0.0..=1.0).contains(&t) {
        EdgeFeature::Interior { foot, dist }
    } else if t < 0.0 {
        // The end test measures the vertex–vertex gap; it is handed on, not measured twice.
        let gap = vertex_vertex(p, p1, contact_dist);
        if gap.dist <= reach {
            EdgeFeature::Start(gap)
        } else {
            EdgeFeature::None
        }
    } else {
        let gap = vertex_vertex(p, p2, contact_dist);
        if gap.dist <= reach {
            EdgeFeature::End(gap)
        } else {
            EdgeFeature::None
        }
    }
}
