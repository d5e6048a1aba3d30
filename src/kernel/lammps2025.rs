//! The LAMMPS 22 Jul 2025 law (`pair_style body/rounded/polygon`), quirks included.
//!
//! Section numbers refer to the project's design note on the 2025 binary. Every rule here
//! is deliberate, including the ones that break Newton's third law: this model exists to
//! equal LAMMPS, not to be good physics.

use nalgebra::Vector2;

use super::contact::{self, ContactKind, ContactRecord, EdgeFeature};
use super::law::{self, EPS};
pub use super::pair::{PairBody, PairResult};
use super::params::{PairCoeff, PairStyle};

/// A vertex–edge contact waiting for resolution (§2.5d, §2.7).
#[derive(Debug, Clone, Copy)]
pub struct PendingContact {
    /// True if the vertex owner is body i.
    vertex_on_i: bool,
    vertex: usize,
    edge: usize,
    /// Vertex position (x_v).
    x_v: Vector2<f64>,
    /// Foot point on the edge's centerline (x_e).
    x_e: Vector2<f64>,
    separation: f64,
    normal_law: f64,
    /// Normal-law force on the vertex owner (what LAMMPS stores in the slots).
    stored: Vector2<f64>,
}

/// Reusable scratch of the pair routine, so that the force loop never allocates.
#[derive(Debug, Clone, Default)]
pub struct PairScratch {
    contacts: Vec<PendingContact>,
}

impl PairScratch {
    /// Heap bytes held.
    pub(crate) fn memory_bytes(&self) -> usize {
        super::par::heap_bytes(&self.contacts)
    }
}

/// Evaluates one pair (i < j by index) with the 2025 rules; `records` receives every
/// interaction when given.
pub fn evaluate_pair(
    bi: &PairBody,
    bj: &PairBody,
    style: &PairStyle,
    coeff: &PairCoeff,
    scratch: &mut PairScratch,
    records: Option<&mut Vec<ContactRecord>>,
) -> PairResult {
    let out = PairResult::default();
    // §1.3: the geometric skip rule (strict >: equality interacts).
    let r = (bi.center - bj.center).norm();
    let reach_i = bounding(bi);
    let reach_j = bounding(bj);
    if r > reach_i + reach_j + style.cutoff {
        return out;
    }
    // Far apart along the centre line: no vertex is within reach of the other body.
    if bi.separated_from(bj, r, bi.rr + bj.rr + style.cutoff) {
        return out;
    }
    evaluate_pair_exhaustive(bi, bj, style, coeff, scratch, records)
}

/// [`evaluate_pair`] without the separating-axis shortcut (kept to test that the shortcut
/// never changes a result).
fn evaluate_pair_exhaustive(
    bi: &PairBody,
    bj: &PairBody,
    style: &PairStyle,
    coeff: &PairCoeff,
    scratch: &mut PairScratch,
    mut records: Option<&mut Vec<ContactRecord>>,
) -> PairResult {
    let mut out = PairResult::default();
    if bi.is_disk() && bj.is_disk() {
        disk_disk(bi, bj, style, coeff, &mut out, records);
        return out;
    }
    scratch.contacts.clear();
    vertices_against_edges(bi, bj, true, style, coeff, scratch, &mut out, &mut records);
    vertices_against_edges(bj, bi, false, style, coeff, scratch, &mut out, &mut records);
    resolve_contacts(bi, bj, style, scratch, &mut out, records);
    out
}

fn bounding(b: &PairBody) -> f64 {
    if b.is_disk() {
        b.rr
    } else {
        b.er + b.rr
    }
}

/// §2.4: disk–disk, damped on centre velocities when in contact; no friction, no torque.
fn disk_disk(
    bi: &PairBody,
    bj: &PairBody,
    style: &PairStyle,
    coeff: &PairCoeff,
    out: &mut PairResult,
    records: Option<&mut Vec<ContactRecord>>,
) {
    let gap = contact::disk_disk(bi.center, bj.center, bi.rr + bj.rr);
    let (f, e) = law::shift_normal_law(gap.separation, coeff.k_n, coeff.k_na, style.cutoff);
    let f_law = law::along(gap.delta, gap.dist, f);
    let mut f_n = f_law;
    let mut f_t = Vector2::zeros();
    if gap.separation <= EPS * bi.rr.min(bj.rr) {
        let (v_n, v_t) = law::split_velocity(bi.velocity - bj.velocity, gap.delta);
        let (dn, dt) = law::viscous_damping(v_n, v_t, style.c_n, style.c_t);
        f_n += dn;
        f_t = dt;
    }
    let total = f_n + f_t;
    out.force_i += total;
    out.force_j -= total;
    out.energy += e;
    if let Some(rec) = records {
        let normal = contact::unit_or_zero(gap.delta);
        rec.push(ContactRecord {
            kind: ContactKind::DiskDisk,
            body_a: bi.index,
            body_b: bj.index,
            point_a: bi.center,
            point_b: bj.center,
            separation: gap.separation,
            normal_law: f,
            force_normal: f_n,
            force_tangential: f_t,
            applied: true,
            spring: Vector2::zeros(),
            normal,
            point: contact::surface_midpoint(bi.center, bj.center, normal, bi.rr, bj.rr),
            shift: [0, 0],
        });
    }
}

