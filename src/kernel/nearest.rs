//! The nearest point of a body's core (its polygon without the rounded skin) to a point, as the
//! rewritten LAMMPS pair style measures it: every vertex of one body interacts with the nearest
//! point of the other body's core, on an edge or at a vertex, so the result does not depend on
//! how the polygon is drawn.

use nalgebra::Vector2;

use super::pair::PairBody;

/// The nearest point `point` of a core to a point p, with the unit normal from the core toward
/// p and the signed distance `dist` (negative when p lies inside a polygon's core).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// The nearest point h of the core.
    pub point: Vector2<f64>,
    /// Unit normal from h toward p (a polygon edge's outward normal when p is inside).
    pub normal: Vector2<f64>,
    /// Signed distance |p − h| (negative inside); beyond `dcut` possibly only a lower bound.
    pub dist: f64,
    /// The core's vertex at h, if h is a vertex.
    pub vertex: Option<usize>,
}

/// Outward unit normal of edge `e` of a polygon (3+ vertices): perpendicular to the edge,
/// pointing away from the body's centre; zero for a rod, a disk or a zero-length edge.
#[inline]
pub fn edge_normal(b: &PairBody, e: usize) -> Vector2<f64> {
    let g = &b.edges[e];
    if b.verts.len() <= 2 || g.len <= 0.0 {
        return Vector2::zeros();
    }
    let n = Vector2::new(g.dir.y, -g.dir.x);
    if n.dot(&(b.verts[e] - b.center)) < 0.0 {
        -n
    } else {
        n
    }
}

/// The nearest point of `b`'s core to `p`.
///
/// A polygon's signed distances from its edge lines come first: if the largest exceeds
/// `dcut`, it is returned at once as a lower bound of the distance (the caller only needs to
/// know that p is out of reach); if all are negative, p is inside and is pushed out through
/// the edge of the largest one. Otherwise the nearest point is sought over the edges p lies in
/// front of. A disk's core is its centre, a rod's its segment.
///
/// Where LAMMPS aborts (p exactly on the core, distance 0, where the normal is undefined) the
/// normal is, documented: a polygon's outward normal of its nearest edge line; a rod's
/// perpendicular on the side of `toward`; a disk's `toward` (+x if zero). `toward` is the
/// direction from `b`'s centre to the body p belongs to.
///
/// With `edge_normals` (the corrected law) the normal of a point in front of an edge's
/// interior is the edge's outward normal (a rod's perpendicular on p's side) instead of
/// (p − h)/|p − h|: equal in exact arithmetic, exact where p is within rounding of the core.
pub fn nearest_point(
    b: &PairBody,
    p: Vector2<f64>,
    dcut: f64,
    toward: Vector2<f64>,
    edge_normals: bool,
) -> Nearest {
    let v = b.verts;
    let n_edges = b.num_edges();
    // A disk (no edge): its single vertex.
    let mut nearest_vertex = 0usize;
    let mut h = v[0];
    let mut dmin = (p - h).norm_squared();
    if n_edges == 0 {
        for (m, &q) in v.iter().enumerate().skip(1) {
            let d2 = (p - q).norm_squared();
            if d2 < dmin {
                dmin = d2;
                nearest_vertex = m;
                h = q;
            }
        }
    }
    // Signed distances from the edge lines (polygons only: rods have no outward normal).
    let polygon = v.len() > 2;
    let (mut smax, mut emax) = (f64::NEG_INFINITY, usize::MAX);
    if polygon {
        for (e, &a) in v.iter().enumerate().take(n_edges) {
            let en = edge_normal(b, e);
            if en == Vector2::zeros() {
                continue;
            }
            let sd = (p - a).dot(&en);
            if emax == usize::MAX || sd > smax {
                smax = sd;
                emax = e;
            }
        }
    }
    if polygon && emax != usize::MAX {
        if smax > dcut {
            return Nearest {
                point: p,
                normal: edge_normal(b, emax),
                dist: smax,
                vertex: None,
            };
        }
        if smax < 0.0 {
            let en = edge_normal(b, emax);
            return Nearest {
                point: p - en * smax,
                normal: en,
                dist: smax,
                vertex: None,
            };
        }
    }
    // The nearest point over the edges p is in front of (for a convex polygon: the nearest
    // edge, or both edges at the nearest vertex); every edge of a rod.
    let mut vertex = (n_edges == 0).then_some(nearest_vertex);
    let mut edge = usize::MAX;
    let mut first = true;
    for e in 0..n_edges {
        let (i1, i2) = (e, (e + 1) % v.len());
        let a = v[i1];
        let u = p - a;
        if polygon && u.dot(&edge_normal(b, e)) < 0.0 {
            continue;
        }
        let w = v[i2] - a;
        let vsq = w.norm_squared();
        let t = if vsq > 0.0 { u.dot(&w) / vsq } else { 0.0 };
        let (q, qv) = if t <= 0.0 {
            (a, Some(i1))
        } else if t >= 1.0 {
            (v[i2], Some(i2))
        } else {
            (a + w * t, None)
        };
        let d2 = (p - q).norm_squared();
        if first || d2 < dmin {
            first = false;
            dmin = d2;
            vertex = qv;
            edge = e;
            h = q;
        }
    }
    let d = dmin.sqrt();
    let normal = if edge_normals && vertex.is_none() && edge != usize::MAX {
        interior_normal(b, edge, p - h, toward)
    } else if d > 0.0 {
        (p - h) / d
    } else {
        on_core_normal(b, emax, toward)
    };
    Nearest {
        point: h,
        normal,
        dist: d,
        vertex,
    }
}

/// The normal of a point in front of edge `e`'s interior (offset `off` = p − h): the edge's
/// outward normal, or for a rod the perpendicular on p's side (`toward` if p is on the rod).
fn interior_normal(
    b: &PairBody,
    e: usize,
    off: Vector2<f64>,
    toward: Vector2<f64>,
) -> Vector2<f64> {
    if b.verts.len() > 2 {
        return edge_normal(b, e);
    }
    let side = Vector2::new(-b.edges[e].dir.y, b.edges[e].dir.x);
    let s = side.dot(&off);
    let s = if s != 0.0 { s } else { side.dot(&toward) };
    if s < 0.0 {
        -side
    } else {
        side
    }
}

/// The documented normal where p lies exactly on the core (LAMMPS aborts there).
fn on_core_normal(b: &PairBody, emax: usize, toward: Vector2<f64>) -> Vector2<f64> {
    let unit = |w: Vector2<f64>| {
        let l = w.norm();
        (l > 0.0).then(|| w / l)
    };
    match b.verts.len() {
        1 => unit(toward).unwrap_or_else(|| Vector2::new(1.0, 0.0)),
        2 => {
            let side = Vector2::new(-b.edges[0].dir.y, b.edges[0].dir.x);
            let side = if side.dot(&toward) < 0.0 { -side } else { side };
            unit(side)
                .or_else(|| unit(toward))
                .unwrap_or_else(|| Vector2::new(1.0, 0.0))
        }
        _ if emax != usize::MAX => edge_normal(b, emax),
        _ => unit(toward).unwrap_or_else(|| Vector2::new(1.0, 0.0)),
    }
}
