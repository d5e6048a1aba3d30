//! The law dispatch: one candidate pair of memory slots evaluated by the scene's force law,
//! with its roles (i = the lower body index), scratch, springs and contact records.

use nalgebra::Vector2;

use crate::kernel::body::Twist;
use crate::kernel::contact::{ContactRecord, EdgeGeom};
use crate::kernel::develop::{self, Corrections, DevelopScratch, PairWork};
use crate::kernel::history::{HistoryStore, Spring, SpringInput};
use crate::kernel::lammps2025::{self, PairBody, PairResult, PairScratch};
use crate::kernel::params::{CoeffTable, FrictionHistory, Model, PairStyle};
use crate::kernel::periodic::PeriodicBox;

/// What one pair evaluation contributes (the work tallies only for the laws that keep them).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct PairOut {
    pub(super) r: PairResult,
    pub(super) work: PairWork,
}

/// Scratch and outputs of one chunk of pairs, reused across evaluations. Aligned to its own
/// cache lines: threads write the lengths of these vectors for every pair.
#[derive(Debug, Clone, Default)]
#[repr(align(128))]
pub(super) struct Chunk {
    /// Sum of the chunk's pair energies, in pair order.
    pub(super) energy: f64,
    pub(super) lammps: PairScratch,
    pub(super) develop: DevelopScratch,
    pub(super) contacts: Vec<ContactRecord>,
    pub(super) springs: Vec<Spring>,
    /// The vertices of an image body (periodic boxes).
    pub(super) image_verts: Vec<Vector2<f64>>,
}

/// Read-only view of everything a pair evaluation needs.
pub(super) struct PairContext<'a> {
    pub(super) model: Model,
    pub(super) style: &'a PairStyle,
    pub(super) coeffs: &'a CoeffTable,
    pub(super) history: Option<&'a FrictionHistory>,
    pub(super) history_dt: f64,
    pub(super) springs: &'a HistoryStore,
    pub(super) record: bool,
    pub(super) centers: &'a [Vector2<f64>],
    pub(super) world: &'a [Vector2<f64>],
    pub(super) edges: &'a [EdgeGeom],
    pub(super) vertex_start: &'a [u32],
    pub(super) rounded: &'a [f64],
    pub(super) enclosing: &'a [f64],
    pub(super) bound: &'a [f64],
    pub(super) body_type: &'a [u32],
    /// Body of each slot (empty: slot = body index).
    pub(super) body_of: &'a [u32],
    /// Stable id of each body, by body index (empty: id = body index).
    pub(super) ids: &'a [u64],
    /// Image counts by body index (empty: none).
    pub(super) images: &'a [[i32; 2]],
    /// The periodic box and the shift of each pair's second body (empty in open space).
    pub(super) pbox: Option<&'a PeriodicBox>,
    pub(super) shifts: &'a [[i32; 2]],
    pub(super) twists: &'a [Twist],
}

