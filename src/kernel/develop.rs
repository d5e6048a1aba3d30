//! The Fraige law as the rewritten LAMMPS pair style computes it (`Model::LammpsDevelop`,
//! exactly), and the project's corrected form of it (`Model::Fraige`, the default): the same
//! rules except the rows of [`Corrections`], each shown by a test.
//!
//! Per pair of bodies (Fraige, Langston, Matchett, Dodds, Particuology 6, 455, 2008):
//! 1. **Two disks** (`disk_disk`): one normal force along the line of centres; damping and
//!    friction once the surfaces touch.
//! 2. **Otherwise** every vertex of each body is measured against the nearest point of the
//!    other body's core ([`super::nearest`]); a vertex–vertex interaction counts once, and only
//!    if each vertex is the other's nearest feature (`vertex_against_core`). An interaction
//!    with R ≥ EPS·rmin is a *cohesive-zone* interaction: its unscaled cohesion acts at once,
//!    at the two core points. One with R < EPS·rmin is a *contact*.
//! 3. **Applied contacts** (`choose_contacts`): of the contacts, the two farthest apart
//!    along the first one's tangent (δ_a, measured between vertex positions), whose distance
//!    scales the cohesion by j_a = max(δ_a/(2·delta_ua), 1) (Eq. 5); else the deepest. A third
//!    contact gets neither force nor energy.
//! 4. **Contact force** (`contact_force`): f_e + j_a·f_c along the normal (Eq. 1, the normal
//!    law in [`super::law::normal_force`]), at the contact point midway between the rounded
//!    surfaces; damping −c_n·v_n − c_t·v_t there; friction (Eq. 4)
//!    −min(μ·f_e, c_t·|v_t|)·v̂_t (`damping_friction`).
//! 5. **Friction history** (`spring_friction`): instead of the Coulomb term, one tangential
//!    spring per pair at the elastic-force-weighted contact point, rotated into the new tangent
//!    plane keeping its length, stretched by v_t·dt, capped at μ·Σf_e.
//! 6. **Work**: the j_a excess (w_ja) and damping + friction (w_diss), per body, for the
//!    tallies of [`super::forces::WorkTally`].
//!
//! Every force acts on one body and, opposite, on the other at the same point (or, for a
//! cohesive-zone interaction, along the line joining its two points), so linear and angular
//! momentum are conserved.

use nalgebra::Vector2;

use super::contact::{ContactKind, ContactRecord};
use super::history::SpringInput;
use super::law::{self, EFF_CONTACTS, EPS};
use super::nearest::{nearest_point, Nearest};
use super::pair::{PairBody, PairResult};
use super::params::{PairCoeff, PairStyle};

/// Where the corrected law (`fraige`) departs from the rewritten LAMMPS law
/// (`lammps-develop`). Each field is one row of the README's corrections table, with the test
/// that shows the difference on both laws and the closed form it restores.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Corrections {
    /// Without history, the pair's one Coulomb friction force (at the deepest applied contact)
    /// is capped by μ·Σf_e over the applied contacts, the pair's elastic normal force, as the
    /// spring of the history branch is: a face-on block on an incline then slides at
    /// a = g(sin θ − μ cos θ) − (its viscous terms)/m. LAMMPS develop caps it by the deepest
    /// contact's f_e alone: half of μ·N for a block resting face-on on two equally loaded
    /// contacts.
    pub pair_coulomb_cap: bool,
    /// The normal of a vertex in front of an edge's interior is the edge's outward normal
    /// (a rod's perpendicular), not (p − h)/|p − h|: the same in exact arithmetic, but exact
    /// when p is within rounding of the core, where LAMMPS's quotient is rounding noise (and
    /// LAMMPS aborts at distance 0): the force is continuous across the core's surface.
    pub edge_normals: bool,
    /// The contact length δ_a of two contacts is the larger of their distances along either
    /// one's tangent, not along the first one's: which body of the pair plays i (its contacts
    /// come first) then no longer decides the applied pair and j_a. LAMMPS develop's
    /// |t̂_first·(x_v,2 − x_v,1)| differs for contacts with different normals, so its forces
    /// depend on the bodies' numbering (22.7 of a dense random packing's forces in the develop
    /// oracle itself, with the roles swapped).
    pub symmetric_contact_length: bool,
}

