//! Candidate pairs: a Verlet list with a skin, built from a cell list and reused across steps.

use nalgebra::Vector2;

use super::periodic::{lists_image_pair, PeriodicBox, MAX_IMAGES_PER_AXIS};

/// A Verlet list of candidate pairs (i < j), sorted, rebuilt only when some body has moved
/// more than half the skin since the last build.
///
/// A pair is listed when the centre distance is at most `reach_i + reach_j + extra + skin`,
/// with `reach` the body's bounding radius and `extra` the law's range (the cutoff). Every
/// pair the geometric rule can include is therefore listed until a rebuild is due.
#[derive(Debug, Clone, Default)]
pub struct VerletList {
    /// Skin added to every pair's reach.
    pub skin: f64,
    pairs: Vec<(u32, u32)>,
    /// With a periodic box: the shift (in periods) of each pair's second body, parallel to
    /// `pairs` (empty in open space).
    shifts: Vec<[i32; 2]>,
    /// The periodic box, if any.
    periodic: Option<PeriodicBox>,
    anchor: Vec<Vector2<f64>>,
    builds: u64,
    // cell-list scratch, reused
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    order: Vec<u32>,
    fill: Vec<u32>,
    /// Periodic scratch: bodies and image points, and each image's body and shift.
    points: Vec<Vector2<f64>>,
    ghosts: Vec<(u32, [i32; 2])>,
    row: Vec<(u32, [i32; 2])>,
}

impl VerletList {
    /// An empty list with the given skin (>= 0).
    pub fn new(skin: f64) -> Self {
        Self {
            skin: if skin.is_finite() { skin.max(0.0) } else { 0.0 },
            ..Default::default()
        }
    }

    /// The current candidate pairs, (i, j) with i < j, in lexicographic order; with a
    /// periodic box, by i then j and shift, where j may be ≤ i (an image pair: i is then the
    /// role LAMMPS gives, see [`Self::shifts`]).
    pub fn pairs(&self) -> &[(u32, u32)] {
        &self.pairs
    }

    /// With a periodic box, the shift in periods of each pair's second body (parallel to
    /// [`Self::pairs`]; [0, 0] for a direct pair); empty in open space.
    pub fn shifts(&self) -> &[[i32; 2]] {
        &self.shifts
    }

    /// Sets the periodic box (`None`: open space); the next update rebuilds.
    pub fn set_periodic(&mut self, pbox: Option<PeriodicBox>) {
        self.periodic = pbox;
        self.invalidate();
    }

    /// The periodic box, if any.
    pub fn periodic(&self) -> Option<&PeriodicBox> {
        self.periodic.as_ref()
    }

    /// Heap bytes held (pairs, anchors and the cell-list scratch).
    pub fn memory_bytes(&self) -> usize {
        use super::par::heap_bytes;
        heap_bytes(&self.pairs)
            + heap_bytes(&self.shifts)
            + heap_bytes(&self.points)
            + heap_bytes(&self.ghosts)
            + heap_bytes(&self.anchor)
            + heap_bytes(&self.cell_of)
            + heap_bytes(&self.cell_start)
            + heap_bytes(&self.order)
            + heap_bytes(&self.fill)
    }

    /// The bodies of the last build sorted by grid cell (row-major cells): a spatial order.
    pub fn cell_order(&self) -> &[u32] {
        &self.order
    }

    /// Mean |i − j| over the pairs: how far apart in memory interacting bodies are.
    pub fn mean_index_gap(&self) -> f64 {
        if self.pairs.is_empty() {
            return 0.0;
        }
        let sum: u64 = self.pairs.iter().map(|&(i, j)| u64::from(j - i)).sum();
        sum as f64 / self.pairs.len() as f64
    }

    /// How many times the list has been built.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Forces a rebuild at the next [`Self::update`]; the pairs go now (with no body left
    /// there is nothing to rebuild, and the old pairs would name bodies that are gone).
    pub fn invalidate(&mut self) {
        self.anchor.clear();
        self.pairs.clear();
        self.shifts.clear();
    }

    /// Rebuilds the list if needed; returns true if it did.
    pub fn update(&mut self, centers: &[Vector2<f64>], reach: &[f64], extra: f64) -> bool {
        let moved = self.anchor.len() != centers.len() || self.moved_too_far(centers);
        self.update_checked(centers, reach, extra, moved)
    }

