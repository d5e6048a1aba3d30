//! Memory layout of the force stage: the spatial reordering of the per-body data and the
//! per-evaluation transform of reference vertices into space-frame vertices and edges.

use nalgebra::Vector2;

use super::ForceField;
use crate::kernel::body::{Pose, Twist};
use crate::kernel::contact::EdgeGeom;

/// When a force field lays its per-body data out in a spatial memory order. Pair roles, the
/// per-body sums and every output stay by body index; only the memory order and the order in
/// which pairs are visited change (results then differ from the input order's in the last
/// bits of the sums, and are bitwise the same for any thread count).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reorder {
    /// Keep the input order.
    Never,
    /// At a Verlet rebuild, sort by grid cell when interacting bodies lie far apart in
    /// memory: from 1,024 bodies, when the mean index gap of the pairs exceeds 8·√n + 64
    /// (a row-major grid has about √n; a shuffled one n/3).
    #[default]
    Auto,
    /// Sort by grid cell at every Verlet rebuild.
    Always,
}

/// Reused buffers of [`ForceField::apply_reorder`].
#[derive(Debug, Clone, Default)]
pub(super) struct ReorderScratch {
    pub(super) order: Vec<u32>,
    pub(super) types: Vec<u32>,
    pub(super) starts: Vec<u32>,
    pub(super) bodies: Vec<u32>,
    f64s: Vec<f64>,
    v2s: Vec<Vector2<f64>>,
}

/// Space-frame vertices and edges of a block of memory slots.
pub(super) struct TransformBlock<'a> {
    /// Vertex offsets of the block's slots and the end (global offsets).
    pub(super) vertex_start: &'a [u32],
    pub(super) reference: &'a [Vector2<f64>],
    pub(super) world: &'a mut [Vector2<f64>],
    pub(super) edges: &'a mut [EdgeGeom],
    /// Poses of all bodies, by body index.
    pub(super) poses: &'a [Pose],
    /// Velocities of all bodies, by body index.
    pub(super) twists: &'a [Twist],
    /// Body of each slot of the block (empty: slot = body index).
    pub(super) body_of: &'a [u32],
    /// Velocities copied into slot order (empty when slot = body index).
    pub(super) slot_twists: &'a mut [Twist],
    pub(super) centers: &'a mut [Vector2<f64>],
    /// Verlet anchors of the block's slots (empty when a rebuild is due anyway).
    pub(super) anchors: &'a [Vector2<f64>],
    /// Squared displacement from the anchor beyond which the list is rebuilt.
    limit2: f64,
    /// Set when some body moved beyond the limit (or is NaN).
    pub(super) moved: &'a std::sync::atomic::AtomicBool,
}

impl crate::kernel::par::Split for TransformBlock<'_> {
    fn bodies(&self) -> usize {
        self.centers.len()
    }
    fn split(self, mid: usize) -> (Self, Self) {
        use crate::kernel::par::{cut, cut_ref};
        let v = (self.vertex_start[mid] - self.vertex_start[0]) as usize;
        let (r0, r1) = self.reference.split_at(v);
        let (w0, w1) = self.world.split_at_mut(v);
        let (e0, e1) = self.edges.split_at_mut(v);
        let (b0, b1) = cut_ref(self.body_of, mid);
        let (t0, t1) = cut(self.slot_twists, mid);
        let (c0, c1) = self.centers.split_at_mut(mid);
        let (a0, a1) = cut_ref(self.anchors, mid);
        (
            Self {
                vertex_start: &self.vertex_start[..=mid],
                reference: r0,
                world: w0,
                edges: e0,
                poses: self.poses,
                twists: self.twists,
                body_of: b0,
                slot_twists: t0,
                centers: c0,
                anchors: a0,
                limit2: self.limit2,
                moved: self.moved,
            },
            Self {
                vertex_start: &self.vertex_start[mid..],
                reference: r1,
                world: w1,
                edges: e1,
                poses: self.poses,
                twists: self.twists,
                body_of: b1,
                slot_twists: t1,
                centers: c1,
                anchors: a1,
                limit2: self.limit2,
                moved: self.moved,
            },
        )
    }
}

impl TransformBlock<'_> {
    /// `first`: the block's first slot.
    pub(super) fn run(self, first: usize) {
        let base = self.vertex_start[0] as usize;
        let body = |k: usize| match self.body_of.get(k) {
            Some(&b) => b as usize,
            None => first + k,
        };
        for k in 0..self.centers.len() {
            let b = body(k);
            let pose = &self.poses[b];
            if let Some(t) = self.slot_twists.get_mut(k) {
                *t = self.twists[b];
            }
            self.centers[k] = pose.center;
            let (c, s) = (pose.rot.x, pose.rot.y);
            let range =
                self.vertex_start[k] as usize - base..self.vertex_start[k + 1] as usize - base;
            let verts = &mut self.world[range.clone()];
            for (w, r) in verts.iter_mut().zip(&self.reference[range.clone()]) {
                let d = Vector2::new(c * r.x - s * r.y, s * r.x + c * r.y);
                *w = pose.center + d;
            }
            // Edge k of the body joins its vertices k and k + 1 (mod n): 0, 1 or n edges.
            let nv = verts.len();
            for e in 0..crate::kernel::shape::edge_count(nv) {
                self.edges[range.start + e] = EdgeGeom::new(verts[e], verts[(e + 1) % nv]);
            }
        }
        // The Verlet displacement check rides along (each thread checks its own slots).
        let moved = self.anchors.iter().zip(self.centers.iter()).any(|(a, c)| {
            let d2 = (c - a).norm_squared();
            d2.is_nan() || d2 > self.limit2
        });
        if moved {
            self.moved.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }
}