impl Corrections {
    /// None: exactly the rewritten LAMMPS law.
    pub const NONE: Self = Self {
        pair_coulomb_cap: false,
        edge_normals: false,
        symmetric_contact_length: false,
    };
    /// All of them: the `fraige` law.
    pub const FRAIGE: Self = Self {
        pair_coulomb_cap: true,
        edge_normals: true,
        symmetric_contact_length: true,
    };
}

/// A contact (R < EPS·rmin) waiting for the choice of the applied ones.
#[derive(Debug, Clone, Copy)]
struct Contact {
    /// True if the vertex owner is body i of the pair.
    owner_is_i: bool,
    /// Vertex position x_v on the owner's core.
    x_v: Vector2<f64>,
    /// Nearest point x_e of the other body's core.
    x_e: Vector2<f64>,
    /// Unit normal from x_e toward x_v.
    n: Vector2<f64>,
    /// Elastic (≥ 0) and cohesive (≤ 0) scalar normal forces at j_a = 1.
    fe: f64,
    fc: f64,
    separation: f64,
    energy: f64,
    vertex_vertex: bool,
}

/// Reusable scratch of the pair routine (no allocation per pair once grown).
#[derive(Debug, Clone, Default)]
pub struct DevelopScratch {
    contacts: Vec<Contact>,
}

impl DevelopScratch {
    /// Heap bytes held.
    pub(crate) fn memory_bytes(&self) -> usize {
        super::par::heap_bytes(&self.contacts)
    }
}

/// Non-conservative parts of a pair's forces, per body, for the work tallies (body j gets the
/// opposite forces).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairWork {
    /// (j_a − 1)·cohesive force on i.
    pub ja_force_i: Vector2<f64>,
    /// Torque of the j_a excess on i.
    pub ja_torque_i: f64,
    /// Torque of the j_a excess on j.
    pub ja_torque_j: f64,
    /// Damping + friction force on i.
    pub diss_force_i: Vector2<f64>,
    /// Damping + friction torque on i.
    pub diss_torque_i: f64,
    /// Damping + friction torque on j.
    pub diss_torque_j: f64,
}

impl PairWork {
    /// The same tallies seen from the other side (body i and body j exchanged).
    pub fn swapped(self) -> Self {
        Self {
            ja_force_i: -self.ja_force_i,
            ja_torque_i: self.ja_torque_j,
            ja_torque_j: self.ja_torque_i,
            diss_force_i: -self.diss_force_i,
            diss_torque_i: self.diss_torque_j,
            diss_torque_j: self.diss_torque_i,
        }
    }
}

/// Everything one pair evaluation produces: forces and energy, the work tallies, and (with
/// history) the pair's spring after the evaluation (`None`: the pair does not touch, the
/// spring is dropped).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairOutput {
    /// Forces, torques and energy.
    pub result: PairResult,
    /// Non-conservative parts.
    pub work: PairWork,
    /// The spring ξ (seen from body i) after the evaluation, if the pair touches.
    pub spring: Option<Vector2<f64>>,
}

/// The pair's running sums: forces, tallies and the spring's weighted contact data.
struct Sums<'a> {
    bi: &'a PairBody<'a>,
    bj: &'a PairBody<'a>,
    out: PairOutput,
    /// Σf_e, Σf_e·x_c, Σ±f_e·v_t, Σ±f_e·n over the touching applied contacts (history).
    fn_sum: f64,
    pc_sum: Vector2<f64>,
    vt_sum: Vector2<f64>,
    n_sum: Vector2<f64>,
}

