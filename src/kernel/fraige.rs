//! The corrected Fraige law (`Model::Fraige`): the rewritten LAMMPS semantics, momentum- and
//! angular-momentum-conserving, with Coulomb friction and optional friction history.
//!
//! Per pair:
//! 1. **Geometry.** Every vertex is measured against the nearest point of the other body's
//!    core polygon, with outward normals (a vertex inside the core gets a negative distance,
//!    so any overlap gives a finite force along a well-defined normal). A vertex–vertex
//!    pair counts once, and only if each vertex is the other's nearest feature.
//! 2. **Normal law** (one place: [`normal_law`]): f = −k_n·R·\[R<0\] − j_a·k_na·(r_c − R) for
//!    R ≤ r_c, energy ½k_n·R²·\[R<0\] − ½k_na·(r_c − R)², continuous and zero at r_c. j_a scales
//!    the cohesive part only; its extra work is tallied in `w_ja`.
//! 3. **Contact choice.** Of all interactions in range, the two farthest apart get force
//!    (they span the contact face; j_a = max(δ_a/(2·delta_ua), 1) with δ_a their distance
//!    along the first one's tangent), else the one with the largest overlap.
//! 4. **Application point.** Every force acts at the midpoint between the two rounded
//!    surfaces, with the body point velocities there; each force on A is exactly −the force on
//!    B at the same point, so linear and angular momentum are conserved.
//! 5. **Friction.** One tangential force per pair, at the deepest applied contact:
//!    −min(mu·Σ|f_e|, c_t·|v_t|)·v̂_t; or, with history, a tangential spring per contact
//!    (k_t) capped at mu·Σ|f_e| per pair, kept across steps by contact identity.

use nalgebra::Vector2;

use super::law::{self, EPS};
use super::pair::{PairBody, PairResult};
use super::params::{PairCoeff, PairStyle};

/// Normal law of the corrected model: returns `(f_e, f_c, e)`, the elastic (repulsive,
/// ≥ 0) and cohesive (attractive, ≤ 0) scalar forces at j_a = 1, and the energy.
#[inline]
pub fn normal_law(r: f64, k_n: f64, k_na: f64, cutoff: f64) -> (f64, f64, f64) {
    if r > cutoff {
        return (0.0, 0.0, 0.0);
    }
    let gap = cutoff - r;
    let f_c = -k_na * gap;
    let mut e = -0.5 * k_na * gap * gap;
    let mut f_e = 0.0;
    if r < 0.0 {
        f_e = -k_n * r;
        e += 0.5 * k_n * r * r;
    }
    (f_e, f_c, e)
}

/// Nearest feature of a core polygon to a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Feature {
    Vertex(usize),
    Edge(usize),
}

/// The nearest point of a body's core to a point p, with the unit normal from the core
/// toward p and the signed distance (negative inside the core polygon).
#[derive(Debug, Clone, Copy)]
struct Nearest {
    feature: Feature,
    point: Vector2<f64>,
    normal: Vector2<f64>,
    dist: f64,
}

/// A unit vector, or `fallback` (itself normalised, else +x) for a zero vector.
fn unit_or(v: Vector2<f64>, fallback: Vector2<f64>) -> Vector2<f64> {
    let n = v.norm();
    if n > 0.0 {
        v / n
    } else {
        let m = fallback.norm();
        if m > 0.0 {
            fallback / m
        } else {
            Vector2::new(1.0, 0.0)
        }
    }
}

