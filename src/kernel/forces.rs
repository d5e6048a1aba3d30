//! All pairs of a state: per-body force and torque sums, total energy, contact list.

use nalgebra::Vector2;

use super::body::{rotate_vertex, Body, Pose, Twist};
use super::contact::ContactRecord;
use super::contact::{ContactKind, EdgeGeom};
use super::fraige::{self, AppliedContact, FraigeScratch, HistoryParams, HistoryStore, PairWork};
use super::lammps2025::{self, PairBody, PairResult, PairScratch};
use super::neighbor::VerletList;
use super::params::{CoeffTable, FrictionHistory, Model, PairStyle};

/// Output of one force evaluation, bodies in input order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Forces {
    /// Force on each body.
    pub force: Vec<Vector2<f64>>,
    /// Torque on each body (about its centre, +z).
    pub torque: Vec<f64>,
    /// Total pair energy (LAMMPS `compute pe` of the pair style).
    pub energy: f64,
    /// Every interaction, when contact recording is on.
    pub contacts: Vec<ContactRecord>,
    /// Non-conservative force of the j_a excess on each body (corrected law only).
    pub ja_force: Vec<Vector2<f64>>,
    /// Torque of the j_a excess on each body.
    pub ja_torque: Vec<f64>,
    /// Damping and friction force on each body (corrected law only).
    pub diss_force: Vec<Vector2<f64>>,
    /// Damping and friction torque on each body.
    pub diss_torque: Vec<f64>,
}

impl Forces {
    /// The per-body sums as one bundle of slices.
    fn sums(&mut self) -> BodySums<'_> {
        BodySums {
            force: &mut self.force,
            torque: &mut self.torque,
            ja_force: &mut self.ja_force,
            ja_torque: &mut self.ja_torque,
            diss_force: &mut self.diss_force,
            diss_torque: &mut self.diss_torque,
        }
    }

    /// Heap bytes held (the per-body arrays and the contact list).
    fn heap_bytes(&self) -> usize {
        use super::par::heap_bytes as h;
        h(&self.force)
            + h(&self.torque)
            + h(&self.contacts)
            + h(&self.ja_force)
            + h(&self.ja_torque)
            + h(&self.diss_force)
            + h(&self.diss_torque)
    }
}

/// Work of the non-conservative forces of the corrected law, integrated as LAMMPS does:
/// w += ½·dt·(F(n) + F(n+1))·v(n+½) (torques with ω), so that KE + PE − w_ja − w_diss is
/// conserved. Feed it every force evaluation after the first with the half-step velocities
/// the evaluation used.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WorkTally {
    /// Work of the j_a excess of the cohesive force.
    pub w_ja: f64,
    /// Work of damping and friction.
    pub w_diss: f64,
    prev: Vec<[f64; 6]>,
}

impl WorkTally {
    /// Heap bytes held.
    pub fn memory_bytes(&self) -> usize {
        super::par::heap_bytes(&self.prev)
    }

    /// Remembers the non-conservative loads of an evaluation without adding work (the start).
    pub fn start(&mut self, forces: &Forces) {
        self.prev.clear();
        self.prev
            .extend((0..forces.force.len()).map(|k| nc_loads(forces, k)));
    }

    /// Adds the work over one step of `dt` ending at the evaluation `forces`, made with the
    /// half-step velocities `twists`; bodies for which `mobile(k)` is false do no work.
    pub fn advance(
        &mut self,
        forces: &Forces,
        twists: &[Twist],
        dt: f64,
        mobile: impl Fn(usize) -> bool,
    ) {
        let n = forces.force.len();
        if forces.ja_force.is_empty() && forces.diss_force.is_empty() {
            // A law without non-conservative tallies (the 2025 law): no work, nothing to keep.
            self.prev.clear();
            return;
        }
        self.prev.resize(n, [0.0; 6]);
        for (k, t) in twists.iter().enumerate().take(n) {
            let now = nc_loads(forces, k);
            if mobile(k) {
                let b = self.prev[k];
                let rate = |o: usize| {
                    (b[o] + now[o]) * t.velocity.x
                        + (b[o + 1] + now[o + 1]) * t.velocity.y
                        + (b[o + 2] + now[o + 2]) * t.omega
                };
                self.w_ja += 0.5 * dt * rate(0);
                self.w_diss += 0.5 * dt * rate(3);
            }
            self.prev[k] = now;
        }
    }
}

fn nc_loads(f: &Forces, k: usize) -> [f64; 6] {
    match (f.ja_force.get(k), f.diss_force.get(k)) {
        (Some(ja), Some(d)) => [ja.x, ja.y, f.ja_torque[k], d.x, d.y, f.diss_torque[k]],
        _ => [0.0; 6],
    }
}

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