impl Sums<'_> {
    /// Force `f` on the vertex owner (`on_i`: body i) at `p_owner`, −f on the other at
    /// `p_other`.
    fn apply(&mut self, on_i: bool, f: Vector2<f64>, p_owner: Vector2<f64>, p_other: Vector2<f64>) {
        let (pi, pj, fi) = if on_i {
            (p_owner, p_other, f)
        } else {
            (p_other, p_owner, -f)
        };
        self.out.result.add(true, fi, pi - self.bi.center);
        self.out.result.add(false, -fi, pj - self.bj.center);
    }

    /// The j_a excess `f` on the vertex owner at `p`, for w_ja.
    fn tally_ja(&mut self, on_i: bool, f: Vector2<f64>, p: Vector2<f64>) {
        let fi = if on_i { f } else { -f };
        let w = &mut self.out.work;
        w.ja_force_i += fi;
        w.ja_torque_i += law::cross(p - self.bi.center, fi);
        w.ja_torque_j -= law::cross(p - self.bj.center, fi);
    }

    /// A dissipative force `f` on the owner at `p`, applied and tallied for w_diss.
    fn dissipate(&mut self, on_i: bool, f: Vector2<f64>, p: Vector2<f64>) {
        self.apply(on_i, f, p, p);
        let fi = if on_i { f } else { -f };
        let w = &mut self.out.work;
        w.diss_force_i += fi;
        w.diss_torque_i += law::cross(p - self.bi.center, fi);
        w.diss_torque_j -= law::cross(p - self.bj.center, fi);
    }
}

/// Evaluates one pair (i = the lower body index) with the rewritten LAMMPS law, with the
/// given `corrections` (none: `lammps-develop`; [`Corrections::FRAIGE`]: `fraige`).
/// `spring` enables friction history; `records` receives every interaction when given.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_pair(
    bi: &PairBody,
    bj: &PairBody,
    style: &PairStyle,
    coeff: &PairCoeff,
    corrections: Corrections,
    scratch: &mut DevelopScratch,
    spring: Option<SpringInput>,
    mut records: Option<&mut Vec<ContactRecord>>,
) -> PairOutput {
    let mut s = Sums {
        bi,
        bj,
        out: PairOutput::default(),
        fn_sum: 0.0,
        pc_sum: Vector2::zeros(),
        vt_sum: Vector2::zeros(),
        n_sum: Vector2::zeros(),
    };
    let r = (bi.center - bj.center).norm();
    if r > bi.bounding() + bj.bounding() + style.cutoff {
        return s.out;
    }
    let history = spring.is_some();
    let first_record = records.as_deref().map_or(0, |r| r.len());
    if bi.is_disk() && bj.is_disk() {
        disk_disk(&mut s, style, coeff, history, records.as_deref_mut());
    } else if !bi.separated_from(bj, r, bi.rr + bj.rr + style.cutoff) {
        let cs = &mut scratch.contacts;
        cs.clear();
        let en = corrections.edge_normals;
        vertex_against_core(&mut s, true, style, coeff, en, cs, records.as_deref_mut());
        vertex_against_core(&mut s, false, style, coeff, en, cs, records.as_deref_mut());
        if !cs.is_empty() {
            let rmin = bi.rr.min(bj.rr);
            let symmetric = corrections.symmetric_contact_length;
            let (m0, n0, j_a) = choose_contacts(cs, rmin, style.delta_ua, symmetric);
            // Without history one friction force per pair, at the applied contact with the
            // larger overlap (LAMMPS); with history the spring takes every applied contact.
            let mut friction = [true, n0.is_none()];
            if let Some(n0) = n0 {
                friction = if cs[n0].separation < cs[m0].separation {
                    [false, true]
                } else {
                    [true, false]
                };
            }
            if history {
                friction = [true, true];
            }
            let chosen = [Some(m0), n0];
            // The elastic force that caps the Coulomb friction: the friction contact's own
            // (LAMMPS), or the pair's (corrected).
            let pair_fe: f64 = chosen
                .iter()
                .flatten()
                .map(|&k| (cs[k].n * cs[k].fe).norm())
                .sum();
            for (k, c) in chosen.iter().enumerate() {
                if let Some(c) = *c {
                    let c = cs[c];
                    let cap_fe = corrections.pair_coulomb_cap.then_some(pair_fe);
                    contact_force(&mut s, &c, j_a, friction[k], cap_fe, style, history);
                    if let Some(rec) = records.as_deref_mut() {
                        rec.push(contact_record(bi, bj, &c, j_a, true));
                    }
                }
            }
            if let Some(rec) = records.as_deref_mut() {
                for (k, c) in cs.iter().enumerate() {
                    if Some(k) != chosen[0] && Some(k) != chosen[1] {
                        rec.push(contact_record(bi, bj, c, 1.0, false));
                    }
                }
            }
        }
    }
    if let Some(sp) = spring {
        spring_friction(&mut s, style, sp);
        // The pair's spring, on its records, seen from each record's first body.
        if let (Some(rec), Some(xi)) = (records, s.out.spring) {
            for r in &mut rec[first_record..] {
                r.spring = if r.body_a == bi.index { xi } else { -xi };
            }
        }
    }
    s.out
}