/// §2.5: vertices of `a` against every edge of `b` (no convexity shortcut, no break).
#[allow(clippy::too_many_arguments)]
fn vertices_against_edges(
    a: &PairBody,
    b: &PairBody,
    a_is_i: bool,
    style: &PairStyle,
    coeff: &PairCoeff,
    scratch: &mut PairScratch,
    out: &mut PairResult,
    records: &mut Option<&mut Vec<ContactRecord>>,
) {
    let nedges = b.num_edges();
    if nedges == 0 {
        return;
    }
    let cd = a.rr + b.rr;
    let eps_rmin = EPS * a.rr.min(b.rr);
    let pretest = b.er + b.rr + a.rr + style.cutoff;
    // §2.5c: the vertex–vertex force is applied only from the lower tag, or from a disk.
    let vv_applies = a.index < b.index || a.is_disk();
    for (ia, &p_a) in a.verts.iter().enumerate() {
        // (a) enclosing-circle pre-test (squared first; the exact test only near the edge).
        let d2 = (p_a - b.center).norm_squared();
        let p2 = pretest * pretest;
        if d2 > p2 * (1.0 + 1e-9) || (d2 >= p2 * (1.0 - 1e-9) && d2.sqrt() > pretest) {
            continue;
        }
        for e in 0..nedges {
            let (p1, p2) = b.edge(e);
            match contact::vertex_edge(p_a, p1, p2, &b.edges[e], cd, style.cutoff, eps_rmin) {
                EdgeFeature::None => {}
                EdgeFeature::Start(gap) => vertex_vertex(
                    a, b, a_is_i, p_a, p1, gap, vv_applies, style, coeff, out, records,
                ),
                EdgeFeature::End(gap) => vertex_vertex(
                    a, b, a_is_i, p_a, p2, gap, vv_applies, style, coeff, out, records,
                ),
                EdgeFeature::Interior { foot, dist } => {
                    let sep = dist - cd;
                    let (f, en) = law::shift_normal_law(sep, coeff.k_n, coeff.k_na, style.cutoff);
                    out.energy += en;
                    let force = law::along(p_a - foot, dist, f);
                    if dist < cd + eps_rmin {
                        // A contact: forces wait for resolution (§2.7).
                        scratch.contacts.push(PendingContact {
                            vertex_on_i: a_is_i,
                            vertex: ia,
                            edge: e,
                            x_v: p_a,
                            x_e: foot,
                            separation: sep,
                            normal_law: f,
                            stored: force,
                        });
                    } else {
                        // Cohesive zone: applied at once, B's lever to the foot point h.
                        out.add(a_is_i, force, p_a - a.center);
                        out.add(!a_is_i, -force, foot - b.center);
                        if let Some(rec) = records.as_deref_mut() {
                            rec.push(record(
                                a,
                                b,
                                ContactKind::VertexEdge,
                                p_a,
                                foot,
                                sep,
                                f,
                                force,
                                true,
                            ));
                        }
                    }
                }
            }
        }
    }
}

/// §2.5c: a vertex–vertex interaction; energy always, force only if `applies`. Never damped.
#[allow(clippy::too_many_arguments)]
fn vertex_vertex(
    a: &PairBody,
    b: &PairBody,
    a_is_i: bool,
    p_a: Vector2<f64>,
    p_b: Vector2<f64>,
    gap: contact::Gap,
    applies: bool,
    style: &PairStyle,
    coeff: &PairCoeff,
    out: &mut PairResult,
    records: &mut Option<&mut Vec<ContactRecord>>,
) {
    // `gap` = contact::vertex_vertex(p_a, p_b, rr_a + rr_b), measured by the end test.
    let (f, e) = law::shift_normal_law(gap.separation, coeff.k_n, coeff.k_na, style.cutoff);
    out.energy += e;
    let force = law::along(gap.delta, gap.dist, f);
    if applies {
        out.add(a_is_i, force, p_a - a.center);
        out.add(!a_is_i, -force, p_b - b.center);
    }
    if let Some(rec) = records.as_deref_mut() {
        let shown = if applies { force } else { Vector2::zeros() };
        rec.push(record(
            a,
            b,
            ContactKind::VertexVertex,
            p_a,
            p_b,
            gap.separation,
            f,
            shown,
            applies,
        ));
    }
}

#[allow(clippy::too_many_arguments)]
fn record(
    a: &PairBody,
    b: &PairBody,
    kind: ContactKind,
    point_a: Vector2<f64>,
    point_b: Vector2<f64>,
    separation: f64,
    normal_law: f64,
    force: Vector2<f64>,
    applied: bool,
) -> ContactRecord {
    ContactRecord {
        kind,
        body_a: a.index,
        body_b: b.index,
        point_a,
        point_b,
        separation,
        normal_law,
        force_normal: force,
        force_tangential: Vector2::zeros(),
        applied,
        spring: Vector2::zeros(),
        normal: contact::unit_or_zero(point_a - point_b),
        point: contact::surface_midpoint(
            point_a,
            point_b,
            contact::unit_or_zero(point_a - point_b),
            a.rr,
            b.rr,
        ),
        shift: [0, 0],
    }
}