    /// Like [`Self::update`], with the displacement check done by the caller: `moved` is true
    /// if some centre moved more than half the skin from its anchor ([`Self::anchors`],
    /// [`Self::rebuild_limit2`]) or is NaN.
    pub fn update_checked(
        &mut self,
        centers: &[Vector2<f64>],
        reach: &[f64],
        extra: f64,
        moved: bool,
    ) -> bool {
        if self.anchor.len() == centers.len() && !moved {
            return false;
        }
        self.build(centers, reach, extra);
        true
    }

    /// Centres at the last build.
    pub fn anchors(&self) -> &[Vector2<f64>] {
        &self.anchor
    }

    /// Squared displacement from the anchor beyond which the list must be rebuilt.
    pub fn rebuild_limit2(&self) -> f64 {
        0.25 * self.skin * self.skin
    }

    fn moved_too_far(&self, centers: &[Vector2<f64>]) -> bool {
        let limit2 = self.rebuild_limit2();
        centers.iter().zip(&self.anchor).any(|(c, a)| {
            // NaN counts as moved too far.
            let d2 = (c - a).norm_squared();
            d2.is_nan() || d2 > limit2
        })
    }

    /// Builds the list from scratch with a uniform cell grid.
    ///
    /// Any finite coordinates work, up to ±`f64::MAX` (the grid is sized in half-scaled
    /// coordinates, whose differences cannot overflow); a body with a non-finite centre pairs
    /// with nobody (its distance to anything is not a number) and stays out of the grid. The
    /// grid has at most 4n + 16 cells: sparse scenes get larger cells, so the cost stays
    /// O(n + pairs checked) whatever the coordinates.
    pub fn build(&mut self, centers: &[Vector2<f64>], reach: &[f64], extra: f64) {
        self.builds += 1;
        self.pairs.clear();
        self.shifts.clear();
        self.anchor.clear();
        self.anchor.extend_from_slice(centers);
        if let Some(pbox) = self.periodic.filter(|b| b.any_periodic()) {
            self.build_periodic(&pbox, centers, reach, extra);
            return;
        }
        let n = centers.len();
        if n < 2 {
            return;
        }
        let max_reach = reach.iter().cloned().fold(0.0, f64::max);
        let grid = self.grid(centers, max_reach, extra);
        let limit_base = extra + self.skin;
        for i in 0..n {
            let first = self.pairs.len();
            let (order, cell_start, cell_of) = (&self.order, &self.cell_start, &self.cell_of);
            grid.neighbours(cell_of[i] as usize, cell_start, order, |j| {
                let j = j as usize;
                if j <= i {
                    return;
                }
                // A relative hair of slack: the pair routine applies the exact rule.
                let lim = (reach[i] + reach[j] + limit_base) * (1.0 + 1e-12);
                if within(centers[i] - centers[j], lim) {
                    self.pairs.push((i as u32, j as u32));
                }
            });
            self.pairs[first..].sort_unstable();
        }
    }

    /// The cell grid over `points`: fills `cell_of`, `cell_start` and `order` (the points
    /// sorted by cell; non-finite points go to an extra cell no one visits).
    fn grid(&mut self, points: &[Vector2<f64>], max_reach: f64, extra: f64) -> Grid {
        let n = points.len();
        let finite = |c: &Vector2<f64>| c.x.is_finite() && c.y.is_finite();
        let mut lo = Vector2::new(f64::INFINITY, f64::INFINITY);
        let mut hi = Vector2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for c in points.iter().filter(|c| finite(c)) {
            lo = lo.inf(c);
            hi = hi.sup(c);
        }
        if lo.x > hi.x {
            // No finite centre: no pair.
            lo = Vector2::zeros();
            hi = Vector2::zeros();
        }
        // Half-scaled coordinates: 0.5·x is exact and 0.5·hi − 0.5·lo ≤ f64::MAX, so the
        // span, the cell count and the cell indices stay finite for any finite coordinates
        // (and are bitwise those of the unscaled formulas whenever those do not overflow).
        let half_lo = lo * 0.5;
        let span = hi * 0.5 - half_lo;
        // Cell side: the largest interaction distance, grown if the grid would be huge
        // (sparse scenes) so the grid stays O(n) cells.
        let mut cell = (2.0 * max_reach + extra + self.skin).max(1e-300);
        let cells_for = |cell: f64| {
            let half = 0.5 * cell;
            ((span.x / half).floor() + 1.0) * ((span.y / half).floor() + 1.0)
        };
        let limit = (4 * n + 16) as f64;
        // Terminates: the span is finite, so a cell of about span / 4 (finite) fits; the
        // bound on the doublings only guards against a non-finite cell side.
        let fits = |cell: f64| cells_for(cell) <= limit; // false for NaN
        let mut doublings = 0;
        while !fits(cell) && cell.is_finite() && doublings < 4096 {
            cell *= 2.0;
            doublings += 1;
        }
        let (nx, ny) = if fits(cell) {
            let half = 0.5 * cell;
            (
                (span.x / half).floor() as usize + 1,
                (span.y / half).floor() as usize + 1,
            )
        } else {
            (1, 1)
        };
        let half = 0.5 * cell;
        let ncell = nx * ny;
        self.cell_of.clear();
        self.cell_of.extend(points.iter().map(|c| {
            if !finite(c) {
                return ncell as u32;
            }
            let cx = (((0.5 * c.x - half_lo.x) / half) as usize).min(nx - 1);
            let cy = (((0.5 * c.y - half_lo.y) / half) as usize).min(ny - 1);
            (cy * nx + cx) as u32
        }));
        // Counting sort of the points by cell.
        self.cell_start.clear();
        self.cell_start.resize(ncell + 2, 0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for k in 0..=ncell {
            self.cell_start[k + 1] += self.cell_start[k];
        }
        self.order.clear();
        self.order.resize(n, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.cell_start);
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.order[self.fill[c as usize] as usize] = i as u32;
            self.fill[c as usize] += 1;
        }
        Grid { nx, ny, ncell }
    }