/// The force stage of the kernel: static body data in flat arrays, a Verlet list and the
/// scratch of the pair loop, all reused from one evaluation to the next.
///
/// Bodies are given once with their *reference* angles; poses then rotate that layout.
/// Internally the per-body data sits in memory slots (the input order, or a spatial order,
/// see [`Reorder`]); every input and output is by body index.
///
/// On one thread each pair is added into the per-body sums as it is evaluated. On a pool
/// (see [`Self::set_threads`]) the pair list is cut into parts that own the bodies of their
/// rows: a part adds its pairs straight into the bodies whose pairs it holds all of, and the
/// few bodies on a cut sum their per-pair results in pair order afterwards; when too many
/// bodies would sit on cuts (a scattered memory order), every body sums its pairs that way
/// (a gather through an incidence list). Either way the sums are bitwise those of one
/// thread.
#[derive(Debug, Clone)]
pub struct ForceField {
    /// Force law.
    pub model: Model,
    /// Global pair-style parameters.
    pub style: PairStyle,
    /// Per type pair coefficients.
    pub coeffs: CoeffTable,
    /// Whether [`Forces::contacts`] is filled.
    pub record_contacts: bool,
    /// Friction history (corrected law only); `None` = viscous Coulomb friction.
    pub history: Option<FrictionHistory>,
    /// Time step by which history springs advance per evaluation (set by the integrator;
    /// 0 means springs do not stretch, e.g. a one-off evaluation).
    pub history_dt: f64,
    /// Spatial reordering of the per-body data.
    pub reorder: Reorder,
    /// Body of each memory slot (empty: slot = body index).
    body_of: Vec<u32>,
    /// Memory slot of each body (empty: slot = body index).
    slot_of: Vec<u32>,
    slot_twists: Vec<Twist>,
    /// Per-slot sums, scattered into `forces` by body index when reordered.
    sums: Forces,
    reorder_scratch: ReorderScratch,
    rounded: Vec<f64>,
    enclosing: Vec<f64>,
    /// The laws' centre-based reach (`PairBody::bounding`), for the skip rule.
    bound: Vec<f64>,
    reach: Vec<f64>,
    body_type: Vec<u32>,
    vertex_start: Vec<u32>,
    reference: Vec<Vector2<f64>>,
    // per-evaluation scratch
    world: Vec<Vector2<f64>>,
    edges: Vec<EdgeGeom>,
    centers: Vec<Vector2<f64>>,
    neighbors: VerletList,
    pair_evaluations: u64,
    springs: HistoryStore,
    incidence: Incidence,
    owner: OwnerSplit,
    results: Vec<PairResult>,
    work: Vec<PairWork>,
    chunks: Vec<Chunk>,
    threads: usize,
    #[cfg(feature = "parallel")]
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    forces: Forces,
}

/// For each body, the pairs it belongs to in pair order (index << 1 | 1 if it is the pair's j),
/// rebuilt with the Verlet list: the parallel reduction gathers through it.
#[derive(Debug, Clone, Default)]
struct Incidence {
    /// Verlet build this was made for.
    build: u64,
    start: Vec<u32>,
    entries: Vec<u32>,
}

impl Incidence {
    fn rebuild(&mut self, pairs: &[(u32, u32)], n: usize, build: u64) {
        self.build = build;
        pair_entries(pairs, n, |_| true, &mut self.start, &mut self.entries);
    }
}

/// For each body that `keep`s, its pairs in pair order (pair index << 1 | 1 where the body
/// is the pair's j), as offsets `start` (n + 1, by body) into `entries`; the other bodies get
/// none. Both buffers are reused.
fn pair_entries(
    pairs: &[(u32, u32)],
    n: usize,
    keep: impl Fn(usize) -> bool,
    start: &mut Vec<u32>,
    entries: &mut Vec<u32>,
) {
    start.clear();
    start.resize(n + 1, 0);
    for &(i, j) in pairs {
        for b in [i as usize, j as usize] {
            if keep(b) {
                start[b + 1] += 1;
            }
        }
    }
    for k in 0..n {
        start[k + 1] += start[k];
    }
    entries.clear();
    entries.resize(start[n] as usize, 0);
    // Filling in pair order keeps each body's entries in pair order; `start[b]` serves as
    // body b's fill cursor and ends at the start of body b + 1.
    for (p, &(i, j)) in pairs.iter().enumerate() {
        let p = (p as u32) << 1;
        for (b, side) in [(i as usize, 0), (j as usize, 1)] {
            if keep(b) {
                entries[start[b] as usize] = p | side;
                start[b] += 1;
            }
        }
    }
    start.rotate_right(1);
    start[0] = 0;
}

/// The pair loop cut into contiguous runs of chunks ("parts", a few per thread, handed by
/// rayon to whichever thread is free), rebuilt with the Verlet list. Part t also owns the
/// bodies `body_start[t]..body_start[t + 1]`; a body whose pairs all lie in its owner's part
/// is *interior*: that part adds its pairs straight into its sums, in pair order, as one
/// thread would. The other bodies (on a cut, or touching far parts, such as walls) are
/// *boundary* bodies: their pairs leave per-pair results, which are summed in pair order
/// after the loop. Either way the sums are bitwise those of one thread.
#[derive(Debug, Clone, Default)]
struct OwnerSplit {
    /// Verlet build and part count this was made for.
    build: u64,
    parts: usize,
    /// Pair offsets of the parts (multiples of [`CHUNK`], then the pair count).
    pair_start: Vec<usize>,
    /// Body offsets of the parts.
    body_start: Vec<usize>,
    /// Per body: 1 for a boundary body.
    boundary: Vec<u8>,
    /// The boundary bodies, ascending, and their pairs in pair order (as in [`Incidence`]).
    gather_bodies: Vec<u32>,
    gather_start: Vec<u32>,
    gather_entries: Vec<u32>,
}