/// Two disks: the normal law along the line of centres, unscaled; damping and friction at the
/// contact point once R ≤ EPS·rmin. (Two disks at one centre have no normal: no force, the
/// energy counted; LAMMPS divides by zero there.)
fn disk_disk(
    s: &mut Sums,
    style: &PairStyle,
    coeff: &PairCoeff,
    history: bool,
    records: Option<&mut Vec<ContactRecord>>,
) {
    let (bi, bj) = (s.bi, s.bj);
    let del = bi.center - bj.center;
    let rij = del.norm();
    let separation = rij - (bi.rr + bj.rr);
    let (fe, fc, energy) = law::normal_force(separation, coeff.k_n, coeff.k_na, style.cutoff);
    s.out.result.energy += energy;
    if rij <= 0.0 {
        return;
    }
    let f = del * ((fe + fc) / rij);
    s.out.result.add(true, f, Vector2::zeros());
    s.out.result.add(false, -f, Vector2::zeros());
    let rmin = bi.rr.min(bj.rr);
    let mut f_t = Vector2::zeros();
    let n = del / rij;
    let pc = contact_point(bi.center, bj.center, n, bi.rr, bj.rr);
    if separation <= EPS * rmin {
        f_t = damping_friction(s, true, pc, n, fe, fe, true, style, history);
    }
    if let Some(rec) = records {
        rec.push(ContactRecord {
            kind: ContactKind::DiskDisk,
            body_a: bi.index,
            body_b: bj.index,
            point_a: bi.center,
            point_b: bj.center,
            separation,
            normal_law: fe + fc,
            force_normal: f,
            force_tangential: f_t,
            applied: true,
            spring: Vector2::zeros(),
            normal: n,
            point: pc,
            shift: [0, 0],
        });
    }
}

/// The vertices of one body (i if `owner_is_i`) against the nearest points of the other
/// body's core: cohesive-zone interactions act at once, contacts go to `contacts`.
/// Vertex–vertex interactions are taken in the first call (`owner_is_i`) only, and only when
/// each vertex is the other's nearest feature.
#[allow(clippy::too_many_arguments)]
fn vertex_against_core(
    s: &mut Sums,
    owner_is_i: bool,
    style: &PairStyle,
    coeff: &PairCoeff,
    edge_normals: bool,
    contacts: &mut Vec<Contact>,
    mut records: Option<&mut Vec<ContactRecord>>,
) {
    let (a, b) = if owner_is_i {
        (s.bi, s.bj)
    } else {
        (s.bj, s.bi)
    };
    let rmin = a.rr.min(b.rr);
    let cd = a.rr + b.rr;
    let reach = b.er + b.rr + a.rr + style.cutoff;
    let toward_a = a.center - b.center;
    // The cohesive-zone energies of one call are summed, then added (LAMMPS's order).
    let mut zone_energy = 0.0;
    for (ia, &x_v) in a.verts.iter().enumerate() {
        if (x_v - b.center).norm() > reach {
            continue;
        }
        let near: Nearest = nearest_point(b, x_v, cd + style.cutoff, toward_a, edge_normals);
        let separation = near.dist - cd;
        if separation > style.cutoff {
            continue;
        }
        let vertex_vertex = near.vertex.is_some();
        if let Some(ib) = near.vertex {
            if !owner_is_i {
                continue;
            }
            if a.verts.len() > 1 {
                let back = nearest_point(a, b.verts[ib], f64::INFINITY, -toward_a, edge_normals);
                if back.vertex != Some(ia) {
                    continue;
                }
            }
        }
        let (fe, fc, energy) = law::normal_force(separation, coeff.k_n, coeff.k_na, style.cutoff);
        let n = near.normal;
        if separation < EPS * rmin {
            contacts.push(Contact {
                owner_is_i,
                x_v,
                x_e: near.point,
                n,
                fe,
                fc,
                separation,
                energy,
                vertex_vertex,
            });
        } else {
            // Cohesion without contact: at the vertex and at the core point, unscaled.
            zone_energy += energy;
            let f = n * fc;
            s.apply(owner_is_i, f, x_v, near.point);
            if let Some(rec) = records.as_deref_mut() {
                let (body_a, body_b) = (a.index, b.index);
                rec.push(ContactRecord {
                    kind: if vertex_vertex {
                        ContactKind::VertexVertex
                    } else {
                        ContactKind::VertexEdge
                    },
                    body_a,
                    body_b,
                    point_a: x_v,
                    point_b: near.point,
                    separation,
                    normal_law: fc,
                    force_normal: f,
                    force_tangential: Vector2::zeros(),
                    applied: true,
                    spring: Vector2::zeros(),
                    normal: n,
                    point: contact_point(x_v, near.point, n, a.rr, b.rr),
                    shift: [0, 0],
                });
            }
        }
    }
    s.out.result.energy += zone_energy;
}