fn perp(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

/// Nearest point on the core of `b` to `p`; `toward` is the fallback normal direction when
/// p lies exactly on a disk centre or a rod's segment.
fn nearest_on_core(p: Vector2<f64>, b: &PairBody, toward: Vector2<f64>) -> Nearest {
    let v = b.verts;
    match v.len() {
        1 => {
            let d = p - v[0];
            Nearest {
                feature: Feature::Vertex(0),
                point: v[0],
                normal: unit_or(d, toward),
                dist: d.norm(),
            }
        }
        2 => {
            let (q, t) = closest_on_segment(p, v[0], v[1]);
            let d = p - q;
            let side = perp(v[1] - v[0]);
            let fallback = if side.dot(&toward) >= 0.0 {
                side
            } else {
                -side
            };
            Nearest {
                feature: end_feature(t, 0, 1, 0),
                point: q,
                normal: unit_or(d, fallback),
                dist: d.norm(),
            }
        }
        n => {
            // Winding from the signed area, so outward normals work for either order.
            let mut area2 = 0.0;
            for k in 0..n {
                let (a, c) = (v[k], v[(k + 1) % n]);
                area2 += a.x * c.y - c.x * a.y;
            }
            let outward = if area2 >= 0.0 { -1.0 } else { 1.0 };
            let mut inside = true;
            let mut best_in = (f64::NEG_INFINITY, 0usize, Vector2::zeros());
            let mut best_out = (f64::INFINITY, 0usize, Vector2::zeros(), 0.0);
            for e in 0..n {
                let (p1, p2) = (v[e], v[(e + 1) % n]);
                let w = p2 - p1;
                let len = w.norm();
                if len <= 0.0 {
                    continue;
                }
                let n_e = perp(w) * (outward / len);
                let s = n_e.dot(&(p - p1));
                if s > 0.0 {
                    inside = false;
                }
                if s > best_in.0 {
                    best_in = (s, e, n_e);
                }
                let (q, t) = closest_on_segment(p, p1, p2);
                let d2 = (p - q).norm_squared();
                if d2 < best_out.0 {
                    best_out = (d2, e, q, t);
                }
            }
            if inside {
                let (s, e, n_e) = best_in;
                Nearest {
                    feature: Feature::Edge(e),
                    point: p - n_e * s,
                    normal: n_e,
                    dist: s,
                }
            } else {
                let (d2, e, q, t) = best_out;
                Nearest {
                    feature: end_feature(t, e, (e + 1) % n, e),
                    point: q,
                    normal: unit_or(p - q, toward),
                    dist: d2.sqrt(),
                }
            }
        }
    }
}

fn end_feature(t: f64, v0: usize, v1: usize, edge: usize) -> Feature {
    if t <= 0.0 {
        Feature::Vertex(v0)
    } else if t >= 1.0 {
        Feature::Vertex(v1)
    } else {
        Feature::Edge(edge)
    }
}

fn closest_on_segment(p: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>) -> (Vector2<f64>, f64) {
    let w = b - a;
    let l2 = w.norm_squared();
    if l2 <= 0.0 {
        return (a, 0.0);
    }
    let t = ((p - a).dot(&w) / l2).clamp(0.0, 1.0);
    (a + w * t, t)
}

/// One interaction in range, before the contact choice.
#[derive(Debug, Clone, Copy)]
pub struct Candidate {
    /// True if the vertex owner is body i.
    pub vertex_on_i: bool,
    /// Vertex index on its owner.
    pub vertex: u32,
    /// True for a vertex–vertex interaction.
    pub vertex_vertex: bool,
    /// Unit normal from the other body toward the vertex owner.
    pub normal: Vector2<f64>,
    /// Force application point: midpoint between the rounded surfaces.
    pub point: Vector2<f64>,
    /// Surface separation R.
    pub separation: f64,
    /// Vertex position (on the owner's centerline).
    pub x_v: Vector2<f64>,
    /// Nearest core point of the other body.
    pub x_q: Vector2<f64>,
}

impl Candidate {
    /// Stable identity within the pair: side and vertex index.
    pub fn key(&self) -> u32 {
        ((!self.vertex_on_i) as u32) << 31 | self.vertex
    }
}

/// A tangential spring kept across steps (friction history).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring {
    /// Pair (i, j) and contact key.
    pub id: (u32, u32, u32),
    /// Tangential displacement ξ.
    pub xi: Vector2<f64>,
}