impl OwnerSplit {
    fn rebuild(&mut self, pairs: &[(u32, u32)], n: usize, parts: usize, build: u64) {
        self.build = build;
        self.parts = parts;
        let nchunks = pairs.len().div_ceil(CHUNK);
        self.pair_start.clear();
        self.pair_start
            .extend((0..=parts).map(|t| (nchunks * t / parts * CHUNK).min(pairs.len())));
        // Pairs are sorted by their first body: each part starts at its first pair's row.
        self.body_start.clear();
        self.body_start.push(0);
        for t in 1..parts {
            let p = self.pair_start[t];
            let b = pairs.get(p).map_or(n, |&(i, _)| i as usize);
            let prev = self.body_start[t - 1];
            self.body_start.push(b.max(prev));
        }
        self.body_start.push(n);
        self.boundary.clear();
        self.boundary.resize(n, 0);
        for t in 0..parts {
            let own = self.body_start[t]..self.body_start[t + 1];
            for &(i, j) in &pairs[self.pair_start[t]..self.pair_start[t + 1]] {
                for b in [i as usize, j as usize] {
                    if !own.contains(&b) {
                        self.boundary[b] = 1;
                    }
                }
            }
        }
        self.gather_bodies.clear();
        self.gather_bodies
            .extend((0..n).filter(|&b| self.boundary[b] != 0).map(|b| b as u32));
        // Interior bodies get no entries.
        let boundary = &self.boundary;
        pair_entries(
            pairs,
            n,
            |b| boundary[b] != 0,
            &mut self.gather_start,
            &mut self.gather_entries,
        );
    }

    /// Heap bytes held.
    fn heap_bytes(&self) -> usize {
        use super::par::heap_bytes as h;
        h(&self.pair_start)
            + h(&self.body_start)
            + h(&self.boundary)
            + h(&self.gather_bodies)
            + h(&self.gather_start)
            + h(&self.gather_entries)
    }

    /// Whether the split pays: few enough boundary bodies to gather on one thread.
    fn pays(&self, n: usize) -> bool {
        self.gather_bodies.len() * 8 <= n
    }
}

/// Reused buffers of [`ForceField::apply_reorder`].
#[derive(Debug, Clone, Default)]
struct ReorderScratch {
    order: Vec<u32>,
    types: Vec<u32>,
    starts: Vec<u32>,
    bodies: Vec<u32>,
    f64s: Vec<f64>,
    v2s: Vec<Vector2<f64>>,
}

/// Space-frame vertices and edges of a block of memory slots.
struct TransformBlock<'a> {
    /// Vertex offsets of the block's slots and the end (global offsets).
    vertex_start: &'a [u32],
    reference: &'a [Vector2<f64>],
    world: &'a mut [Vector2<f64>],
    edges: &'a mut [EdgeGeom],
    /// Poses of all bodies, by body index.
    poses: &'a [Pose],
    /// Velocities of all bodies, by body index.
    twists: &'a [Twist],
    /// Body of each slot of the block (empty: slot = body index).
    body_of: &'a [u32],
    /// Velocities copied into slot order (empty when slot = body index).
    slot_twists: &'a mut [Twist],
    centers: &'a mut [Vector2<f64>],
    /// Verlet anchors of the block's slots (empty when a rebuild is due anyway).
    anchors: &'a [Vector2<f64>],
    /// Squared displacement from the anchor beyond which the list is rebuilt.
    limit2: f64,
    /// Set when some body moved beyond the limit (or is NaN).
    moved: &'a std::sync::atomic::AtomicBool,
}

