//! Candidate pairs: a Verlet list with a skin, built from a cell list and reused across steps.

use nalgebra::Vector2;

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
    anchor: Vec<Vector2<f64>>,
    builds: u64,
    // cell-list scratch, reused
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    order: Vec<u32>,
    fill: Vec<u32>,
}

impl VerletList {
    /// An empty list with the given skin (>= 0).
    pub fn new(skin: f64) -> Self {
        Self {
            skin: if skin.is_finite() { skin.max(0.0) } else { 0.0 },
            ..Default::default()
        }
    }

    /// The current candidate pairs, (i, j) with i < j, in lexicographic order.
    pub fn pairs(&self) -> &[(u32, u32)] {
        &self.pairs
    }

    /// Heap bytes held (pairs, anchors and the cell-list scratch).
    pub fn memory_bytes(&self) -> usize {
        use super::par::heap_bytes;
        heap_bytes(&self.pairs)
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

    /// Forces a rebuild at the next [`Self::update`].
    pub fn invalidate(&mut self) {
        self.anchor.clear();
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
        self.anchor.clear();
        self.anchor.extend_from_slice(centers);
        let n = centers.len();
        if n < 2 {
            return;
        }
        let finite = |c: &Vector2<f64>| c.x.is_finite() && c.y.is_finite();
        let max_reach = reach.iter().cloned().fold(0.0, f64::max);
        let mut lo = Vector2::new(f64::INFINITY, f64::INFINITY);
        let mut hi = Vector2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for c in centers.iter().filter(|c| finite(c)) {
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
        // Non-finite centres go to an extra cell (index `ncell`) that no one visits.
        self.cell_of.clear();
        self.cell_of.extend(centers.iter().map(|c| {
            if !finite(c) {
                return ncell as u32;
            }
            let cx = (((0.5 * c.x - half_lo.x) / half) as usize).min(nx - 1);
            let cy = (((0.5 * c.y - half_lo.y) / half) as usize).min(ny - 1);
            (cy * nx + cx) as u32
        }));
        // Counting sort of the bodies by cell.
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
        let limit_base = extra + self.skin;
        for i in 0..n {
            let ci = self.cell_of[i] as usize;
            if ci == ncell {
                continue;
            }
            let (cx, cy) = ((ci % nx) as isize, (ci / nx) as isize);
            let first = self.pairs.len();
            for dy in -1..=1isize {
                let y = cy + dy;
                if y < 0 || y >= ny as isize {
                    continue;
                }
                for dx in -1..=1isize {
                    let x = cx + dx;
                    if x < 0 || x >= nx as isize {
                        continue;
                    }
                    let c = y as usize * nx + x as usize;
                    for &j in
                        &self.order[self.cell_start[c] as usize..self.cell_start[c + 1] as usize]
                    {
                        let j = j as usize;
                        if j <= i {
                            continue;
                        }
                        // A relative hair of slack: the pair routine applies the exact rule.
                        let lim = (reach[i] + reach[j] + limit_base) * (1.0 + 1e-12);
                        if within(centers[i] - centers[j], lim) {
                            self.pairs.push((i as u32, j as u32));
                        }
                    }
                }
            }
            self.pairs[first..].sort_unstable();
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