    /// The periodic list: the direct pairs (i < j, no minimum image) and every pair of a body
    /// i with an image of a body k (k = i included) that LAMMPS's half list holds
    /// ([`lists_image_pair`]), found among the images within reach of the bodies' extent.
    fn build_periodic(
        &mut self,
        pbox: &PeriodicBox,
        centers: &[Vector2<f64>],
        reach: &[f64],
        extra: f64,
    ) {
        let n = centers.len();
        let max_reach = reach.iter().cloned().fold(0.0, f64::max);
        let margin = 2.0 * max_reach + extra + self.skin;
        let finite = |c: &Vector2<f64>| c.x.is_finite() && c.y.is_finite();
        let mut lo = Vector2::new(f64::INFINITY, f64::INFINITY);
        let mut hi = Vector2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for c in centers.iter().filter(|c| finite(c)) {
            lo = lo.inf(c);
            hi = hi.sup(c);
        }
        // On a periodic axis the extent stops MAX_IMAGES_PER_AXIS periods beyond the box, and
        // a body outside the window gets no images: a centre far outside the box (a user's
        // unwrapped pose; the integrators wrap every body into it) would otherwise make the
        // images per body unbounded. Bodies in the box leave the extent as it is.
        let l = pbox.length();
        for a in 0..2 {
            if pbox.periodic[a] {
                let out = MAX_IMAGES_PER_AXIS as f64 * l[a];
                lo[a] = lo[a].max(pbox.lo[a] - out);
                hi[a] = hi[a].min(pbox.hi[a] + out);
            }
        }
        // The images within `margin` of the bodies' extent (every image a body can reach).
        let (win_lo, win_hi) = (lo.add_scalar(-margin), hi.add_scalar(margin));
        // At most 2·MAX_IMAGES_PER_AXIS + 3 periods on an axis: more than a box of 1/64 of
        // the interaction reach needs (the scene parser and the Rapier stage refuse smaller
        // boxes; here the images stop there, so a build stays bounded).
        let mut range = pbox.shift_range(hi.x.max(hi.y) - lo.x.min(lo.y) + margin);
        for r in &mut range {
            *r = (*r).min(2 * MAX_IMAGES_PER_AXIS + 3);
        }
        self.points.clear();
        self.points.extend_from_slice(centers);
        self.ghosts.clear();
        for (k, &c) in centers.iter().enumerate() {
            if !finite(&c)
                || (0..2).any(|a| pbox.periodic[a] && !(c[a] >= win_lo[a] && c[a] <= win_hi[a]))
            {
                continue;
            }
            let mut s_lo = [0i32; 2];
            let mut s_hi = [0i32; 2];
            for a in 0..2 {
                if pbox.periodic[a] {
                    let clamp = |v: f64| v.clamp(-(range[a] as f64), range[a] as f64) as i32;
                    s_lo[a] = clamp(((win_lo[a] - c[a]) / l[a]).ceil() - 1.0);
                    s_hi[a] = clamp(((win_hi[a] - c[a]) / l[a]).floor() + 1.0);
                }
            }
            for sy in s_lo[1]..=s_hi[1] {
                for sx in s_lo[0]..=s_hi[0] {
                    if (sx, sy) == (0, 0) {
                        continue;
                    }
                    let p = pbox.image_of(c, [sx, sy]);
                    let inside = (0..2).all(|a| p[a] >= win_lo[a] && p[a] <= win_hi[a]);
                    if inside {
                        self.ghosts.push((k as u32, [sx, sy]));
                        self.points.push(p);
                    }
                }
            }
        }
        let points = std::mem::take(&mut self.points);
        let grid = self.grid(&points, max_reach, extra);
        let limit_base = extra + self.skin;
        let mut row = std::mem::take(&mut self.row);
        for i in 0..n {
            if !finite(&centers[i]) {
                continue;
            }
            row.clear();
            let (order, cell_start, cell_of) = (&self.order, &self.cell_start, &self.cell_of);
            let ghosts = &self.ghosts;
            grid.neighbours(cell_of[i] as usize, cell_start, order, |p| {
                let p = p as usize;
                let (k, s) = if p < n {
                    if p <= i {
                        return;
                    }
                    (p, [0, 0])
                } else {
                    let (k, s) = ghosts[p - n];
                    if !lists_image_pair(i, k as usize, s) {
                        return;
                    }
                    (k as usize, s)
                };
                let lim = (reach[i] + reach[k] + limit_base) * (1.0 + 1e-12);
                if within(centers[i] - points[p], lim) {
                    row.push((k as u32, s));
                }
            });
            row.sort_unstable();
            for &(k, s) in &row {
                self.pairs.push((i as u32, k));
                self.shifts.push(s);
            }
        }
        self.points = points;
        self.row = row;
    }
}