impl super::par::Split for TransformBlock<'_> {
    fn bodies(&self) -> usize {
        self.centers.len()
    }
    fn split(self, mid: usize) -> (Self, Self) {
        use super::par::{cut, cut_ref};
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
    fn run(self, first: usize) {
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
            for e in 0..super::shape::edge_count(nv) {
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

/// Per-body sums of a block of bodies (pair forces and torques, and the corrected law's
/// tallies, empty for the 2025 law): added into pair by pair, or gathered from per-pair
/// results.
struct BodySums<'a> {
    force: &'a mut [Vector2<f64>],
    torque: &'a mut [f64],
    ja_force: &'a mut [Vector2<f64>],
    ja_torque: &'a mut [f64],
    diss_force: &'a mut [Vector2<f64>],
    diss_torque: &'a mut [f64],
}

super::par::split_fields!(
    BodySums,
    force,
    [force, torque, ja_force, ja_torque, diss_force, diss_torque]
);

impl BodySums<'_> {
    /// Every body of the block sums its pairs' results in pair order; `first`: the block's
    /// first body, `start`: the incidence offsets of all bodies.
    fn gather(
        self,
        first: usize,
        start: &[u32],
        entries: &[u32],
        results: &[PairResult],
        work: &[PairWork],
    ) {
        let mut s = self;
        for k in 0..s.force.len() {
            let b = first + k;
            let mine = &entries[start[b] as usize..start[b + 1] as usize];
            s.set(k, sum_entries(mine, results, work));
        }
    }

    /// Adds one side of a pair's contribution into body `x` of the block: the pair's i side
    /// if `on_i`, else its j side (the tallies only where they are kept).
    #[inline]
    fn add(&mut self, x: usize, on_i: bool, o: &PairOut) {
        let (r, w) = (&o.r, &o.work);
        let fraige = !self.ja_force.is_empty();
        if on_i {
            self.force[x] += r.force_i;
            self.torque[x] += r.torque_i;
            if fraige {
                self.ja_force[x] += w.ja_force_i;
                self.ja_torque[x] += w.ja_torque_i;
                self.diss_force[x] += w.diss_force_i;
                self.diss_torque[x] += w.diss_torque_i;
            }
        } else {
            self.force[x] += r.force_j;
            self.torque[x] += r.torque_j;
            if fraige {
                self.ja_force[x] -= w.ja_force_i;
                self.ja_torque[x] += w.ja_torque_j;
                self.diss_force[x] -= w.diss_force_i;
                self.diss_torque[x] += w.diss_torque_j;
            }
        }
    }

    /// Stores the sums of body `k` of the block (the tallies only where they are kept).
    #[inline]
    fn set(&mut self, k: usize, (forces, torques): ([Vector2<f64>; 3], [f64; 3])) {
        self.force[k] = forces[0];
        self.torque[k] = torques[0];
        if !self.ja_force.is_empty() {
            self.ja_force[k] = forces[1];
            self.ja_torque[k] = torques[1];
            self.diss_force[k] = forces[2];
            self.diss_torque[k] = torques[2];
        }
    }
}

/// One body's sums over its pair entries (pair index << 1 | 1 where the body is the pair's
/// j), in entry order: force and torque, then (with `work`, the corrected law) the j_a and
/// the dissipation tallies, as `[sum, ja, diss]`.
#[inline]
fn sum_entries(
    mine: &[u32],
    results: &[PairResult],
    work: &[PairWork],
) -> ([Vector2<f64>; 3], [f64; 3]) {
    let (mut f, mut t) = ([Vector2::zeros(); 3], [0.0; 3]);
    for &e in mine {
        let (p, is_j) = ((e >> 1) as usize, e & 1 == 1);
        let r = &results[p];
        if is_j {
            f[0] += r.force_j;
            t[0] += r.torque_j;
        } else {
            f[0] += r.force_i;
            t[0] += r.torque_i;
        }
    }
    if !work.is_empty() {
        for &e in mine {
            let (p, is_j) = ((e >> 1) as usize, e & 1 == 1);
            let w = &work[p];
            if is_j {
                f[1] -= w.ja_force_i;
                t[1] += w.ja_torque_j;
                f[2] -= w.diss_force_i;
                t[2] += w.diss_torque_j;
            } else {
                f[1] += w.ja_force_i;
                t[1] += w.ja_torque_i;
                f[2] += w.diss_force_i;
                t[2] += w.diss_torque_i;
            }
        }
    }
    (f, t)
}

/// Pairs per work unit of the pair loop: large enough to amortise scheduling, small enough
/// to balance two threads on a few thousand bodies.
const CHUNK: usize = 512;

/// Parts of an [`OwnerSplit`] per thread.
const PARTS_PER_THREAD: usize = 4;

/// What one pair evaluation contributes (the work tallies only for the corrected law).
#[derive(Debug, Clone, Copy, Default)]
struct PairOut {
    r: PairResult,
    work: PairWork,
}

/// Scratch and outputs of one chunk of pairs, reused across evaluations. Aligned to its own
/// cache lines: threads write the lengths of these vectors for every pair.
#[derive(Debug, Clone, Default)]
#[repr(align(128))]
struct Chunk {
    /// Sum of the chunk's pair energies, in pair order.
    energy: f64,
    lammps: PairScratch,
    fraige: FraigeScratch,
    applied: Vec<AppliedContact>,
    contacts: Vec<ContactRecord>,
    springs: Vec<fraige::Spring>,
}

/// Read-only view of everything a pair evaluation needs.
struct PairContext<'a> {
    model: Model,
    style: &'a PairStyle,
    coeffs: &'a CoeffTable,
    history: Option<&'a FrictionHistory>,
    history_dt: f64,
    springs: &'a HistoryStore,
    record: bool,
    centers: &'a [Vector2<f64>],
    world: &'a [Vector2<f64>],
    edges: &'a [EdgeGeom],
    vertex_start: &'a [u32],
    rounded: &'a [f64],
    enclosing: &'a [f64],
    bound: &'a [f64],
    body_type: &'a [u32],
    /// Body of each slot (empty: slot = body index).
    body_of: &'a [u32],
    twists: &'a [Twist],
}

impl ForceField {
    /// A force field for `bodies`, whose vertices are laid out at `reference_theta` (one angle
    /// per body; poses rotate relative to it). `skin` is the Verlet skin.
    pub fn new(
        model: Model,
        style: PairStyle,
        coeffs: CoeffTable,
        bodies: &[Body],
        reference_theta: &[f64],
        skin: f64,
    ) -> Self {
        let mut ff = Self {
            model,
            style,
            coeffs,
            record_contacts: false,
            history: None,
            history_dt: 0.0,
            reorder: Reorder::default(),
            body_of: Vec::new(),
            slot_of: Vec::new(),
            slot_twists: Vec::new(),
            sums: Forces::default(),
            reorder_scratch: ReorderScratch::default(),
            springs: HistoryStore::default(),
            rounded: Vec::with_capacity(bodies.len()),
            enclosing: Vec::with_capacity(bodies.len()),
            bound: Vec::with_capacity(bodies.len()),
            reach: Vec::with_capacity(bodies.len()),
            body_type: Vec::with_capacity(bodies.len()),
            vertex_start: Vec::with_capacity(bodies.len() + 1),
            reference: Vec::new(),
            world: Vec::new(),
            edges: Vec::new(),
            centers: Vec::with_capacity(bodies.len()),
            neighbors: VerletList::new(skin),
            pair_evaluations: 0,
            incidence: Incidence::default(),
            owner: OwnerSplit::default(),
            results: Vec::new(),
            work: Vec::new(),
            chunks: Vec::new(),
            threads: 1,
            #[cfg(feature = "parallel")]
            pool: None,
            forces: Forces::default(),
        };
        ff.vertex_start.push(0);
        for (k, b) in bodies.iter().enumerate() {
            let theta = reference_theta.get(k).copied().unwrap_or(0.0);
            let s = &b.shape;
            ff.rounded.push(s.rounded_radius);
            ff.reach.push(s.bounding_radius());
            ff.body_type.push(b.body_type);
            ff.reference
                .extend(s.vertices.iter().map(|&v| rotate_vertex(v, theta)));
            // LAMMPS measures `er` on the data-file (reference) coordinates.
            let start = *ff.vertex_start.last().unwrap() as usize;
            let er = if s.is_disk() {
                s.rounded_radius
            } else {
                ff.reference[start..]
                    .iter()
                    .map(|v| v.norm())
                    .fold(0.0, f64::max)
            };
            ff.enclosing.push(er);
            ff.bound.push(if s.is_disk() {
                s.rounded_radius
            } else {
                er + s.rounded_radius
            });
            ff.vertex_start.push(ff.reference.len() as u32);
        }
        ff.world.resize(ff.reference.len(), Vector2::zeros());
        ff.edges.resize(ff.reference.len(), EdgeGeom::default());
        ff
    }