/// §2.7 contact separation δ_a(c1, c2): distance of c2's vertex from c1's normal line; the
/// branch threshold uses the rounded radius of c1's vertex owner only (a 2025 quirk).
fn contact_separation(c1: &PendingContact, c2: &PendingContact, rr_owner_c1: f64) -> f64 {
    let (x1, y1) = (c1.x_v.x, c1.x_v.y);
    let (x2, y2) = (c1.x_e.x, c1.x_e.y);
    let (x3, y3) = (c2.x_v.x, c2.x_v.y);
    if (x2 - x1).abs() > EPS * rr_owner_c1 {
        let slope = (y2 - y1) / (x2 - x1);
        (y1 - slope * x1 - y3 + slope * x3).abs() / (1.0 + slope * slope).sqrt()
    } else {
        (x1 - x3).abs()
    }
}

/// §2.7: one contact gets force with j_a = 1; otherwise only the first pair (m, n) with
/// δ_a > 0, both scaled by j_a; with no such pair no contact gets any force.
fn resolve_contacts(
    bi: &PairBody,
    bj: &PairBody,
    style: &PairStyle,
    scratch: &PairScratch,
    out: &mut PairResult,
    mut records: Option<&mut Vec<ContactRecord>>,
) {
    let cs = &scratch.contacts;
    let mut chosen: [Option<usize>; 2] = [None, None];
    let mut j_a = 1.0;
    if cs.len() == 1 {
        chosen[0] = Some(0);
    } else {
        'scan: for m in 0..cs.len() {
            let rr_owner = if cs[m].vertex_on_i { bi.rr } else { bj.rr };
            for n in m + 1..cs.len() {
                let delta_a = contact_separation(&cs[m], &cs[n], rr_owner);
                if delta_a > 0.0 {
                    j_a = law::contact_length_factor(delta_a, style.delta_ua);
                    chosen = [Some(m), Some(n)];
                    break 'scan;
                }
            }
        }
    }
    for (k, c) in cs.iter().enumerate() {
        let applied = chosen.contains(&Some(k));
        let (f_normal, f_tangential) = if applied {
            contact_forces(bi, bj, cs, k, j_a, style, out)
        } else {
            (Vector2::zeros(), Vector2::zeros())
        };
        if let Some(rec) = records.as_deref_mut() {
            let (a, b) = if c.vertex_on_i { (bi, bj) } else { (bj, bi) };
            rec.push(ContactRecord {
                force_tangential: f_tangential,
                ..record(
                    a,
                    b,
                    ContactKind::VertexEdge,
                    c.x_v,
                    c.x_e,
                    c.separation,
                    c.normal_law,
                    f_normal,
                    applied,
                )
            });
        }
    }
}

/// §2.8 contact_forces: the stored (slot) forces scaled by (j_a + mu), plus damping on the
/// point velocities of x_v and x_e. Slots are overwritten per vertex and per edge, so the
/// vertex force is that of the *last* contact of the same vertex, and the edge force that of
/// the last contact of the same edge. Returns the normal and tangential parts on the vertex owner.
fn contact_forces(
    bi: &PairBody,
    bj: &PairBody,
    cs: &[PendingContact],
    k: usize,
    j_a: f64,
    style: &PairStyle,
    out: &mut PairResult,
) -> (Vector2<f64>, Vector2<f64>) {
    let c = &cs[k];
    let (a, b) = if c.vertex_on_i { (bi, bj) } else { (bj, bi) };
    let slot_vertex = cs
        .iter()
        .rev()
        .find(|o| o.vertex_on_i == c.vertex_on_i && o.vertex == c.vertex)
        .map_or(c.stored, |o| o.stored);
    let slot_edge = -cs
        .iter()
        .rev()
        .find(|o| o.vertex_on_i == c.vertex_on_i && o.edge == c.edge)
        .map_or(c.stored, |o| o.stored);
    let v_a = law::point_velocity(a.velocity, a.omega, c.x_v - a.center);
    let v_b = law::point_velocity(b.velocity, b.omega, c.x_e - b.center);
    let (v_n, v_t) = law::split_velocity(v_a - v_b, c.x_v - c.x_e);
    let (f_n, f_t) = law::viscous_damping(v_n, v_t, style.c_n, style.c_t);
    // "Friction" in the 2025 law is mu times the stored normal force, along the normal.
    let scale = j_a + style.mu;
    let on_a = scale * slot_vertex + f_n;
    out.add(c.vertex_on_i, on_a + f_t, c.x_v - a.center);
    out.add(
        !c.vertex_on_i,
        scale * slot_edge - f_n - f_t,
        c.x_e - b.center,
    );
    (on_a, f_t)
}