/// A cell grid built by [`VerletList::grid`].
#[derive(Debug, Clone, Copy)]
struct Grid {
    nx: usize,
    ny: usize,
    ncell: usize,
}

impl Grid {
    /// Calls `visit` with every point in the 3 × 3 cells around cell `ci` (none for the
    /// extra cell of non-finite points).
    #[inline]
    fn neighbours(&self, ci: usize, cell_start: &[u32], order: &[u32], mut visit: impl FnMut(u32)) {
        if ci == self.ncell {
            return;
        }
        let (cx, cy) = ((ci % self.nx) as isize, (ci / self.nx) as isize);
        for dy in -1..=1isize {
            let y = cy + dy;
            if y < 0 || y >= self.ny as isize {
                continue;
            }
            for dx in -1..=1isize {
                let x = cx + dx;
                if x < 0 || x >= self.nx as isize {
                    continue;
                }
                let c = y as usize * self.nx + x as usize;
                for &p in &order[cell_start[c] as usize..cell_start[c + 1] as usize] {
                    visit(p);
                }
            }
        }
    }
}

/// |d| <= lim, also where |d|² or lim² overflow (then compared in units of lim); a
/// difference that overflowed to infinity is out of any finite reach.
#[inline]
fn within(d: Vector2<f64>, lim: f64) -> bool {
    let l2 = lim * lim;
    if l2.is_finite() {
        d.norm_squared() <= l2
    } else {
        (d * (1.0 / lim)).norm_squared() <= 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periodic_list_matches_brute_force_images() {
        // Bodies in small boxes (images of images, self-images), p p and p f.
        let mut seed = 17u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for (case, periodic) in [[true, true], [true, false], [false, true]]
            .iter()
            .cycle()
            .take(30)
            .enumerate()
        {
            let side = 1.5 + 4.0 * rnd();
            let pbox =
                PeriodicBox::new(Vector2::zeros(), Vector2::new(side, side * 0.8), *periodic)
                    .unwrap();
            let n = 1 + case % 7;
            let centers: Vec<Vector2<f64>> = (0..n)
                .map(|_| Vector2::new(side * rnd(), side * 0.8 * rnd()))
                .collect();
            let reach: Vec<f64> = (0..n).map(|_| 0.2 + 0.8 * rnd()).collect();
            let mut list = VerletList::new(0.3);
            list.set_periodic(Some(pbox));
            list.build(&centers, &reach, 0.1);
            let mut ours: Vec<(u32, u32, [i32; 2])> = list
                .pairs()
                .iter()
                .zip(list.shifts())
                .map(|(&(i, j), &s)| (i, j, s))
                .collect();
            let mut brute = vec![];
            let r = 8;
            for i in 0..n {
                for k in 0..n {
                    for sy in -r..=r {
                        for sx in -r..=r {
                            let s = [sx * periodic[0] as i32, sy * periodic[1] as i32];
                            if s != [sx, sy] {
                                continue;
                            }
                            let keep = if s == [0, 0] {
                                k > i
                            } else {
                                lists_image_pair(i, k, s)
                            };
                            let d = centers[i] - pbox.image_of(centers[k], s);
                            let lim = (reach[i] + reach[k] + 0.1 + 0.3) * (1.0 + 1e-12);
                            if keep && d.norm() <= lim {
                                brute.push((i as u32, k as u32, s));
                            }
                        }
                    }
                }
            }
            ours.sort_unstable();
            brute.sort_unstable();
            assert_eq!(ours, brute, "case {case}: box {side}, {n} bodies");
        }
    }

    #[test]
    fn matches_brute_force() {
        // deterministic pseudo-random cloud
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 400;
        let centers: Vec<_> = (0..n)
            .map(|_| Vector2::new(rnd() * 30.0, rnd() * 20.0))
            .collect();
        let reach: Vec<_> = (0..n).map(|_| 0.2 + rnd() * 0.8).collect();
        let mut list = VerletList::new(0.3);
        list.build(&centers, &reach, 0.1);
        let mut brute = vec![];
        for i in 0..n {
            for j in i + 1..n {
                let lim = (reach[i] + reach[j] + 0.4) * (1.0 + 1e-12);
                if (centers[i] - centers[j]).norm_squared() <= lim * lim {
                    brute.push((i as u32, j as u32));
                }
            }
        }
        assert!(!brute.is_empty());
        assert_eq!(list.pairs(), &brute[..]);
    }

    /// The pairs of the rule by brute force, in the list's order.
    fn brute(centers: &[Vector2<f64>], reach: &[f64], extra: f64) -> Vec<(u32, u32)> {
        let mut out = vec![];
        for i in 0..centers.len() {
            for j in i + 1..centers.len() {
                let lim = (reach[i] + reach[j] + extra) * (1.0 + 1e-12);
                if super::within(centers[i] - centers[j], lim) {
                    out.push((i as u32, j as u32));
                }
            }
        }
        out
    }

    #[test]
    fn any_finite_coordinates_and_non_finite_centres() {
        let v = Vector2::new;
        let m = f64::MAX;
        let cases: Vec<Vec<Vector2<f64>>> = vec![
            // the span overflows: 2e308
            vec![v(-1e308, 0.0), v(1e308, 0.0)],
            vec![
                v(-m, -m),
                v(m, m),
                v(-m, m),
                v(m, -m),
                v(0.0, 0.0),
                v(0.5, 0.0),
            ],
            // close pairs at the edges of the range, and a cluster near the origin
            vec![
                v(m, m),
                v(m - 1e292, m),
                v(-m, 0.0),
                v(-m, 0.3),
                v(0.0, 0.0),
                v(0.2, 0.1),
                v(1e-300, 0.0),
            ],
            // non-finite centres pair with nobody, also when no finite centre is left
            vec![
                v(f64::NAN, 0.0),
                v(0.0, 0.0),
                v(0.1, f64::INFINITY),
                v(0.3, 0.0),
            ],
            vec![
                v(f64::NAN, f64::NAN),
                v(f64::INFINITY, 0.0),
                v(f64::NEG_INFINITY, 1.0),
            ],
            // everything at one point
            vec![v(3.0, -2.0); 50],
        ];
        for centers in cases {
            let reach = vec![0.5; centers.len()];
            let mut list = VerletList::new(0.1);
            list.build(&centers, &reach, 0.1);
            assert_eq!(
                list.pairs(),
                &brute(&centers, &reach, 0.2)[..],
                "{centers:?}"
            );
            let mut order = list.cell_order().to_vec();
            order.sort_unstable();
            assert!(order.iter().copied().eq(0..centers.len() as u32));
        }
        // reaches whose squares overflow
        let centers = vec![v(0.0, 0.0), v(1e200, 0.0), v(-1e300, 0.0), v(1e308, 1e308)];
        let reach = vec![1e200; 4];
        let mut list = VerletList::new(0.0);
        list.build(&centers, &reach, 0.0);
        assert_eq!(list.pairs(), &[(0, 1)]);
    }
}