/// The applied contacts: the pair farthest apart along the first one's tangent,
/// δ_a = |t̂_m·(x_v,n − x_v,m)| > EPS·rmin (strictly), with j_a = max(δ_a/(2·delta_ua), 1);
/// else the deepest contact alone. With `symmetric`, δ_a is the larger of the distances along
/// either contact's tangent. Returns (m0, n0, j_a).
fn choose_contacts(
    cs: &[Contact],
    rmin: f64,
    delta_ua: f64,
    symmetric: bool,
) -> (usize, Option<usize>, f64) {
    let mut m0 = 0;
    for (m, c) in cs.iter().enumerate().skip(1) {
        if c.separation < cs[m0].separation {
            m0 = m;
        }
    }
    let mut n0 = None;
    let mut delta_max = EPS * rmin;
    for m in 0..cs.len() {
        for n in m + 1..cs.len() {
            let (c1, c2) = (&cs[m], &cs[n]);
            let d = c2.x_v - c1.x_v;
            let mut delta_a = (-c1.n.y * d.x + c1.n.x * d.y).abs();
            if symmetric {
                delta_a = delta_a.max((-c2.n.y * d.x + c2.n.x * d.y).abs());
            }
            if delta_a > delta_max {
                delta_max = delta_a;
                m0 = m;
                n0 = Some(n);
            }
        }
    }
    let j_a = if n0.is_some() {
        (delta_max / (EFF_CONTACTS * delta_ua)).max(1.0)
    } else {
        1.0
    };
    (m0, n0, j_a)
}

/// The contact point midway between the rounded surfaces on the line through `p_owner`
/// (vertex owner, radius `r_owner`) and `p_other`, with `n` from the other toward the owner.
#[inline]
fn contact_point(
    p_owner: Vector2<f64>,
    p_other: Vector2<f64>,
    n: Vector2<f64>,
    r_owner: f64,
    r_other: f64,
) -> Vector2<f64> {
    crate::kernel::contact::surface_midpoint(p_owner, p_other, n, r_owner, r_other)
}

/// An applied contact: f_e + j_a·f_c along the normal at the contact point (Eq. 1, 5), the
/// j_a excess tallied, then damping and friction there (the Coulomb limit μ·`cap_fe`, by
/// default the contact's own f_e).
fn contact_force(
    s: &mut Sums,
    c: &Contact,
    j_a: f64,
    friction: bool,
    cap_fe: Option<f64>,
    style: &PairStyle,
    history: bool,
) {
    let (owner, other) = if c.owner_is_i {
        (s.bi, s.bj)
    } else {
        (s.bj, s.bi)
    };
    let pc = contact_point(c.x_v, c.x_e, c.n, owner.rr, other.rr);
    s.out.result.energy += c.energy;
    let f = c.n * c.fe + c.n * c.fc * j_a;
    s.apply(c.owner_is_i, f, pc, pc);
    s.tally_ja(c.owner_is_i, c.n * c.fc * (j_a - 1.0), pc);
    let fne = (c.n * c.fe).norm();
    let cap = cap_fe.unwrap_or(fne);
    damping_friction(s, c.owner_is_i, pc, c.n, fne, cap, friction, style, history);
}

