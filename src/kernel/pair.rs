//! One pair of bodies as the pair routines of every law see it.

use nalgebra::Vector2;

use super::contact::EdgeGeom;
use super::law;

/// One body of a pair, as the pair routine sees it.
#[derive(Debug, Clone, Copy)]
pub struct PairBody<'a> {
    /// Body index (LAMMPS tag order: a lower index is a lower tag).
    pub index: usize,
    /// Centre of mass.
    pub center: Vector2<f64>,
    /// Space-frame vertex positions.
    pub verts: &'a [Vector2<f64>],
    /// Edge geometry, one per edge (edge e joins vertices e and e + 1 mod n).
    pub edges: &'a [EdgeGeom],
    /// Rounded radius.
    pub rr: f64,
    /// Enclosing radius (LAMMPS `er`).
    pub er: f64,
    /// Centre velocity.
    pub velocity: Vector2<f64>,
    /// Angular velocity.
    pub omega: f64,
}

impl PairBody<'_> {
    /// LAMMPS `radius`: the centre-based reach (enclosing + rounded; rounded for a disk).
    pub fn bounding(&self) -> f64 {
        if self.is_disk() {
            self.rr
        } else {
            self.er + self.rr
        }
    }

    /// True for a disk (one vertex).
    pub fn is_disk(&self) -> bool {
        self.verts.len() == 1
    }
    /// Number of edges (0, 1 or n).
    pub fn num_edges(&self) -> usize {
        super::shape::edge_count(self.verts.len())
    }
    /// True if the two bodies' centerline hulls are more than `clearance` apart along the
    /// line of centres (`r` = centre distance): then no vertex of either body comes within
    /// `clearance` of the other, and every law's pair routine would find nothing.
    ///
    /// A separating-axis test on one axis, with a slack far above the rounding of the dot
    /// products, so it only ever answers true where the exhaustive search finds no feature.
    #[inline]
    pub fn separated_from(&self, other: &PairBody, r: f64, clearance: f64) -> bool {
        let n = other.center - self.center;
        if r.is_nan() || r <= 0.0 {
            return false;
        }
        let mut max_self = f64::NEG_INFINITY;
        for p in self.verts {
            max_self = max_self.max(n.dot(&(p - self.center)));
        }
        let mut min_other = f64::INFINITY;
        for q in other.verts {
            min_other = min_other.min(n.dot(&(q - self.center)));
        }
        let extent = r + self.bounding() + other.bounding() + clearance;
        min_other - max_self > r * (clearance + 1e-9 * extent)
    }

    /// End points of edge `e`.
    pub fn edge(&self, e: usize) -> (Vector2<f64>, Vector2<f64>) {
        (self.verts[e], self.verts[(e + 1) % self.verts.len()])
    }
}

/// Forces, torques and energy of one pair evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairResult {
    /// Force on body i.
    pub force_i: Vector2<f64>,
    /// Torque on body i.
    pub torque_i: f64,
    /// Force on body j.
    pub force_j: Vector2<f64>,
    /// Torque on body j.
    pub torque_j: f64,
    /// Pair energy as LAMMPS tallies it.
    pub energy: f64,
}

impl PairResult {
    /// The same result seen from the other side (body i and body j exchanged).
    pub fn swapped(self) -> Self {
        Self {
            force_i: self.force_j,
            torque_i: self.torque_j,
            force_j: self.force_i,
            torque_j: self.torque_i,
            energy: self.energy,
        }
    }

    /// Adds force `f` at lever `lever` to body i (`on_i`) or j.
    pub fn add(&mut self, on_i: bool, f: Vector2<f64>, lever: Vector2<f64>) {
        if on_i {
            self.force_i += f;
            self.torque_i += law::cross(lever, f);
        } else {
            self.force_j += f;
            self.torque_j += law::cross(lever, f);
        }
    }
}