/// Friction-history state of the whole force field: the springs of the last evaluation,
/// sorted by id (pair, then contact key), so lookups are binary searches and the next
/// evaluation's springs come out sorted when written in pair order.
#[derive(Debug, Clone, Default)]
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

    /// Springs of the last evaluation, sorted by id.
    pub fn springs(&self) -> &[Spring] {
        &self.springs
    }

    /// The spring of contact `id` from the last evaluation.
    pub fn lookup(&self, id: (u32, u32, u32)) -> Option<Vector2<f64>> {
        self.springs
            .binary_search_by(|s| s.id.cmp(&id))
            .ok()
            .map(|k| self.springs[k].xi)
    }

    /// Replaces the store by springs written in pair order; `sorted` says whether that order
    /// is already the id order (pairs by body index), else they are sorted here.
    pub(crate) fn replace_from<'a>(
        &mut self,
        parts: impl Iterator<Item = &'a [Spring]>,
        sorted: bool,
    ) {
        self.springs.clear();
        for p in parts {
            self.springs.extend_from_slice(p);
        }
        if !sorted {
            self.springs.sort_unstable_by_key(|s| s.id);
        }
        debug_assert!(self.springs.windows(2).all(|w| w[0].id < w[1].id));
    }
}

/// Friction history settings for one pair: tangential stiffness and the time step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HistoryParams {
    /// Tangential spring stiffness k_t.
    pub k_t: f64,
    /// Time step by which the spring is advanced (0 at setup: springs do not grow).
    pub dt: f64,
}

/// Reusable scratch of the pair routine.
#[derive(Debug, Clone, Default)]
pub struct FraigeScratch {
    candidates: Vec<Candidate>,
}

impl FraigeScratch {
    /// Heap bytes held.
    pub(crate) fn memory_bytes(&self) -> usize {
        super::par::heap_bytes(&self.candidates)
    }
}

/// Non-conservative parts of a pair's forces, per body, for the work tallies.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairWork {
    /// (j_a − 1)·cohesive force on i, and its torque; j gets the opposite force.
    pub ja_force_i: Vector2<f64>,
    /// Torque of the j_a excess on i.
    pub ja_torque_i: f64,
    /// Torque of the j_a excess on j.
    pub ja_torque_j: f64,
    /// Damping + friction force on i (j gets the opposite).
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

/// An applied contact, as reported to the caller.
#[derive(Debug, Clone, Copy)]
pub struct AppliedContact {
    /// The interaction.
    pub candidate: Candidate,
    /// Normal-law scalar force (f_e + j_a·f_c), positive repulsive.
    pub normal_law: f64,
    /// Normal force on the vertex owner (law + normal damping).
    pub force_normal: Vector2<f64>,
    /// Tangential force on the vertex owner.
    pub force_tangential: Vector2<f64>,
}