/// Evaluates the pair of slots (a, b) into `o` (side i = slot a) and the chunk's lists;
/// false (and `o` untouched) when the centres are beyond the geometric skip rule of both laws
/// (§1.3), where every output is zero. Roles follow the body index: the law sees the body of
/// lower index as i whatever the memory order.
#[inline]
pub(super) fn evaluate_one(
    ctx: &PairContext,
    pair: usize,
    a: usize,
    b: usize,
    chunk: &mut Chunk,
    o: &mut PairOut,
) -> bool {
    let body = |s: usize| ctx.body_of.get(s).map_or(s, |&k| k as usize);
    // An image pair (periodic box) has the roles LAMMPS gives it, listed; a direct pair has
    // i = the lower body index.
    let shift = ctx.shifts.get(pair).copied().unwrap_or([0, 0]);
    let image = shift != [0, 0];
    let swapped = !image && body(a) > body(b);
    let (i, j) = if swapped { (b, a) } else { (a, b) };
    let (tag_i, tag_j) = (body(i), body(j));
    {
        let center_j = match (image, ctx.pbox) {
            (true, Some(pbox)) => pbox.image_of(ctx.centers[j], shift),
            _ => ctx.centers[j],
        };
        // The laws' own test, r > bound_i + bound_j + cutoff, preceded by a squared one with
        // a slack far above rounding, so that far pairs cost no square root.
        let d2 = (ctx.centers[i] - center_j).norm_squared();
        let lim = ctx.bound[i] + ctx.bound[j] + ctx.style.cutoff;
        if d2 > lim * lim * (1.0 + 1e-9) {
            return false;
        }
        let bi = ctx.pair_body(i, tag_i);
        let mut bj = ctx.pair_body(j, tag_j);
        if image {
            // The image's vertices: its centre plus the body's displacements.
            let offset = center_j - ctx.centers[j];
            chunk.image_verts.clear();
            chunk
                .image_verts
                .extend(bj.verts.iter().map(|v| v + offset));
            bj.center = center_j;
        }
        let bj = if image {
            crate::kernel::pair::PairBody {
                verts: &chunk.image_verts,
                ..bj
            }
        } else {
            bj
        };
        let (ti, tj) = (ctx.body_type[i], ctx.body_type[j]);
        let coeff = ctx.coeffs.get(ti, tj);
        // The spring's key: the shift between the unwrapped bodies (a wrap keeps it).
        let image = |k: usize| ctx.images.get(k).copied().unwrap_or([0, 0]);
        let (im_i, im_j) = (image(tag_i), image(tag_j));
        let key_shift = [shift[0] + im_i[0] - im_j[0], shift[1] + im_i[1] - im_j[1]];
        let first_record = chunk.contacts.len();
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
            Model::LammpsDevelop | Model::Fraige => {
                let corrections = if ctx.model == Model::Fraige {
                    Corrections::FRAIGE
                } else {
                    Corrections::NONE
                };
                let id = |k: usize| ctx.ids.get(k).map_or(k as u64, |&v| v);
                let (id_i, id_j) = (id(tag_i), id(tag_j));
                let spring = ctx.history.map(|h| SpringInput {
                    // Found under the key it was stored with (a pair through a boundary
                    // has a non-zero shift even when neither body has wrapped).
                    xi: ctx
                        .springs
                        .lookup_image(id_i, id_j, key_shift)
                        .unwrap_or_else(Vector2::zeros),
                    k_t: h.k_t_for(ti, tj, coeff.k_n),
                    dt: ctx.history_dt,
                });
                let records = if ctx.record {
                    Some(&mut chunk.contacts)
                } else {
                    None
                };
                let out = develop::evaluate_pair(
                    &bi,
                    &bj,
                    ctx.style,
                    &coeff,
                    corrections,
                    &mut chunk.develop,
                    spring,
                    records,
                );
                o.r = out.result;
                o.work = out.work;
                if let Some(xi) = out.spring {
                    chunk.springs.push(Spring::new(id_i, id_j, key_shift, xi));
                }
            }
        }
        if key_shift != [0, 0] {
            for r in &mut chunk.contacts[first_record..] {
                r.shift = if r.body_a == tag_i {
                    key_shift
                } else {
                    [-key_shift[0], -key_shift[1]]
                };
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
    pub(super) fn pair_body(&self, k: usize, index: usize) -> PairBody<'a> {
        let (v0, v1) = (
            self.vertex_start[k] as usize,
            self.vertex_start[k + 1] as usize,
        );
        PairBody {
            index,
            center: self.centers[k],
            verts: &self.world[v0..v1],
            edges: &self.edges[v0..v0 + crate::kernel::shape::edge_count(v1 - v0)],
            rr: self.rounded[k],
            er: self.enclosing[k],
            velocity: self.twists[k].velocity,
            omega: self.twists[k].omega,
        }
    }
}