    /// Evaluates pairs on `threads` threads (1 = on the calling thread). Results are bitwise
    /// identical for every thread count. Scenes under 2,048 bodies always run on the calling
    /// thread (the hand-offs cost more than they save). Without the `parallel` feature this is
    /// a no-op. Each [`Self::compute`] from outside the pool hands the work to it and back,
    /// which costs tens of microseconds where waking a thread is slow (virtual machines):
    /// step many times through [`crate::kernel::Simulation::steps`], which hands over once.
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads.max(1);
        #[cfg(feature = "parallel")]
        {
            self.pool = if self.threads > 1 {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(self.threads)
                    .build()
                    .ok()
                    .map(std::sync::Arc::new)
            } else {
                None
            };
        }
    }

    /// The thread pool of the force stage, if it runs on more than one thread and the scene
    /// is large enough for the hand-offs between threads to pay (measured: a 1,000-body pile
    /// runs 25 % slower on two threads, a 2,000-body hopper 1.7x faster).
    pub(crate) fn pool(&self) -> Option<std::sync::Arc<super::par::Pool>> {
        #[cfg(feature = "parallel")]
        return self
            .pool
            .clone()
            .filter(|_| self.len() >= super::par::PARALLEL_MIN_BODIES);
        #[cfg(not(feature = "parallel"))]
        None
    }

    /// Heap bytes held by the force stage: body data, vertices, Verlet list, per-pair
    /// buffers, scratch, springs and the last forces.
    pub fn memory_bytes(&self) -> usize {
        use super::par::heap_bytes as h;
        let f = &self.forces;
        let chunks: usize = self
            .chunks
            .iter()
            .map(|c| {
                c.lammps.memory_bytes()
                    + c.fraige.memory_bytes()
                    + h(&c.applied)
                    + h(&c.contacts)
                    + h(&c.springs)
            })
            .sum();
        h(&self.rounded)
            + h(&self.enclosing)
            + h(&self.bound)
            + h(&self.reach)
            + h(&self.body_type)
            + h(&self.vertex_start)
            + h(&self.reference)
            + h(&self.world)
            + h(&self.edges)
            + h(&self.centers)
            + h(&self.body_of)
            + h(&self.slot_of)
            + h(&self.slot_twists)
            + self.sums.heap_bytes()
            + self.neighbors.memory_bytes()
            + self.springs.memory_bytes()
            + self.owner.heap_bytes()
            + h(&self.incidence.start)
            + h(&self.incidence.entries)
            + h(&self.results)
            + h(&self.work)
            + h(&self.chunks)
            + chunks
            + f.heap_bytes()
    }

    /// Number of threads of the pair loop.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.rounded.len()
    }

    /// True if there are no bodies.
    pub fn is_empty(&self) -> bool {
        self.rounded.is_empty()
    }

    /// The Verlet list (for inspection: builds, pairs of memory slots, see
    /// [`Self::body_of_slot`]).
    pub fn neighbors(&self) -> &VerletList {
        &self.neighbors
    }

    /// Space-frame vertex positions of body `k` from the last evaluation.
    pub fn world_vertices(&self, k: usize) -> &[Vector2<f64>] {
        let k = self.slot_of.get(k).map_or(k, |&s| s as usize);
        &self.world[self.vertex_start[k] as usize..self.vertex_start[k + 1] as usize]
    }

    /// The body in memory slot `s` (the Verlet list's pairs are slots; see [`Reorder`]).
    pub fn body_of_slot(&self, s: usize) -> usize {
        self.body_of.get(s).map_or(s, |&b| b as usize)
    }

    /// True if the per-body data is currently in a spatial order other than the input's.
    pub fn is_reordered(&self) -> bool {
        !self.body_of.is_empty()
    }

    /// Friction-history springs alive after the last evaluation.
    pub fn springs(&self) -> &HistoryStore {
        &self.springs
    }

    /// Forces of the last evaluation.
    pub fn forces(&self) -> &Forces {
        &self.forces
    }

    /// Computes all pair forces for the given poses and velocities (one each per body).
    pub fn compute(&mut self, poses: &[Pose], twists: &[Twist]) -> &Forces {
        let pool = self.pool();
        super::par::in_pool(pool.as_deref(), || self.compute_on_pool(poses, twists));
        &self.forces
    }

    /// Candidate pairs evaluated so far, summed over all evaluations (for throughput).
    pub fn pair_evaluations(&self) -> u64 {
        self.pair_evaluations
    }

    fn compute_on_pool(&mut self, poses: &[Pose], twists: &[Twist]) {
        self.compute_pairs(poses, twists);
        self.pair_evaluations += self.neighbors.pairs().len() as u64;
    }

    fn compute_pairs(&mut self, poses: &[Pose], twists: &[Twist]) {
        let n = self.len();
        debug_assert_eq!(poses.len(), n);
        debug_assert_eq!(twists.len(), n);
        let n = n.min(poses.len()).min(twists.len());
        let pool_handle = self.pool();
        let pool = pool_handle.as_deref();
        // §2.1: space-frame vertices once per evaluation, p = x + R·b.
        let moved = self.transform(pool, &poses[..n], &twists[..n]);
        let rebuilt = self.neighbors.update_checked(
            &self.centers,
            &self.reach[..n],
            self.style.cutoff,
            moved,
        );
        if rebuilt && self.should_reorder() {
            self.apply_reorder();
            self.transform(pool, &poses[..n], &twists[..n]);
            self.neighbors.invalidate();
            self.neighbors
                .update(&self.centers, &self.reach[..n], self.style.cutoff);
        }
        let permuted = self.is_reordered();
        let fraige = self.model == Model::Fraige;
        let pairs = self.neighbors.pairs();
        let nchunks = pairs.len().div_ceil(CHUNK);
        let parallel = pool.is_some() && nchunks > 1;
        let f = if permuted {
            &mut self.sums
        } else {
            &mut self.forces
        };
        // The parallel gather overwrites every sum; the sequential pass adds into zeros. The
        // tallies of the corrected law stay empty for the 2025 law.
        fn reset<T: Clone + Default>(v: &mut Vec<T>, len: usize, zero: bool) {
            if zero {
                v.clear();
            }
            v.resize(len, T::default());
        }
        let m = if fraige { n } else { 0 };
        reset(&mut f.force, n, !parallel);
        reset(&mut f.torque, n, !parallel);
        reset(&mut f.ja_force, m, !parallel);
        reset(&mut f.ja_torque, m, !parallel);
        reset(&mut f.diss_force, m, !parallel);
        reset(&mut f.diss_torque, m, !parallel);
        f.energy = 0.0;
        f.contacts.clear();
        let ctx = PairContext {
            model: self.model,
            style: &self.style,
            coeffs: &self.coeffs,
            history: self.history.as_ref(),
            history_dt: self.history_dt,
            springs: &self.springs,
            record: self.record_contacts,
            centers: &self.centers,
            world: &self.world,
            edges: &self.edges,
            vertex_start: &self.vertex_start,
            rounded: &self.rounded,
            enclosing: &self.enclosing,
            bound: &self.bound,
            body_type: &self.body_type,
            body_of: &self.body_of,
            twists: if permuted {
                &self.slot_twists[..n]
            } else {
                twists
            },
        };
        let used = if parallel { nchunks } else { 1 };
        if self.chunks.len() < used {
            self.chunks.resize_with(used, Chunk::default);
        }
        // A few parts per thread, so that rayon can balance them as the threads finish
        // (measured on 2 threads: one part per thread loses that and is no faster than the
        // gather; four per thread are 4-9 % faster than it).
        let parts = PARTS_PER_THREAD * super::par::threads_of(pool);
        let owned = parallel && nchunks >= 2 * parts && {
            let build = self.neighbors.builds();
            let o = &mut self.owner;
            if o.build != build || o.parts != parts || o.boundary.len() != n {
                o.rebuild(pairs, n, parts, build);
            }
            o.pays(n)
        };
        if parallel {
            // Every entry read is overwritten by its pair first, so the buffers are only
            // resized.
            self.results.resize(pairs.len(), PairResult::default());
            self.work
                .resize(if fraige { pairs.len() } else { 0 }, PairWork::default());
        }
        if owned {
            let split = &self.owner;
            let part = OwnedPart {
                first: 0,
                parts,
                pairs,
                results: &mut self.results,
                work: &mut self.work,
                chunks: &mut self.chunks[..nchunks],
                sums: f.sums(),
            };
            super::par::in_pool(pool, || part.run(&ctx, split));
            for c in &self.chunks[..nchunks] {
                f.energy += c.energy;
            }
            split.gather(f, &self.results, &self.work);
        } else if parallel {
            // Rebuilt with the Verlet list (a build changes the count).
            if self.incidence.build != self.neighbors.builds() {
                self.incidence.rebuild(pairs, n, self.neighbors.builds());
            }
            evaluate_parallel(
                pool,
                &ctx,
                pairs,
                &mut self.results,
                &mut self.work,
                &mut self.chunks[..nchunks],
            );
            // Reduction: each body sums its pairs in pair order, and the energy is the sum of
            // the chunks' sums in order, so both equal the sequential path's bit for bit.
            for c in &self.chunks[..nchunks] {
                f.energy += c.energy;
            }
            let block = f.sums();
            let (start, entries) = (&self.incidence.start, &self.incidence.entries);
            let (results, work) = (&self.results, &self.work);
            super::par::for_blocks(pool, block, &|first, b| {
                b.gather(first, start, entries, results, work)
            });
        } else {
            // One pass on this thread, each pair added into the bodies as it is evaluated.
            // The energy is summed per chunk of pairs, as in the parallel path.
            let chunk = &mut self.chunks[0];
            chunk.contacts.clear();
            chunk.springs.clear();
            let mut o = PairOut::default();
            let mut total = f.energy;
            let mut sums = f.sums();
            for part in pairs.chunks(CHUNK) {
                let mut energy = 0.0;
                for &(i, j) in part {
                    let (i, j) = (i as usize, j as usize);
                    if evaluate_one(&ctx, i, j, chunk, &mut o) {
                        sums.add(i, true, &o);
                        sums.add(j, false, &o);
                        energy += o.r.energy;
                    }
                }
                total += energy;
            }
            f.energy = total;
        }
        let used = &self.chunks[..used];
        if self.record_contacts {
            for c in used {
                f.contacts.extend_from_slice(&c.contacts);
            }
        }
        if self.history.is_some() {
            self.springs
                .replace_from(used.iter().map(|c| &c.springs[..]), !permuted);
        }
        if permuted {
            self.scatter_sums();
        }
    }

    /// Space-frame vertices, edges and centres of every slot (and the slot-order velocities
    /// when reordered); returns whether some body moved beyond the Verlet limit.
    fn transform(
        &mut self,
        pool: Option<&super::par::Pool>,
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
        super::par::for_blocks(pool, block, &|first, b| b.run(first));
        moved.into_inner()
    }

    /// Whether to sort the slots by grid cell now (right after a Verlet build).
    fn should_reorder(&self) -> bool {
        let n = self.len();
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
    fn apply_reorder(&mut self) {
        let n = self.len();
        let sc = &mut self.reorder_scratch;
        sc.order.clear();
        sc.order.extend_from_slice(self.neighbors.cell_order());
        if sc.order.len() != n {
            return;
        }
        let order = &sc.order;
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
    fn scatter_sums(&mut self) {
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

/// Parts `first..first + parts` of an [`OwnerSplit`]: their pairs, per-pair buffers and
/// chunks, and the sums of the bodies they own.
struct OwnedPart<'a> {
    first: usize,
    parts: usize,
    pairs: &'a [(u32, u32)],
    results: &'a mut [PairResult],
    work: &'a mut [PairWork],
    chunks: &'a mut [Chunk],
    sums: BodySums<'a>,
}

impl OwnedPart<'_> {
    /// Runs the parts, halving them with rayon's `join` so that a free thread takes the next.
    fn run(self, ctx: &PairContext, split: &OwnerSplit) {
        if self.parts == 1 {
            self.run_one(ctx, split);
            return;
        }
        let (a, b) = self.split(split);
        super::par::join(|| a.run(ctx, split), || b.run(ctx, split));
    }

    fn split(self, split: &OwnerSplit) -> (Self, Self) {
        use super::par::{Cut, Split};
        let mid = self.first + self.parts / 2;
        let p0 = split.pair_start[self.first];
        let pm = split.pair_start[mid] - p0;
        let bm = split.body_start[mid] - split.body_start[self.first];
        let (pa, pb) = self.pairs.cut_at(pm);
        let (ra, rb) = self.results.cut_at(pm);
        let (wa, wb) = self.work.cut_at(pm);
        let (ca, cb) = self.chunks.cut_at(pm / CHUNK);
        let (sa, sb) = self.sums.split(bm);
        (
            Self {
                first: self.first,
                parts: mid - self.first,
                pairs: pa,
                results: ra,
                work: wa,
                chunks: ca,
                sums: sa,
            },
            Self {
                first: mid,
                parts: self.first + self.parts - mid,
                pairs: pb,
                results: rb,
                work: wb,
                chunks: cb,
                sums: sb,
            },
        )
    }

    /// One part: zero its bodies' sums, evaluate its pairs in order, add them into interior
    /// bodies, leave per-pair results where a boundary body takes part.
    fn run_one(self, ctx: &PairContext, split: &OwnerSplit) {
        let lo = split.body_start[self.first];
        let mut s = self.sums;
        s.force.fill(Vector2::zeros());
        s.torque.fill(0.0);
        s.ja_force.fill(Vector2::zeros());
        s.ja_torque.fill(0.0);
        s.diss_force.fill(Vector2::zeros());
        s.diss_torque.fill(0.0);
        let boundary = &split.boundary;
        let mut o = PairOut::default();
        for ((pairs, chunk), (c, results)) in self
            .pairs
            .chunks(CHUNK)
            .zip(self.chunks.iter_mut())
            .zip(self.results.chunks_mut(CHUNK).enumerate())
        {
            chunk.contacts.clear();
            chunk.springs.clear();
            chunk.energy = 0.0;
            for (k, &(a, b)) in pairs.iter().enumerate() {
                let (a, b) = (a as usize, b as usize);
                let ok = evaluate_one(ctx, a, b, chunk, &mut o);
                if ok {
                    chunk.energy += o.r.energy;
                } else {
                    o = PairOut::default();
                }
                let (edge_a, edge_b) = (boundary[a] != 0, boundary[b] != 0);
                if ok {
                    if !edge_a {
                        s.add(a - lo, true, &o);
                    }
                    if !edge_b {
                        s.add(b - lo, false, &o);
                    }
                }
                if edge_a || edge_b {
                    results[k] = o.r;
                    // Work slices only exist for the corrected law.
                    if let Some(w) = self.work.get_mut(c * CHUNK + k) {
                        *w = o.work;
                    }
                }
            }
        }
    }
}

impl OwnerSplit {
    /// The sums of the boundary bodies, each over its pairs in pair order.
    fn gather(&self, f: &mut Forces, results: &[PairResult], work: &[PairWork]) {
        let mut sums = f.sums();
        for &b in &self.gather_bodies {
            let b = b as usize;
            let mine = &self.gather_entries
                [self.gather_start[b] as usize..self.gather_start[b + 1] as usize];
            sums.set(b, sum_entries(mine, results, work));
        }
    }
}

/// Evaluates chunks of pairs on the pool, one result per pair.
#[allow(clippy::too_many_arguments)]
fn evaluate_parallel(
    pool: Option<&super::par::Pool>,
    ctx: &PairContext,
    pairs: &[(u32, u32)],
    results: &mut [PairResult],
    work: &mut [PairWork],
    chunks: &mut [Chunk],
) {
    let run = |pairs: &[(u32, u32)],
               results: &mut [PairResult],
               work: &mut [PairWork],
               chunk: &mut Chunk| {
        chunk.contacts.clear();
        chunk.springs.clear();
        chunk.energy = 0.0;
        let mut o = PairOut::default();
        for (k, &(i, j)) in pairs.iter().enumerate() {
            if evaluate_one(ctx, i as usize, j as usize, chunk, &mut o) {
                chunk.energy += o.r.energy;
            } else {
                o = PairOut::default();
            }
            results[k] = o.r;
            if let Some(w) = work.get_mut(k) {
                *w = o.work;
            }
        }
    };
    #[cfg(feature = "parallel")]
    if let Some(pool) = pool {
        use rayon::prelude::*;
        pool.install(|| {
            let base = results
                .par_chunks_mut(CHUNK)
                .zip(pairs.par_chunks(CHUNK))
                .zip(chunks.par_iter_mut());
            // Work slices only exist for the corrected law.
            if work.is_empty() {
                base.for_each(|((r, p), chunk)| run(p, r, &mut [], chunk));
            } else {
                base.zip(work.par_chunks_mut(CHUNK))
                    .for_each(|(((r, p), chunk), w)| run(p, r, w, chunk));
            }
        });
        return;
    }
    let _ = pool;
    for (((r, p), chunk), w) in results
        .chunks_mut(CHUNK)
        .zip(pairs.chunks(CHUNK))
        .zip(chunks.iter_mut())
        .zip(
            work.chunks_mut(CHUNK)
                .chain(std::iter::repeat_with(|| &mut [][..])),
        )
    {
        run(p, r, w, chunk);
    }
}

/// Evaluates the pair of slots (a, b) into `o` (side i = slot a) and the chunk's lists;
/// false (and `o` untouched) when the centres are beyond the geometric skip rule of both laws
/// (§1.3), where every output is zero. Roles follow the body index: the law sees the body of
/// lower index as i whatever the memory order.
#[inline]
fn evaluate_one(ctx: &PairContext, a: usize, b: usize, chunk: &mut Chunk, o: &mut PairOut) -> bool {
    let body = |s: usize| ctx.body_of.get(s).map_or(s, |&k| k as usize);
    let swapped = body(a) > body(b);
    let (i, j) = if swapped { (b, a) } else { (a, b) };
    let (tag_i, tag_j) = (body(i), body(j));
    {
        // The laws' own test, r > bound_i + bound_j + cutoff, preceded by a squared one with
        // a slack far above rounding, so that far pairs cost no square root.
        let d2 = (ctx.centers[i] - ctx.centers[j]).norm_squared();
        let lim = ctx.bound[i] + ctx.bound[j] + ctx.style.cutoff;
        if d2 > lim * lim * (1.0 + 1e-9) {
            return false;
        }
        let (bi, bj) = (ctx.pair_body(i, tag_i), ctx.pair_body(j, tag_j));
        let (ti, tj) = (ctx.body_type[i], ctx.body_type[j]);
        let coeff = ctx.coeffs.get(ti, tj);
        match ctx.model {
            Model::Lammps2025 => {
                let records = if ctx.record {
                    Some(&mut chunk.contacts)
                } else {
                    None
                };
                o.r = lammps2025::evaluate_pair(
                    &bi,
                    &bj,
                    ctx.style,
                    &coeff,
                    &mut chunk.lammps,
                    records,
                );
            }
            Model::Fraige => {
                let history = ctx.history.map(|h| {
                    let hp = HistoryParams {
                        k_t: h.k_t_for(ti, tj, coeff.k_n),
                        dt: ctx.history_dt,
                    };
                    (ctx.springs, &mut chunk.springs, hp)
                });
                chunk.applied.clear();
                let applied = if ctx.record {
                    Some(&mut chunk.applied)
                } else {
                    None
                };
                o.r = fraige::evaluate_pair(
                    &bi,
                    &bj,
                    ctx.style,
                    &coeff,
                    &mut chunk.fraige,
                    history,
                    &mut o.work,
                    applied,
                );
                let both_disks = bi.is_disk() && bj.is_disk();
                for a in &chunk.applied {
                    let c = &a.candidate;
                    let (owner, other) = if c.vertex_on_i {
                        (tag_i, tag_j)
                    } else {
                        (tag_j, tag_i)
                    };
                    chunk.contacts.push(ContactRecord {
                        kind: if both_disks {
                            ContactKind::DiskDisk
                        } else if c.vertex_vertex {
                            ContactKind::VertexVertex
                        } else {
                            ContactKind::VertexEdge
                        },
                        body_a: owner,
                        body_b: other,
                        point_a: c.point,
                        point_b: c.point,
                        separation: c.separation,
                        normal_law: a.normal_law,
                        force_normal: a.force_normal,
                        force_tangential: a.force_tangential,
                        applied: true,
                    });
                }
            }
        }
    }
    if swapped {
        o.r = o.r.swapped();
        o.work = o.work.swapped();
    }
    true
}

impl<'a> PairContext<'a> {
    /// The pair routine's view of the body in slot `k`, whose body index is `index`.
    #[inline]
    fn pair_body(&self, k: usize, index: usize) -> PairBody<'a> {
        let (v0, v1) = (
            self.vertex_start[k] as usize,
            self.vertex_start[k + 1] as usize,
        );
        PairBody {
            index,
            center: self.centers[k],
            verts: &self.world[v0..v1],
            edges: &self.edges[v0..v0 + super::shape::edge_count(v1 - v0)],
            rr: self.rounded[k],
            er: self.enclosing[k],
            velocity: self.twists[k].velocity,
            omega: self.twists[k].omega,
        }
    }
}
