//! All pairs of a state: the force stage of the kernel, from poses and velocities to per-body
//! force and torque sums, total energy and the contact list.

mod dispatch;
mod edit;
mod layout;
mod memory;
mod output;
mod parallel;

pub use layout::Reorder;
pub use memory::FieldMemory;
pub use output::{Forces, WorkTally};

use nalgebra::Vector2;

use super::body::{rotate_vertex, Body, Pose, Twist};
use super::contact::EdgeGeom;
use super::develop::PairWork;
use super::error::KernelError;
use super::history::HistoryStore;
use super::lammps2025::PairResult;
use super::neighbor::VerletList;
use super::params::{CoeffTable, FrictionHistory, Model, PairStyle};
use super::periodic::PeriodicBox;
use dispatch::{evaluate_one, Chunk, PairContext, PairOut};
use layout::ReorderScratch;
use parallel::{evaluate_parallel, Incidence, OwnedPart, OwnerSplit, CHUNK, PARTS_PER_THREAD};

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
    /// Friction history (corrected law only); `None` = viscous Coulomb friction. Set it with
    /// [`Self::set_history`], which checks it; a value assigned here directly must pass
    /// [`FrictionHistory::validate_for`] the model ([`crate::kernel::Simulation::try_new`]
    /// checks it again).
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
    /// Stable id of each body by body index (empty: id = index): the friction springs' keys.
    ids: Vec<u64>,
    /// In a periodic box, the periods each body has been wrapped by (by body index; empty:
    /// none): the springs of pairs through the boundary are keyed by the shift between the
    /// unwrapped bodies, so a wrap keeps them.
    images: Vec<[i32; 2]>,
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

impl ForceField {
    /// [`Self::new`] with every argument checked: the style and the coefficients in their
    /// ranges ([`PairStyle::validate`], [`CoeffTable::validate`]), every body valid
    /// ([`Body::validate`]), one finite reference angle per body, a finite skin >= 0.
    pub fn try_new(
        model: Model,
        style: PairStyle,
        coeffs: CoeffTable,
        bodies: &[Body],
        reference_theta: &[f64],
        skin: f64,
    ) -> Result<Self, KernelError> {
        style.validate()?;
        coeffs.validate()?;
        for (index, b) in bodies.iter().enumerate() {
            b.validate()
                .map_err(|source| KernelError::Body { index, source })?;
        }
        if reference_theta.len() != bodies.len() {
            return Err(KernelError::Length {
                what: "reference angles",
                expected: bodies.len(),
                got: reference_theta.len(),
            });
        }
        if let Some(index) = reference_theta.iter().position(|t| !t.is_finite()) {
            return Err(KernelError::NotFinite {
                what: "reference angle",
                index,
            });
        }
        if !(skin.is_finite() && skin >= 0.0) {
            return Err(KernelError::Skin(skin));
        }
        Ok(Self::new(
            model,
            style,
            coeffs,
            bodies,
            reference_theta,
            skin,
        ))
    }

    /// Sets the friction history, checked for the field's law
    /// ([`FrictionHistory::validate_for`]); a refused one leaves the old in place.
    pub fn set_history(&mut self, history: Option<FrictionHistory>) -> Result<(), KernelError> {
        if let Some(h) = &history {
            h.validate_for(self.model)?;
        }
        self.history = history;
        Ok(())
    }

    /// [`Self::compute`] with the lengths checked: one pose and one twist per body.
    pub fn try_compute(
        &mut self,
        poses: &[Pose],
        twists: &[Twist],
    ) -> Result<&Forces, KernelError> {
        for (what, got) in [("poses", poses.len()), ("twists", twists.len())] {
            if got != self.len() {
                return Err(KernelError::Length {
                    what,
                    expected: self.len(),
                    got,
                });
            }
        }
        Ok(self.compute(poses, twists))
    }