impl ForceField {
    /// Space-frame vertices, edges and centres of every slot (and the slot-order velocities
    /// when reordered); returns whether some body moved beyond the Verlet limit.
    pub(super) fn transform(
        &mut self,
        pool: Option<&crate::kernel::par::Pool>,
        poses: &[Pose],
        twists: &[Twist],
    ) -> bool {
        let n = poses.len();
        self.centers.resize(n, Vector2::zeros());
        let permuted = self.is_reordered();
        if permuted {
            self.slot_twists.resize(n, Twist::default());
        }
        let nv = self.vertex_start[n] as usize;
        let moved = std::sync::atomic::AtomicBool::new(false);
        let anchors = self.neighbors.anchors();
        let block = TransformBlock {
            vertex_start: &self.vertex_start[..=n],
            reference: &self.reference[..nv],
            world: &mut self.world[..nv],
            edges: &mut self.edges[..nv],
            poses,
            twists,
            body_of: &self.body_of,
            slot_twists: if permuted {
                &mut self.slot_twists[..n]
            } else {
                &mut []
            },
            centers: &mut self.centers[..n],
            anchors: if anchors.len() == n { anchors } else { &[] },
            limit2: self.neighbors.rebuild_limit2(),
            moved: &moved,
        };
        crate::kernel::par::for_blocks(pool, block, &|first, b| b.run(first));
        moved.into_inner()
    }

    /// Whether to sort the slots by grid cell now (right after a Verlet build).
    pub(super) fn should_reorder(&self) -> bool {
        let n = self.len();
        if self.neighbors.periodic().is_some() {
            // Image pairs take their roles from body indices; the input order keeps them.
            return false;
        }
        match self.reorder {
            Reorder::Never => false,
            Reorder::Always => n > 1,
            Reorder::Auto => {
                n >= 1024 && self.neighbors.mean_index_gap() > 8.0 * (n as f64).sqrt() + 64.0
            }
        }
    }

    /// Lays the per-slot data out in the Verlet list's cell order (in reused buffers: no
    /// allocation once they have grown).
    pub(super) fn apply_reorder(&mut self) {
        let mut order = std::mem::take(&mut self.reorder_scratch.order);
        order.clear();
        order.extend_from_slice(self.neighbors.cell_order());
        self.permute_slots(&order);
        self.reorder_scratch.order = order;
    }

    /// Lays the per-slot data out so that the new slot k holds what slot `order[k]` held
    /// (`order` a permutation of the slots; anything else is ignored).
    pub(super) fn permute_slots(&mut self, order: &[u32]) {
        let n = self.len();
        if order.len() != n {
            return;
        }
        let sc = &mut self.reorder_scratch;
        fn permute<T: Copy>(v: &mut Vec<T>, scratch: &mut Vec<T>, order: &[u32]) {
            scratch.clear();
            scratch.extend(order.iter().map(|&s| v[s as usize]));
            std::mem::swap(v, scratch);
        }
        permute(&mut self.rounded, &mut sc.f64s, order);
        permute(&mut self.enclosing, &mut sc.f64s, order);
        permute(&mut self.bound, &mut sc.f64s, order);
        permute(&mut self.reach, &mut sc.f64s, order);
        permute(&mut self.body_type, &mut sc.types, order);
        sc.v2s.clear();
        sc.starts.clear();
        sc.starts.push(0);
        for &s in order {
            let s = s as usize;
            let range = self.vertex_start[s] as usize..self.vertex_start[s + 1] as usize;
            sc.v2s.extend_from_slice(&self.reference[range]);
            sc.starts.push(sc.v2s.len() as u32);
        }
        std::mem::swap(&mut self.reference, &mut sc.v2s);
        std::mem::swap(&mut self.vertex_start, &mut sc.starts);
        // The new slot k holds the body of old slot order[k].
        sc.bodies.clear();
        let old = &self.body_of;
        sc.bodies
            .extend(order.iter().map(|&s| old.get(s as usize).map_or(s, |&b| b)));
        if sc.bodies.iter().enumerate().all(|(k, &b)| b as usize == k) {
            self.body_of.clear();
            self.slot_of.clear();
        } else {
            std::mem::swap(&mut self.body_of, &mut sc.bodies);
            self.slot_of.clear();
            self.slot_of.resize(n, 0);
            for (s, &b) in self.body_of.iter().enumerate() {
                self.slot_of[b as usize] = s as u32;
            }
        }
    }

    /// Copies the per-slot sums into the outputs by body index.
    pub(super) fn scatter_sums(&mut self) {
        let (s, f) = (&mut self.sums, &mut self.forces);
        f.energy = s.energy;
        std::mem::swap(&mut f.contacts, &mut s.contacts);
        s.contacts.clear();
        fn scatter<T: Copy + Default>(from: &[T], to: &mut Vec<T>, body_of: &[u32]) {
            to.clear();
            to.resize(from.len(), T::default());
            for (v, &b) in from.iter().zip(body_of) {
                to[b as usize] = *v;
            }
        }
        let b = &self.body_of;
        scatter(&s.force, &mut f.force, b);
        scatter(&s.torque, &mut f.torque, b);
        scatter(&s.ja_force, &mut f.ja_force, b);
        scatter(&s.ja_torque, &mut f.ja_torque, b);
        scatter(&s.diss_force, &mut f.diss_force, b);
        scatter(&s.diss_torque, &mut f.diss_torque, b);
    }
}