/// Evaluates one pair (i < j) with the corrected law. `applied` receives the contacts that
/// got force, when given; `history` enables friction history.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_pair(
    bi: &PairBody,
    bj: &PairBody,
    style: &PairStyle,
    coeff: &PairCoeff,
    scratch: &mut FraigeScratch,
    history: Option<(&HistoryStore, &mut Vec<Spring>, HistoryParams)>,
    work: &mut PairWork,
    mut applied: Option<&mut Vec<AppliedContact>>,
) -> PairResult {
    let mut out = PairResult::default();
    *work = PairWork::default();
    let r = (bi.center - bj.center).norm();
    if r > bi.bounding() + bj.bounding() + style.cutoff {
        return out;
    }
    // Far apart along the centre line: no vertex is within reach of the other body's core.
    if bi.separated_from(bj, r, bi.rr + bj.rr + style.cutoff) {
        return out;
    }
    let cs = &mut scratch.candidates;
    cs.clear();
    collect(bi, bj, true, style, cs);
    collect(bj, bi, false, style, cs);
    if cs.is_empty() {
        return out;
    }
    // Contact choice: the two farthest apart, else the deepest.
    let rmin = bi.rr.min(bj.rr);
    let deepest = (0..cs.len())
        .min_by(|&a, &b| cs[a].separation.total_cmp(&cs[b].separation))
        .unwrap_or(0);
    let mut chosen = [deepest, usize::MAX];
    let mut j_a = 1.0;
    if cs.len() >= 2 {
        let mut best = (0.0, 0, 0);
        for m in 0..cs.len() {
            for n in m + 1..cs.len() {
                let d2 = (cs[m].point - cs[n].point).norm_squared();
                if d2 > best.0 {
                    best = (d2, m, n);
                }
            }
        }
        if best.0.sqrt() > EPS * rmin {
            let (m, n) = (best.1, best.2);
            let tangent = perp(cs[m].normal);
            let delta_a = tangent.dot(&(cs[n].point - cs[m].point)).abs();
            j_a = law::contact_length_factor(delta_a, style.delta_ua);
            chosen = [m, n];
        }
    }
    let count = if chosen[1] == usize::MAX { 1 } else { 2 };
    let friction_at = if count == 2 && cs[chosen[1]].separation < cs[chosen[0]].separation {
        chosen[1]
    } else {
        chosen[0]
    };
    // Normal forces of the chosen contacts.
    let mut sum_fe = 0.0;
    let mut normal = [(Vector2::zeros(), 0.0, Vector2::zeros()); 2];
    for (slot, &k) in chosen[..count].iter().enumerate() {
        let c = cs[k];
        let (f_e, f_c, e) = normal_law(c.separation, coeff.k_n, coeff.k_na, style.cutoff);
        out.energy += e;
        sum_fe += f_e.abs();
        let v_rel = relative_velocity(bi, bj, &c);
        let v_n = c.normal * v_rel.dot(&c.normal);
        let f_law = f_e + j_a * f_c;
        let f_damp = -style.c_n * v_n;
        normal[slot] = (
            c.normal * f_law + f_damp,
            f_law,
            c.normal * ((j_a - 1.0) * f_c),
        );
    }
    // Tangential forces: Coulomb-capped viscous friction, or capped springs with history.
    let cap = style.mu * sum_fe;
    let mut tangential = [Vector2::zeros(); 2];
    match history {
        None => {
            let c = cs[friction_at];
            let v_rel = relative_velocity(bi, bj, &c);
            let v_t = v_rel - c.normal * v_rel.dot(&c.normal);
            let speed = v_t.norm();
            if speed > 0.0 {
                let mag = cap.min(style.c_t * speed);
                let slot = if chosen[0] == friction_at { 0 } else { 1 };
                tangential[slot] = v_t * (-mag / speed);
            }
        }
        Some((store, written, hp)) => {
            // Springs written in increasing key order, so the store stays sorted.
            let mut order = [0usize, 1usize];
            if count == 2 && cs[chosen[1]].key() < cs[chosen[0]].key() {
                order = [1, 0];
            }
            let mut xis = [Vector2::zeros(); 2];
            let mut vts = [Vector2::zeros(); 2];
            let mut total = Vector2::zeros();
            for &slot in &order[..count] {
                let c = cs[chosen[slot]];
                let id = (bi.index as u32, bj.index as u32, c.key());
                let v_rel = relative_velocity(bi, bj, &c);
                let v_t = v_rel - c.normal * v_rel.dot(&c.normal);
                let mut xi = store.lookup(id).unwrap_or_else(Vector2::zeros);
                // Keep the spring in the current tangent plane, then stretch it.
                xi -= c.normal * xi.dot(&c.normal);
                xi += v_t * hp.dt;
                let f = -hp.k_t * xi - style.c_t * v_t;
                xis[slot] = xi;
                vts[slot] = v_t;
                tangential[slot] = f;
                total += f;
            }
            let mag = total.norm();
            if mag > cap {
                let s = if mag > 0.0 { cap / mag } else { 0.0 };
                for slot in 0..count {
                    tangential[slot] *= s;
                    // Slip: the spring holds what the capped force allows.
                    xis[slot] = -(tangential[slot] + style.c_t * vts[slot]) / hp.k_t;
                }
            }
            for &slot in &order[..count] {
                let c = cs[chosen[slot]];
                written.push(Spring {
                    id: (bi.index as u32, bj.index as u32, c.key()),
                    xi: xis[slot],
                });
            }
        }
    }
    // Apply: F on the vertex owner at the contact point, −F on the other body there.
    for slot in 0..count {
        let c = cs[chosen[slot]];
        let (f_n, f_law, f_ja) = normal[slot];
        let f_t = tangential[slot];
        let on_owner = f_n + f_t;
        let sign = if c.vertex_on_i { 1.0 } else { -1.0 };
        let on_i = on_owner * sign;
        out.add(true, on_i, c.point - bi.center);
        out.add(false, -on_i, c.point - bj.center);
        let ja_i = f_ja * sign;
        let diss_i = (f_n - c.normal * f_law + f_t) * sign;
        work.ja_force_i += ja_i;
        work.ja_torque_i += law::cross(c.point - bi.center, ja_i);
        work.ja_torque_j -= law::cross(c.point - bj.center, ja_i);
        work.diss_force_i += diss_i;
        work.diss_torque_i += law::cross(c.point - bi.center, diss_i);
        work.diss_torque_j -= law::cross(c.point - bj.center, diss_i);
        if let Some(list) = applied.as_deref_mut() {
            list.push(AppliedContact {
                candidate: c,
                normal_law: f_law,
                force_normal: f_n,
                force_tangential: f_t,
            });
        }
    }
    out
}

