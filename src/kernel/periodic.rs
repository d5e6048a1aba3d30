//! Periodic boxes: the box, the wrapping of bodies into it with image counts, and the images
//! through which bodies interact across a periodic boundary, as LAMMPS 22 Jul 2025 makes them
//! (`docs/periodic-lammps-notes.md`; `boundary p p p` and `p f p`).
//!
//! A non-periodic axis is unbounded: bodies leave the box there freely (LAMMPS's `f` boundary
//! would lose them instead), and its `lo`/`hi` only serve an export to LAMMPS.

use nalgebra::Vector2;

/// A box with periodic axes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PeriodicBox {
    /// Lower corner.
    pub lo: Vector2<f64>,
    /// Upper corner.
    pub hi: Vector2<f64>,
    /// Which axes (x, y) are periodic.
    pub periodic: [bool; 2],
}

/// Why a box is not valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BoxError {
    /// A bound is not finite.
    #[error("box: {0} is not finite")]
    NonFinite(&'static str),
    /// hi ≤ lo on an axis (or the length hi − lo overflows).
    #[error(
        "box: hi must be > lo with a finite length on every axis, got lo {lo}, hi {hi} ({axis})"
    )]
    Empty {
        /// "x" or "y".
        axis: &'static str,
        /// lo on that axis.
        lo: f64,
        /// hi on that axis.
        hi: f64,
    },
}

/// More shifts than this per axis (a box far smaller than the interaction reach) is refused
/// by the caller: the number of images grows as its square.
pub const MAX_IMAGES_PER_AXIS: i32 = 64;

impl PeriodicBox {
    /// A box, checked: finite bounds and hi > lo with a finite length on both axes.
    pub fn new(lo: Vector2<f64>, hi: Vector2<f64>, periodic: [bool; 2]) -> Result<Self, BoxError> {
        for (what, v) in [("lo", lo), ("hi", hi)] {
            if !(v.x.is_finite() && v.y.is_finite()) {
                return Err(BoxError::NonFinite(what));
            }
        }
        for (a, axis) in [(0, "x"), (1, "y")] {
            let l = hi[a] - lo[a];
            if !(l > 0.0 && l.is_finite()) {
                return Err(BoxError::Empty {
                    axis,
                    lo: lo[a],
                    hi: hi[a],
                });
            }
        }
        Ok(Self { lo, hi, periodic })
    }

    /// Whether some axis is periodic.
    pub fn any_periodic(&self) -> bool {
        self.periodic[0] || self.periodic[1]
    }

    /// The period L = hi − lo of each axis (LAMMPS's `prd`).
    pub fn length(&self) -> Vector2<f64> {
        self.hi - self.lo
    }

    /// Wraps a centre given outside the box into it as LAMMPS's `read_data` does (repeated
    /// periods, then x = max(x, lo)), counting the periods in `image`. Centres more than 2^20
    /// periods away (where LAMMPS would loop for ages) are put in the box by the exact
    /// floating-point remainder, and their image count saturates.
    pub fn wrap_initial(&self, x: Vector2<f64>, image: &mut [i32; 2]) -> Vector2<f64> {
        let mut x = x;
        let l = self.length();
        for a in 0..2 {
            if !self.periodic[a] || !x[a].is_finite() {
                continue;
            }
            let mut d = x[a] - self.lo[a];
            if !d.is_finite() {
                d = x[a].rem_euclid(l[a]) - self.lo[a].rem_euclid(l[a]);
            }
            let far = d / l[a];
            if far.abs() > (1u64 << 20) as f64 {
                image[a] = image[a].saturating_add(far.floor() as i32);
                x[a] = self.lo[a] + d.rem_euclid(l[a]);
            }
            let mut guard = 0;
            while x[a] < self.lo[a] && guard < 1 << 22 {
                x[a] += l[a];
                image[a] = image[a].saturating_sub(1);
                guard += 1;
            }
            while x[a] >= self.hi[a] && guard < 1 << 22 {
                x[a] -= l[a];
                image[a] = image[a].saturating_add(1);
                guard += 1;
            }
            x[a] = x[a].max(self.lo[a]);
        }
        x
    }