    /// A force field for `bodies`, whose vertices are laid out at `reference_theta` (one angle
    /// per body; poses rotate relative to it). `skin` is the Verlet skin.
    ///
    /// Nothing is checked here ([`Self::try_new`] checks everything): a missing reference
    /// angle counts as 0, a negative or non-finite skin as 0, and out-of-range parameters give
    /// meaningless (possibly non-finite) forces. A shape whose public fields were set
    /// inconsistently by hand may make [`Self::compute`] panic.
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
            ids: Vec::new(),
            images: Vec::new(),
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
            ff.push_slot(b, reference_theta.get(k).copied().unwrap_or(0.0));
        }
        ff
    }

    /// Appends the static data of `b` (vertices laid out at `theta`) as the last memory slot.
    pub(super) fn push_slot(&mut self, b: &Body, theta: f64) {
        let s = &b.shape;
        let start = self.reference.len();
        self.rounded.push(s.rounded_radius);
        self.reach.push(s.bounding_radius());
        self.body_type.push(b.body_type);
        self.reference
            .extend(s.vertices.iter().map(|&v| rotate_vertex(v, theta)));
        // LAMMPS measures `er` on the data-file (reference) coordinates.
        let er = if s.is_disk() {
            s.rounded_radius
        } else {
            self.reference[start..]
                .iter()
                .map(|v| v.norm())
                .fold(0.0, f64::max)
        };
        self.enclosing.push(er);
        self.bound.push(if s.is_disk() {
            s.rounded_radius
        } else {
            er + s.rounded_radius
        });
        self.vertex_start.push(self.reference.len() as u32);
        self.world.resize(self.reference.len(), Vector2::zeros());
        self.edges.resize(self.reference.len(), EdgeGeom::default());
    }

    /// Most threads [`Self::set_threads`] starts (larger counts are clamped to it).
    pub const MAX_THREADS: usize = 256;

    /// Evaluates pairs on `threads` threads (1 = on the calling thread; at most
    /// [`Self::MAX_THREADS`]). Results are bitwise
    /// identical for every thread count. Scenes under 2,048 bodies always run on the calling
    /// thread (the hand-offs cost more than they save). Without the `parallel` feature this is
    /// a no-op. Each [`Self::compute`] from outside the pool hands the work to it and back,
    /// which costs tens of microseconds where waking a thread is slow (virtual machines):
    /// step many times through [`crate::kernel::Simulation::steps`], which hands over once.
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads.clamp(1, Self::MAX_THREADS);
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
                c.lammps.memory_bytes() + c.develop.memory_bytes() + h(&c.contacts) + h(&c.springs)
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
            + h(&self.ids)
            + h(&self.images)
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
    ///
    /// # Panics
    /// If `k >= self.len()`, as slice indexing does.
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

    /// The springs, to restore a saved state (they are matched to pairs by the bodies' ids).
    pub fn springs_mut(&mut self) -> &mut HistoryStore {
        &mut self.springs
    }

    /// Gives the bodies stable ids (one per body, by body index; distinct): friction springs
    /// are keyed by the ids of their two bodies, so a caller that renumbers its bodies (adds or
    /// removes some) keeps every spring of the pairs that remain by keeping their ids. Without
    /// ids a body's id is its index.
    pub fn set_ids(&mut self, ids: Vec<u64>) {
        self.ids = ids;
    }

    /// Puts the bodies in a periodic box (`None`: open space). Bodies then interact with the
    /// images of the others (and their own) across each periodic boundary, with the roles
    /// LAMMPS gives such pairs; the caller wraps the centres into the box
    /// ([`PeriodicBox::wrap_step`], as [`crate::kernel::Simulation`] does). The per-body data
    /// stays in input order (no spatial reordering). A periodic length below 1/64 of the
    /// interaction reach (which scene files and the Rapier stage refuse) gets images up to
    /// 131 periods away only, and a centre more than 64 periods out of the box none.
    pub fn set_periodic(&mut self, pbox: Option<PeriodicBox>) {
        self.neighbors
            .set_periodic(pbox.filter(|b| b.any_periodic()));
    }

    /// The periodic box, if any.
    pub fn periodic(&self) -> Option<&PeriodicBox> {
        self.neighbors.periodic()
    }

    /// Tells the field that body `k` has been wrapped by `image` periods in all (the
    /// integrator's image count): a pair's spring is keyed by the shift between the unwrapped
    /// bodies, which a wrap does not change.
    pub fn set_image(&mut self, k: usize, image: [i32; 2]) {
        if self.images.len() <= k {
            self.images.resize(self.len().max(k + 1), [0, 0]);
        }
        self.images[k] = image;
    }

    /// The stable id of body `k` (its index unless ids were given).
    pub fn id(&self, k: usize) -> u64 {
        self.ids.get(k).map_or(k as u64, |&v| v)
    }

    /// Forces of the last evaluation.
    pub fn forces(&self) -> &Forces {
        &self.forces
    }

    /// Computes all pair forces for the given poses and velocities (one each per body).
    ///
    /// # Panics
    /// Debug builds assert one pose and one twist per body (release builds evaluate the first
    /// `min` of the lengths); [`Self::try_compute`] checks them.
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
        let tallies = self.model.has_work_tallies();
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
        let m = if tallies { n } else { 0 };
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
            ids: &self.ids,
            images: &self.images,
            pbox: self.neighbors.periodic(),
            shifts: self.neighbors.shifts(),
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
                .resize(if tallies { pairs.len() } else { 0 }, PairWork::default());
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
            for (c, part) in pairs.chunks(CHUNK).enumerate() {
                let mut energy = 0.0;
                for (k, &(i, j)) in part.iter().enumerate() {
                    let (i, j) = (i as usize, j as usize);
                    if evaluate_one(&ctx, c * CHUNK + k, i, j, chunk, &mut o) {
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
                .replace_from(used.iter().map(|c| &c.springs[..]));
        }
        if permuted {
            self.scatter_sums();
        }
    }
}
