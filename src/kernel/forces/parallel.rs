//! The parallel pair loop and its reduction: parts that own the bodies of their rows, the
//! gather of the bodies on cuts, and per-body sums that are bitwise those of one thread.

use nalgebra::Vector2;

use super::dispatch::{evaluate_one, Chunk, PairContext, PairOut};
use super::Forces;
use crate::kernel::develop::PairWork;
use crate::kernel::pair::PairResult;

/// For each body, the pairs it belongs to in pair order (index << 1 | 1 if it is the pair's j),
/// rebuilt with the Verlet list: the parallel reduction gathers through it.
#[derive(Debug, Clone, Default)]
pub(super) struct Incidence {
    /// Verlet build this was made for.
    pub(super) build: u64,
    pub(super) start: Vec<u32>,
    pub(super) entries: Vec<u32>,
}

impl Incidence {
    pub(super) fn rebuild(&mut self, pairs: &[(u32, u32)], n: usize, build: u64) {
        self.build = build;
        pair_entries(pairs, n, |_| true, &mut self.start, &mut self.entries);
    }
}

/// For each body that `keep`s, its pairs in pair order (pair index << 1 | 1 where the body
/// is the pair's j), as offsets `start` (n + 1, by body) into `entries`; the other bodies get
/// none. Both buffers are reused.
pub(super) fn pair_entries(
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
pub(super) struct OwnerSplit {
    /// Verlet build and part count this was made for.
    pub(super) build: u64,
    pub(super) parts: usize,
    /// Pair offsets of the parts (multiples of [`CHUNK`], then the pair count).
    pub(super) pair_start: Vec<usize>,
    /// Body offsets of the parts.
    pub(super) body_start: Vec<usize>,
    /// Per body: 1 for a boundary body.
    pub(super) boundary: Vec<u8>,
    /// The boundary bodies, ascending, and their pairs in pair order (as in [`Incidence`]).
    pub(super) gather_bodies: Vec<u32>,
    pub(super) gather_start: Vec<u32>,
    pub(super) gather_entries: Vec<u32>,
}

impl OwnerSplit {
    pub(super) fn rebuild(&mut self, pairs: &[(u32, u32)], n: usize, parts: usize, build: u64) {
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
    pub(super) fn heap_bytes(&self) -> usize {
        use crate::kernel::par::heap_bytes as h;
        h(&self.pair_start)
            + h(&self.body_start)
            + h(&self.boundary)
            + h(&self.gather_bodies)
            + h(&self.gather_start)
            + h(&self.gather_entries)
    }

    /// Whether the split pays: few enough boundary bodies to gather on one thread.
    pub(super) fn pays(&self, n: usize) -> bool {
        self.gather_bodies.len() * 8 <= n
    }
}

/// Per-body sums of a block of bodies (pair forces and torques, and the corrected law's
/// tallies, empty for the 2025 law): added into pair by pair, or gathered from per-pair
/// results.
pub(super) struct BodySums<'a> {
    pub(super) force: &'a mut [Vector2<f64>],
    pub(super) torque: &'a mut [f64],
    pub(super) ja_force: &'a mut [Vector2<f64>],
    pub(super) ja_torque: &'a mut [f64],
    pub(super) diss_force: &'a mut [Vector2<f64>],
    pub(super) diss_torque: &'a mut [f64],
}

crate::kernel::par::split_fields!(
    BodySums,
    force,
    [force, torque, ja_force, ja_torque, diss_force, diss_torque]
);

impl BodySums<'_> {
    /// Every body of the block sums its pairs' results in pair order; `first`: the block's
    /// first body, `start`: the incidence offsets of all bodies.
    pub(super) fn gather(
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
    pub(super) fn add(&mut self, x: usize, on_i: bool, o: &PairOut) {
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
    pub(super) fn set(&mut self, k: usize, (forces, torques): ([Vector2<f64>; 3], [f64; 3])) {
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
pub(super) fn sum_entries(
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
pub(super) const CHUNK: usize = 512;

/// Parts of an [`OwnerSplit`] per thread.
pub(super) const PARTS_PER_THREAD: usize = 4;

/// Parts `first..first + parts` of an [`OwnerSplit`]: their pairs, per-pair buffers and
/// chunks, and the sums of the bodies they own.
pub(super) struct OwnedPart<'a> {
    pub(super) first: usize,
    pub(super) parts: usize,
    pub(super) pairs: &'a [(u32, u32)],
    pub(super) results: &'a mut [PairResult],
    pub(super) work: &'a mut [PairWork],
    pub(super) chunks: &'a mut [Chunk],
    pub(super) sums: BodySums<'a>,
}

impl OwnedPart<'_> {
    /// Runs the parts, halving them with rayon's `join` so that a free thread takes the next.
    pub(super) fn run(self, ctx: &PairContext, split: &OwnerSplit) {
        if self.parts == 1 {
            self.run_one(ctx, split);
            return;
        }
        let (a, b) = self.split(split);
        crate::kernel::par::join(|| a.run(ctx, split), || b.run(ctx, split));
    }

    pub(super) fn split(self, split: &OwnerSplit) -> (Self, Self) {
        use crate::kernel::par::{Cut, Split};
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
    pub(super) fn run_one(self, ctx: &PairContext, split: &OwnerSplit) {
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
                let pair = split.pair_start[self.first] + c * CHUNK + k;
                let ok = evaluate_one(ctx, pair, a, b, chunk, &mut o);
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
    pub(super) fn gather(&self, f: &mut Forces, results: &[PairResult], work: &[PairWork]) {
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
pub(super) fn evaluate_parallel(
    pool: Option<&crate::kernel::par::Pool>,
    ctx: &PairContext,
    pairs: &[(u32, u32)],
    results: &mut [PairResult],
    work: &mut [PairWork],
    chunks: &mut [Chunk],
) {
    let run = |c: usize,
               pairs: &[(u32, u32)],
               results: &mut [PairResult],
               work: &mut [PairWork],
               chunk: &mut Chunk| {
        chunk.contacts.clear();
        chunk.springs.clear();
        chunk.energy = 0.0;
        let mut o = PairOut::default();
        for (k, &(i, j)) in pairs.iter().enumerate() {
            if evaluate_one(ctx, c * CHUNK + k, i as usize, j as usize, chunk, &mut o) {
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
            // Work slices only exist for the laws with work tallies.
            if work.is_empty() {
                base.enumerate()
                    .for_each(|(c, ((r, p), chunk))| run(c, p, r, &mut [], chunk));
            } else {
                base.zip(work.par_chunks_mut(CHUNK))
                    .enumerate()
                    .for_each(|(c, (((r, p), chunk), w))| run(c, p, r, w, chunk));
            }
        });
        return;
    }
    let _ = pool;
    for (c, (((r, p), chunk), w)) in results
        .chunks_mut(CHUNK)
        .zip(pairs.chunks(CHUNK))
        .zip(chunks.iter_mut())
        .zip(
            work.chunks_mut(CHUNK)
                .chain(std::iter::repeat_with(|| &mut [][..])),
        )
        .enumerate()
    {
        run(c, p, r, w, chunk);
    }
}