    /// One step of LAMMPS's `pbc()` (a body moves less than a period per step): x < lo gets
    /// L added, then x ≥ hi gets L taken away and x = max(x, lo), with the image counts.
    /// A body still outside the box after that (it moved more than a period in one step: a
    /// blow-up, a teleport) is wrapped the whole way, as [`Self::wrap_initial`] does.
    /// Returns whether the body was moved.
    #[inline]
    pub fn wrap_step(&self, x: &mut Vector2<f64>, image: &mut [i32; 2]) -> bool {
        let mut moved = false;
        let mut outside = false;
        for a in 0..2 {
            if !self.periodic[a] {
                continue;
            }
            let l = self.hi[a] - self.lo[a];
            if x[a] < self.lo[a] {
                x[a] += l;
                image[a] = image[a].saturating_sub(1);
                moved = true;
            }
            if x[a] >= self.hi[a] {
                x[a] -= l;
                x[a] = x[a].max(self.lo[a]);
                image[a] = image[a].saturating_add(1);
                moved = true;
            }
            outside |= x[a] < self.lo[a] || x[a] >= self.hi[a];
        }
        if outside {
            *x = self.wrap_initial(*x, image);
        }
        moved
    }

    /// The image of a point `s` periods away: each period one floating-point addition to the
    /// previous image coordinate ("images of images"), as LAMMPS's ghost atoms are made.
    #[inline]
    pub fn image_of(&self, x: Vector2<f64>, s: [i32; 2]) -> Vector2<f64> {
        let l = self.length();
        let mut p = x;
        for a in 0..2 {
            let step = if s[a] < 0 { -l[a] } else { l[a] };
            for _ in 0..s[a].unsigned_abs() {
                p[a] += step;
            }
        }
        p
    }

    /// The shifts to consider on each axis for interactions within `reach`: |s| ≤ ⌈reach / L⌉
    /// + 1 on a periodic axis, 0 on the other.
    pub fn shift_range(&self, reach: f64) -> [i32; 2] {
        let l = self.length();
        let mut r = [0; 2];
        for a in 0..2 {
            if self.periodic[a] {
                let n = (reach / l[a]).ceil() + 1.0;
                r[a] = if n.is_finite() {
                    (n as i64).clamp(1, i32::MAX as i64) as i32
                } else {
                    i32::MAX
                };
            }
        }
        r
    }
}

/// Whether LAMMPS's half neighbour list (`newton on`, `nsq`) holds the pair of the local body
/// `i` with the image of body `k` at shift `s ≠ 0`, by tag parity (tags = index + 1): for
/// k > i when i + k is even, for k < i when it is odd, and for a self-image (k = i) when
/// s_y > 0 or (s_y = 0 and s_x > 0). Each geometric image pair is so listed once, with its
/// role: the local body is i.
#[inline]
pub fn lists_image_pair(i: usize, k: usize, s: [i32; 2]) -> bool {
    use std::cmp::Ordering;
    match k.cmp(&i) {
        Ordering::Equal => s[1] > 0 || (s[1] == 0 && s[0] > 0),
        Ordering::Greater => (i + k) % 2 == 0,
        Ordering::Less => (i + k) % 2 == 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_image_pair_is_listed_once() {
        for i in 0..5usize {
            for k in 0..5usize {
                for sx in -2..=2 {
                    for sy in -2..=2 {
                        let s = [sx, sy];
                        if s == [0, 0] {
                            continue;
                        }
                        // The same geometric pair seen from k: i's image at −s.
                        let a = lists_image_pair(i, k, s);
                        let b = lists_image_pair(k, i, [-sx, -sy]);
                        assert!(a ^ b, "{i} {k} {s:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn wrapping_follows_lammps() {
        let b = PeriodicBox::new(
            Vector2::new(-6.0, -6.0),
            Vector2::new(6.0, 6.0),
            [true, false],
        )
        .unwrap();
        let mut im = [0, 0];
        let x = b.wrap_initial(Vector2::new(-6.0 - 2.5 * 12.0, 100.0), &mut im);
        assert_eq!(im, [-3, 0]);
        assert!((x.x - 0.0).abs() < 1e-12 && x.y == 100.0);
        let mut p = Vector2::new(6.0, 0.0);
        let mut im = [0, 0];
        assert!(b.wrap_step(&mut p, &mut im));
        assert_eq!((p.x, im), (-6.0, [1, 0]));
        let huge = b.wrap_initial(Vector2::new(1e300, 0.0), &mut [0, 0]);
        assert!(huge.x >= -6.0 && huge.x < 6.0);
        assert_eq!(
            b.image_of(Vector2::new(0.1, 0.2), [2, 0]).x,
            0.1 + 12.0 + 12.0
        );
    }
}
