//! Friction history: one tangential spring per pair of bodies, keyed by the bodies' stable ids.
//!
//! The ids are the caller's (a [`super::ForceField`] numbers bodies 0, 1, … unless given
//! others; the Rapier stage gives each grain an id at registration that it keeps until it is
//! removed), so a spring survives Verlet rebuilds, changes of the chosen contacts, spatial
//! reordering of the force stage and the registration or removal of other bodies. A spring
//! lives while its pair keeps touching (an applied contact with elastic overlap): an
//! evaluation in which the pair does not touch drops it, as LAMMPS resets it.

use nalgebra::Vector2;

/// A tangential spring kept across steps.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Spring {
    /// Stable ids of the two bodies, lower first.
    pub ids: (u64, u64),
    /// In a periodic box, the shift (in periods) of the second body's image as seen from the
    /// first: a pair can touch through several images at once, each with its spring; [0, 0]
    /// for a direct pair.
    pub shift: [i32; 2],
    /// Tangential displacement ξ, seen from the body of the lower id (the other body's spring
    /// is −ξ).
    pub xi: Vector2<f64>,
}

impl Spring {
    /// The spring of the pair (`a`, `b`'s image at `shift`) with ξ seen from `a`, stored in
    /// the store's orientation (lower id first).
    pub fn new(a: u64, b: u64, shift: [i32; 2], xi: Vector2<f64>) -> Self {
        if a <= b {
            Self {
                ids: (a, b),
                shift,
                xi,
            }
        } else {
            Self {
                ids: (b, a),
                shift: [-shift[0], -shift[1]],
                xi: -xi,
            }
        }
    }

    fn key(&self) -> ((u64, u64), [i32; 2]) {
        (self.ids, self.shift)
    }
}

/// The springs of the last evaluation, sorted by ids, so lookups are binary searches.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HistoryStore {
    springs: Vec<Spring>,
}

impl HistoryStore {
    /// Heap bytes held.
    pub fn memory_bytes(&self) -> usize {
        super::par::heap_bytes(&self.springs)
    }

    /// Number of live springs.
    pub fn len(&self) -> usize {
        self.springs.len()
    }

    /// True if no spring is stored.
    pub fn is_empty(&self) -> bool {
        self.springs.is_empty()
    }

    /// The springs, sorted by ids.
    pub fn springs(&self) -> &[Spring] {
        &self.springs
    }

    /// The spring ξ of the pair of bodies with ids `a` and `b` (either order), seen from `a`.
    #[inline]
    pub fn lookup(&self, a: u64, b: u64) -> Option<Vector2<f64>> {
        self.lookup_image(a, b, [0, 0])
    }

    /// The spring ξ, seen from `a`, of the pair of `a` with the image of `b` at `shift`.
    #[inline]
    pub fn lookup_image(&self, a: u64, b: u64, shift: [i32; 2]) -> Option<Vector2<f64>> {
        let probe = Spring::new(a, b, shift, Vector2::zeros());
        let key = probe.key();
        let k = self.springs.binary_search_by(|s| s.key().cmp(&key)).ok()?;
        let xi = self.springs[k].xi;
        Some(if a <= b { xi } else { -xi })
    }

    /// Replaces the store by the springs written by an evaluation (in any order; sorted here
    /// unless they already are, which is the case when the pairs were visited in id order).
    pub(crate) fn replace_from<'a>(&mut self, parts: impl Iterator<Item = &'a [Spring]>) {
        self.springs.clear();
        for p in parts {
            self.springs.extend_from_slice(p);
        }
        if !self.springs.windows(2).all(|w| w[0].key() < w[1].key()) {
            self.springs.sort_unstable_by_key(|s| s.key());
        }
    }

    /// Replaces the store by `springs` (for restoring a saved state); duplicate pairs keep
    /// the last one given.
    pub fn set(&mut self, springs: impl IntoIterator<Item = Spring>) {
        self.springs.clear();
        self.springs.extend(
            springs
                .into_iter()
                .map(|s| Spring::new(s.ids.0, s.ids.1, s.shift, s.xi)),
        );
        self.springs.sort_by_key(|s| s.key());
        self.springs.reverse();
        self.springs.dedup_by_key(|s| s.key());
        self.springs.reverse();
    }
}

/// A pair's spring as the pair routine sees it: ξ from the last evaluation (zero if the pair
/// had none), the tangential stiffness and the time step by which it advances (0 at a setup
/// evaluation: springs do not stretch).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringInput {
    /// ξ seen from body i of the pair.
    pub xi: Vector2<f64>,
    /// Tangential stiffness k_t (≥ 0).
    pub k_t: f64,
    /// Time step of the stretch.
    pub dt: f64,
}