/// Damping −c_n·v_n − c_t·v_t at the contact point `pc` (normal `n` toward the owner), plus
/// Coulomb friction −min(μ·f_cap, c_t·|v_t|)·v̂_t (Eq. 4) if `friction` and the contact's
/// f_e = `fne` > 0; with history the contact's f_e-weighted point, velocity and normal go to
/// the pair's spring instead. Returns the tangential force on the owner.
#[allow(clippy::too_many_arguments)]
fn damping_friction(
    s: &mut Sums,
    owner_is_i: bool,
    pc: Vector2<f64>,
    n: Vector2<f64>,
    fne: f64,
    f_cap: f64,
    friction: bool,
    style: &PairStyle,
    history: bool,
) -> Vector2<f64> {
    let (owner, other) = if owner_is_i {
        (s.bi, s.bj)
    } else {
        (s.bj, s.bi)
    };
    let v_rel = law::point_velocity(owner.velocity, owner.omega, pc - owner.center)
        - law::point_velocity(other.velocity, other.omega, pc - other.center);
    let v_n = n * v_rel.dot(&n);
    let v_t = v_rel - v_n;
    let (f_n, mut f_t) = law::viscous_damping(v_n, v_t, style.c_n, style.c_t);
    if friction && history {
        if fne > 0.0 {
            let sign = if owner_is_i { 1.0 } else { -1.0 };
            s.fn_sum += fne;
            s.pc_sum += pc * fne;
            s.vt_sum += v_t * (sign * fne);
            s.n_sum += n * (sign * fne);
        }
    } else if friction && fne > 0.0 {
        let speed = v_t.norm();
        if speed > 0.0 {
            f_t -= v_t * ((style.mu * f_cap).min(style.c_t * speed) / speed);
        }
    }
    s.dissipate(owner_is_i, f_n + f_t, pc);
    f_t
}

/// Friction history: one tangential spring ξ per pair, at the f_e-weighted contact point with
/// the f_e-weighted tangential velocity and normal of the touching applied contacts. ξ is
/// rotated into the tangent plane keeping its length, stretched by v_t·dt, and the force
/// −k_t·ξ capped at μ·Σf_e (ξ shrinks with it: sliding). No touching contact: no force and
/// the spring is dropped (LAMMPS resets it).
fn spring_friction(s: &mut Sums, style: &PairStyle, sp: SpringInput) {
    if s.fn_sum <= 0.0 {
        s.out.spring = None;
        return;
    }
    let pc = s.pc_sum / s.fn_sum;
    let mut vt = s.vt_sum / s.fn_sum;
    let mut n = s.n_sum;
    let nmag = n.norm();
    if nmag > 0.0 {
        n *= 1.0 / nmag;
        vt -= n * vt.dot(&n);
    }
    let mut xi = sp.xi;
    let mag = xi.norm();
    xi -= n * xi.dot(&n);
    let magt = xi.norm();
    if magt > 0.0 {
        xi *= mag / magt;
    }
    xi += vt * sp.dt;
    let mut ft = xi * -sp.k_t;
    let ftmag = ft.norm();
    let ftmax = style.mu * s.fn_sum.max(0.0);
    if ftmag > ftmax {
        let scale = ftmax / ftmag;
        ft *= scale;
        xi *= scale;
    }
    s.dissipate(true, ft, pc);
    s.out.spring = Some(xi);
}

/// The record of a contact (applied or not) for inspection and drawing.
fn contact_record(
    bi: &PairBody,
    bj: &PairBody,
    c: &Contact,
    j_a: f64,
    applied: bool,
) -> ContactRecord {
    let (owner, other) = if c.owner_is_i { (bi, bj) } else { (bj, bi) };
    let f_law = c.fe + j_a * c.fc;
    ContactRecord {
        kind: if c.vertex_vertex {
            ContactKind::VertexVertex
        } else {
            ContactKind::VertexEdge
        },
        body_a: owner.index,
        body_b: other.index,
        point_a: c.x_v,
        point_b: c.x_e,
        separation: c.separation,
        normal_law: f_law,
        // The applied force's own expression (`contact_force`): n·f_e + (n·f_c)·j_a, so the
        // record is that force bit for bit.
        force_normal: if applied {
            c.n * c.fe + c.n * c.fc * j_a
        } else {
            Vector2::zeros()
        },
        force_tangential: Vector2::zeros(),
        applied,
        spring: Vector2::zeros(),
        normal: c.n,
        point: contact_point(c.x_v, c.x_e, c.n, owner.rr, other.rr),
        shift: [0, 0],
    }
}