/// Velocity of the vertex owner's point minus the other body's point, at the contact point.
fn relative_velocity(bi: &PairBody, bj: &PairBody, c: &Candidate) -> Vector2<f64> {
    let (a, b) = if c.vertex_on_i { (bi, bj) } else { (bj, bi) };
    law::point_velocity(a.velocity, a.omega, c.point - a.center)
        - law::point_velocity(b.velocity, b.omega, c.point - b.center)
}

/// All interactions of `a`'s vertices with `b`'s core within the cutoff. Vertex–vertex pairs
/// are taken only in the first call (`a_is_i`) and only when mutually nearest.
fn collect(a: &PairBody, b: &PairBody, a_is_i: bool, style: &PairStyle, out: &mut Vec<Candidate>) {
    let cd = a.rr + b.rr;
    let reach = b.bounding() + a.rr + style.cutoff;
    let toward_a = a.center - b.center;
    for (ia, &p) in a.verts.iter().enumerate() {
        if (p - b.center).norm() > reach {
            continue;
        }
        let near = nearest_on_core(p, b, toward_a);
        let sep = near.dist - cd;
        if sep > style.cutoff {
            continue;
        }
        let vertex_vertex = match near.feature {
            Feature::Vertex(ib) => {
                if !a_is_i {
                    continue;
                }
                let back = nearest_on_core(b.verts[ib], a, -toward_a);
                if back.feature != Feature::Vertex(ia) {
                    continue;
                }
                true
            }
            Feature::Edge(_) => false,
        };
        let n = near.normal;
        let surface_a = p - n * a.rr;
        let surface_b = near.point + n * b.rr;
        out.push(Candidate {
            vertex_on_i: a_is_i,
            vertex: ia as u32,
            vertex_vertex,
            normal: n,
            point: (surface_a + surface_b) * 0.5,
            separation: sep,
            x_v: p,
            x_q: near.point,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_law_is_continuous_with_consistent_energy() {
        let (k_n, k_na, rc) = (100.0, 2.0, 0.1);
        assert_eq!(normal_law(rc, k_n, k_na, rc).2, 0.0);
        let (fe, fc, e) = normal_law(0.0, k_n, k_na, rc);
        assert_eq!(fe, 0.0);
        assert!((fc + k_na * rc).abs() < 1e-15);
        assert!((e + 0.5 * k_na * rc * rc).abs() < 1e-15);
        for &r in &[-0.3, -0.01, 0.03, 0.09] {
            let h = 1e-6;
            let de = (normal_law(r + h, k_n, k_na, rc).2 - normal_law(r - h, k_n, k_na, rc).2)
                / (2.0 * h);
            let (fe, fc, _) = normal_law(r, k_n, k_na, rc);
            assert!((fe + fc + de).abs() < 1e-6, "r = {r}");
        }
    }
}
