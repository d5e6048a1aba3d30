#!/usr/bin/env python3
"""Random rapier-dem scenes (model "lammps-2025") and a geometry model of LAMMPS's
vertex-against-edge classification, used to reject knife-edge scenes.

The classifier mirrors the *classification* rules of the design note
(lammps-2025-kernel.md sections 1.3, 2.3-2.7): the skip rule, disk-disk, the
enclosing-circle pre-test, the one-coordinate t rule, EDGE / VERTEXI / VERTEXJ
modes, contact thresholds EPS*rmin, the tag rule, the contact-pair scan with
the delta_a branch.  It computes no forces.  A scene is "knife-edge" when some
quantity lies within a tiny margin of a threshold, so that round-off (LAMMPS
goes through a quaternion round trip, the Rust kernel does not) could flip a
branch; such scenes are redrawn.

Usage as a script (prints scenes as JSON lines):
    gen_scenes.py --seed 1 --count 5 [--many N]
"""

import math
import os
import random
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lammps_oracle as lo  # noqa: E402

EPS = 1e-3            # pair style EPSILON
KNIFE_REL = 1e-9      # relative margin around a threshold
DELTA_A_ABS = 1e-12   # delta_a this close to 0 is knife-edge
CENTERLINE = 1e-6     # a vertex this close to the other centerline is refused
SIG = 12              # significant digits of generated inputs

SHAPE_FAMILIES = ["rod", "triangle", "square", "pentagon", "hexagon", "irregular"]


def rnd(x):
    return float("%.*g" % (SIG, x))


# ============================================================================================
# classifier
# ============================================================================================

class Geo:
    """Space-frame geometry of one body as LAMMPS sees it."""

    __slots__ = ("idx", "tag", "x", "y", "rr", "n", "p", "er", "radius", "edges", "type")

    def __init__(self, body, idx):
        self.idx = idx
        self.tag = idx + 1
        self.x, self.y = float(body["center"][0]), float(body["center"][1])
        self.rr = float(body["rounded_radius"])
        self.type = int(body.get("type", 1))
        self.n = len(body["vertices"])
        if self.n == 1:
            d = [(0.0, 0.0)]
            self.er = self.rr
            self.radius = self.rr
        else:
            d = lo.space_vertices(body)
            self.er = max(math.sqrt(dx * dx + dy * dy) for dx, dy in d)
            self.radius = self.er + self.rr
        self.p = [(self.x + dx, self.y + dy) for dx, dy in d]
        if self.n == 1:
            self.edges = []
        elif self.n == 2:
            self.edges = [(0, 1)]
        else:
            self.edges = [(k, (k + 1) % self.n) for k in range(self.n)]


class PairReport:
    __slots__ = ("i", "j", "branches", "knife", "contacts", "n_inter", "min_rel_R", "evaluated",
                 "energy")

    def __init__(self, i, j):
        self.i, self.j = i, j
        self.branches = set()
        self.knife = []
        self.contacts = []
        self.n_inter = 0
        self.min_rel_R = math.inf   # min over interactions of R / (rr_A + rr_B)
        self.evaluated = False
        self.energy = 0.0           # sum of e(R) over all interactions, as LAMMPS tallies it


def energy(R, params):
    """Pair energy e(R) of the normal law (design note 2.2); used only as a self-check."""
    rc, k_n, k_na = params["cutoff"], params["k_n"], params["k_na"]
    s = k_na * rc
    if R <= 0.0:
        return (0.5 * k_n * R + s) * R
    if R <= rc:
        return (-0.5 * k_na * R + s) * R
    return 0.0


def _near(val, thr, scale=1.0, rel=KNIFE_REL):
    return abs(val - thr) <= rel * max(scale, abs(thr))


def _vae(A, B, params, rep, rel):
    """Vertices of A against edges of B (classification only)."""
    rc = params["cutoff"]
    rmin = min(A.rr, B.rr)
    cd = A.rr + B.rr
    e_thr = EPS * rmin
    for a in range(A.n):
        pax, pay = A.p[a]
        dist = math.hypot(pax - B.x, pay - B.y)
        pre = B.er + B.rr + A.rr + rc
        if _near(dist, pre, rel=rel):
            rep.knife.append("pre-test")
        if dist > pre:
            continue
        seen_vv = set()
        for ei, (e0, e1) in enumerate(B.edges):
            p1x, p1y = B.p[e0]
            p2x, p2y = B.p[e1]
            ux, uy = pax - p1x, pay - p1y
            wx, wy = p2x - p1x, p2y - p1y
            L = math.sqrt(wx * wx + wy * wy)
            m = (ux * wx + uy * wy) / L
            hx, hy = p1x + m * (wx / L), p1y + m * (wy / L)
            d = math.hypot(hx - pax, hy - pay)
            if _near(d, cd + rc, rel=rel):
                rep.knife.append("d vs cd+cutoff")
            if d > cd + rc:
                continue
            if _near(abs(wx), e_thr, rel=rel) or _near(abs(wy), e_thr, rel=rel):
                rep.knife.append("t coordinate choice")
            if abs(wx) > e_thr:
                t = (hx - p1x) / wx
            elif abs(wy) > e_thr:
                t = (hy - p1y) / wy
            else:
                rep.knife.append("edge too short (t unset)")
                continue
            if abs(t) <= 1e-9 or abs(t - 1.0) <= 1e-9:
                rep.knife.append("t vs 0/1")
            if 0.0 <= t <= 1.0:
                if d < CENTERLINE:
                    rep.knife.append("vertex on centerline")
                R = d - cd
                if _near(R, 0.0, rel=rel) or _near(R, e_thr, rel=rel):
                    rep.knife.append("edge R vs 0/EPS*rmin")
                rep.n_inter += 1
                rep.energy += energy(R, params)
                rep.min_rel_R = min(rep.min_rel_R, R / cd if cd > 0 else R)
                if R < e_thr:
                    rep.contacts.append((A.idx, a, B.idx, ei, (pax, pay), (hx, hy), R))
                    rep.branches.add("edge-contact")
                    rep.branches.add("overlap" if R < 0 else "tiny-contact")
                else:
                    rep.branches.add("edge-direct")
                    rep.branches.add("cohesive")
                    if R < 1e-3:
                        rep.branches.add("edge-direct-below-1e-3")
            else:
                b = e0 if t < 0.0 else e1
                pbx, pby = B.p[b]
                r = math.hypot(pax - pbx, pay - pby)
                if _near(r, cd + rc, rel=rel):
                    rep.knife.append("vertex distance vs cd+cutoff")
                if r > cd + rc:
                    continue
                if r < CENTERLINE:
                    rep.knife.append("vertex on vertex")
                R = r - cd
                if _near(R, 0.0, rel=rel):
                    rep.knife.append("vertex-vertex R vs 0")
                rep.n_inter += 1
                rep.energy += energy(R, params)
                rep.min_rel_R = min(rep.min_rel_R, R / cd if cd > 0 else R)
                rep.branches.add("overlap" if R < 0 else "cohesive")
                if A.tag < B.tag or A.n == 1:
                    rep.branches.add("vertex-vertex-applied")
                else:
                    rep.branches.add("vertex-vertex-dropped")
                if b in seen_vv:
                    rep.branches.add("vertex-vertex-double")
                seen_vv.add(b)


def _inside_core(p, G):
    """Is point p strictly inside the core polygon of G (n >= 3)?"""
    if G.n < 3:
        return False
    sgn = 0
    for (e0, e1) in G.edges:
        (x0, y0), (x1, y1) = G.p[e0], G.p[e1]
        c = (x1 - x0) * (p[1] - y0) - (y1 - y0) * (p[0] - x0)
        if c == 0.0:
            return True
        s = 1 if c > 0 else -1
        if sgn == 0:
            sgn = s
        elif s != sgn:
            return False
    return True


def classify_pair(gi, gj, params, rel=KNIFE_REL):
    rep = PairReport(gi.idx, gj.idx)
    rc = params["cutoff"]
    r = math.hypot(gi.x - gj.x, gi.y - gj.y)
    thr = gi.radius + gj.radius + rc
    if _near(r, thr, rel=rel):
        rep.knife.append("centre distance vs radius_i+radius_j+cutoff")
    if r > thr:
        rep.branches.add("skip-rule")
        return rep
    rep.evaluated = True
    rmin = min(gi.rr, gj.rr)
    if gi.n == 1 and gj.n == 1:
        rep.branches.add("disk-disk")
        if r < CENTERLINE:
            rep.knife.append("coincident disks")
        R = r - (gi.rr + gj.rr)
        if _near(R, 0.0, rel=rel) or _near(R, EPS * rmin, rel=rel) or _near(R, rc, rel=rel):
            rep.knife.append("disk-disk R vs threshold")
        if R <= EPS * rmin:
            rep.branches.add("disk-disk-damped")
            if params["c_n"] > 0 or params["c_t"] > 0:
                rep.branches.add("damping")
        if R > rc:
            rep.branches.add("beyond-cutoff")
        else:
            rep.n_inter = 1
            rep.energy = energy(R, params)
            rep.min_rel_R = R / (gi.rr + gj.rr)
            rep.branches.add("overlap" if R < 0 else ("tiny-contact" if R <= EPS * rmin
                                                     else "cohesive"))
        return rep
    # not a LAMMPS rule: a vertex (or disk centre) inside the other core is a penetration
    # through the centerline, where the force pulls the bodies into each other
    if any(_inside_core(p, gj) for p in gi.p) or any(_inside_core(p, gi) for p in gj.p):
        rep.knife.append("vertex inside the other core")
    _vae(gi, gj, params, rep, rel)
    _vae(gj, gi, params, rep, rel)
    if rep.n_inter == 0:
        rep.branches.add("beyond-cutoff")
    nc = len(rep.contacts)
    if nc > 4:
        rep.knife.append("%d contacts (LAMMPS crashes above 4)" % nc)
        return rep
    keys = [(c[0], c[1]) for c in rep.contacts]
    if len(set(keys)) != len(keys):
        rep.knife.append("one vertex in two contacts")
    if nc >= 1:
        rep.branches.add("contacts-%d" % nc)
    selected = False
    if nc == 1:
        selected = True
    elif nc >= 2:
        rr_of = {gi.idx: gi.rr, gj.idx: gj.rr}
        done = False
        for mi in range(nc):
            for ni in range(mi + 1, nc):
                c1, c2 = rep.contacts[mi], rep.contacts[ni]
                (x1, y1), (x2, y2), (x3, y3) = c1[4], c1[5], c2[4]
                thr = EPS * rr_of[c1[0]]
                if _near(abs(x2 - x1), thr, rel=rel):
                    rep.knife.append("delta_a branch threshold")
                if abs(x2 - x1) > thr:
                    A_ = (y2 - y1) / (x2 - x1)
                    da = abs(y1 - A_ * x1 - y3 + A_ * x3) / math.sqrt(1.0 + A_ * A_)
                    rep.branches.add("delta_a-slope")
                else:
                    da = abs(x1 - x3)
                    rep.branches.add("delta_a-vertical")
                if da <= DELTA_A_ABS:
                    rep.knife.append("delta_a vs 0")
                if da > 0.0:
                    if (mi, ni) != (0, 1):
                        rep.branches.add("contact-pair-not-first")
                    if da / (2.0 * params["delta_ua"]) > 1.0:
                        rep.branches.add("ja>1")
                    selected = True
                    done = True
                    break
            if done:
                break
        if not selected:
            rep.branches.add("no-positive-delta_a")
    if selected:
        if params["c_n"] > 0 or params["c_t"] > 0:
            rep.branches.add("damping")
        if params["mu"] > 0:
            rep.branches.add("friction")
    return rep


def _params_of(scene):
    p = scene["params"]
    return {k: float(p[k]) for k in ("c_n", "c_t", "mu", "delta_ua", "cutoff", "k_n", "k_na")}


def classify_scene(scene, rel=KNIFE_REL, new_index=None):
    """Classify every pair of the scene (or only pairs with body `new_index`).

    Returns dict(knife=[(i, j, reason)], branches=set, reports=[PairReport evaluated]).
    """
    params = _params_of(scene)
    geos = [Geo(b, k) for k, b in enumerate(scene["bodies"])]
    knife, branches, reports = [], set(), []
    if params["cutoff"] == 0.0:
        branches.add("cutoff-0")
    n = len(geos)
    rc = params["cutoff"]
    pairs = ([(min(k, new_index), max(k, new_index)) for k in range(n) if k != new_index]
             if new_index is not None else [(i, j) for i in range(n) for j in range(i + 1, n)])
    coeff = {}
    for pc in scene.get("pair_coeff", []):
        a, b = sorted(int(t) for t in pc["types"])
        coeff[(a, b)] = (float(pc["k_n"]), float(pc["k_na"]))
    for i, j in pairs:
        gi, gj = geos[i], geos[j]
        kk = coeff.get(tuple(sorted((gi.type, gj.type))))
        pp = params if kk is None else dict(params, k_n=kk[0], k_na=kk[1])
        # cheap prefilter far outside the skip threshold
        r = math.hypot(gi.x - gj.x, gi.y - gj.y)
        if r > 1.01 * (gi.radius + gj.radius + rc) + 1e-6:
            if len(pairs) < 50:
                branches.add("skip-rule")
            continue
        rep = classify_pair(gi, gj, pp, rel=rel)
        knife += [(i, j, k) for k in rep.knife]
        branches |= rep.branches
        if rep.evaluated:
            reports.append(rep)
    return {"knife": knife, "branches": branches, "reports": reports,
            "energy": sum(r.energy for r in reports)}


# ============================================================================================
# shapes
# ============================================================================================

def _signed_area2(v):
    return sum(v[k][0] * v[(k + 1) % len(v)][1] - v[(k + 1) % len(v)][0] * v[k][1]
               for k in range(len(v)))


def _centroid(v):
    a2 = _signed_area2(v)
    cx = cy = 0.0
    n = len(v)
    for k in range(n):
        x0, y0 = v[k]
        x1, y1 = v[(k + 1) % n]
        c = x0 * y1 - x1 * y0
        cx += (x0 + x1) * c
        cy += (y0 + y1) * c
    return cx / (3.0 * a2), cy / (3.0 * a2)


def strictly_convex(v, min_edge=0.05, min_sin=0.02):
    n = len(v)
    if n < 3:
        return True
    sign = 0
    for k in range(n):
        ax, ay = v[k]
        bx, by = v[(k + 1) % n]
        cx, cy = v[(k + 2) % n]
        e1 = (bx - ax, by - ay)
        e2 = (cx - bx, cy - by)
        l1, l2 = math.hypot(*e1), math.hypot(*e2)
        if l1 < min_edge:
            return False
        cr = e1[0] * e2[1] - e1[1] * e2[0]
        s = cr / (l1 * l2)
        if abs(s) < min_sin:
            return False
        if sign == 0:
            sign = 1 if s > 0 else -1
        elif (s > 0) != (sign > 0):
            return False
    # winding number 1 (no self-intersection for a convex turn sequence)
    tot = 0.0
    for k in range(n):
        ax, ay = v[k]
        bx, by = v[(k + 1) % n]
        cx, cy = v[(k + 2) % n]
        a1 = math.atan2(by - ay, bx - ax)
        a2 = math.atan2(cy - by, cx - bx)
        d = (a2 - a1 + math.pi) % (2 * math.pi) - math.pi
        tot += d
    return abs(abs(tot) - 2 * math.pi) < 1e-6


def make_shape(rng, family, size=None):
    """Body-frame vertices (centred on the area centroid), rounded to SIG digits."""
    if family == "disk":
        return [[0.0, 0.0]]
    if size is None:
        size = rng.uniform(0.4, 1.5)
    if family == "rod":
        L = 2.0 * size
        a = rng.uniform(0.0, math.pi) if rng.random() < 0.3 else 0.0
        hx, hy = 0.5 * L * math.cos(a), 0.5 * L * math.sin(a)
        return [[rnd(-hx), rnd(-hy)], [rnd(hx), rnd(hy)]]
    if family == "square":
        h = size / math.sqrt(2.0)
        v = [[-h, -h], [h, -h], [h, h], [-h, h]]
    elif family in ("triangle", "pentagon", "hexagon"):
        n = {"triangle": 3, "pentagon": 5, "hexagon": 6}[family]
        ph = math.pi / 2.0
        v = [[size * math.cos(ph + 2 * math.pi * k / n), size * math.sin(ph + 2 * math.pi * k / n)]
             for k in range(n)]
    elif family == "rectangle":
        w = size * rng.uniform(0.6, 1.0)
        h = size * rng.uniform(0.15, 0.6)
        v = [[-w, -h], [w, -h], [w, h], [-w, h]]
    elif family == "irregular":
        for _ in range(1000):
            n = rng.randint(3, 8)
            if rng.random() < 0.5:
                gap = 2 * math.pi / (2.5 * n)
                while True:
                    ang = sorted(rng.uniform(0, 2 * math.pi) for _ in range(n))
                    gaps = [ang[k + 1] - ang[k] for k in range(n - 1)] + [ang[0] + 2 * math.pi - ang[-1]]
                    if min(gaps) >= gap:
                        break
                v = [[size * math.cos(a), size * math.sin(a)] for a in ang]
            else:
                pts = [(rng.uniform(-1, 1), rng.uniform(-1, 1)) for _ in range(rng.randint(5, 12))]
                hull = _convex_hull(pts)
                v = [[size * x, size * y] for x, y in hull]
            if len(v) < 3:
                continue
            cx, cy = _centroid(v)
            v = [[rnd(x - cx), rnd(y - cy)] for x, y in v]
            if rng.random() < 0.4:
                v = v[::-1]
            if strictly_convex(v) and 3 <= len(v) <= 8:
                return v
        raise RuntimeError("no irregular polygon")
    else:
        raise ValueError(family)
    v = [[rnd(x), rnd(y)] for x, y in v]
    if rng.random() < 0.25:
        v = v[::-1]
    return v


def _convex_hull(pts):
    pts = sorted(set(pts))
    if len(pts) <= 2:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def shape_family_of(verts):
    return {1: "disk", 2: "rod"}.get(len(verts), "polygon")


# body-frame feature helpers ------------------------------------------------------------------

def _rot(v, th):
    c, s = math.cos(th), math.sin(th)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1])


def _unit(v):
    L = math.hypot(v[0], v[1])
    return (v[0] / L, v[1] / L)


def _angle(v):
    return math.atan2(v[1], v[0])


def edge_normals(verts):
    """Outward unit normals of the edges (k, k+1) in body frame (polygons, n >= 3)."""
    n = len(verts)
    s = 1.0 if _signed_area2(verts) > 0 else -1.0
    out = []
    for k in range(n):
        x0, y0 = verts[k]
        x1, y1 = verts[(k + 1) % n]
        wx, wy = x1 - x0, y1 - y0
        out.append(_unit((s * wy, -s * wx)))
    return out


def vertex_dir(verts, k):
    """(outward direction of vertex k, half of its exterior angle) in body frame."""
    n = len(verts)
    if n == 1:
        return (1.0, 0.0), math.pi
    if n == 2:
        o = verts[1 - k]
        return _unit((verts[k][0] - o[0], verts[k][1] - o[1])), math.pi / 2.0
    nr = edge_normals(verts)
    a, b = nr[(k - 1) % n], nr[k]
    bis = _unit((a[0] + b[0], a[1] + b[1]))
    half = 0.5 * math.acos(max(-1.0, min(1.0, a[0] * b[0] + a[1] * b[1])))
    return bis, half


def edges_of(verts):
    n = len(verts)
    if n == 2:
        return [(0, 1)]
    return [(k, (k + 1) % n) for k in range(n)]


def edge_normal(verts, e, side_rng=None):
    n = len(verts)
    if n == 2:
        (x0, y0), (x1, y1) = verts
        nr = _unit((y1 - y0, -(x1 - x0)))
        if side_rng is not None and side_rng.random() < 0.5:
            nr = (-nr[0], -nr[1])
        return nr
    return edge_normals(verts)[e]


# ============================================================================================
# scene pieces
# ============================================================================================

def random_params(rng, regime=None):
    damping = rng.random() < 0.6
    c_n = rnd(rng.uniform(0.05, 2.0)) if damping and rng.random() < 0.85 else 0.0
    c_t = rnd(rng.uniform(0.05, 2.0)) if damping and rng.random() < 0.85 else 0.0
    if damping and c_n == 0.0 and c_t == 0.0:
        c_n = rnd(rng.uniform(0.05, 2.0))
    mu = rnd(rng.uniform(0.01, 0.9)) if rng.random() < 0.6 else 0.0
    u = rng.random()
    delta_ua = 0.5 if u < 0.35 else (1.0 if u < 0.7 else rnd(rng.uniform(0.1, 2.0)))
    if regime == "cutoff-0":
        cutoff = 0.0
    elif regime in ("cohesive", "past-cutoff"):
        cutoff = rnd(rng.uniform(0.02, 0.6))
    else:
        cutoff = 0.0 if rng.random() < 0.15 else rnd(rng.uniform(0.02, 0.6))
    k_n = rnd(10.0 ** rng.uniform(1.0, 3.0))
    k_na = rnd(rng.uniform(0.0, k_n / 10.0)) if rng.random() < 0.9 else 0.0
    return {"c_n": c_n, "c_t": c_t, "mu": mu, "delta_ua": delta_ua, "cutoff": cutoff,
            "k_n": k_n, "k_na": k_na}


def random_pair_coeff(rng):
    if rng.random() >= 0.3:
        return []
    out = []
    for t in rng.sample([[1, 1], [1, 2], [2, 2]], rng.randint(1, 3)):
        k_n = rnd(10.0 ** rng.uniform(1.0, 3.0))
        out.append({"types": t, "k_n": k_n, "k_na": rnd(rng.uniform(0.0, k_n / 10.0))})
    return out


def random_body(rng, verts, center, theta, rr=None, explicit_izz=None):
    b = {"center": [rnd(center[0]), rnd(center[1])], "theta": rnd(theta),
         "vertices": verts,
         "rounded_radius": rnd(rr if rr is not None else rng.uniform(0.05, 0.5)),
         "mass": rnd(rng.uniform(0.5, 3.0))}
    if rng.random() < 0.8:
        b["velocity"] = [rnd(rng.uniform(-1, 1)), rnd(rng.uniform(-1, 1))]
        b["omega"] = rnd(rng.uniform(-2, 2))
    else:
        b["velocity"] = [0.0, 0.0]
        b["omega"] = 0.0
    if explicit_izz if explicit_izz is not None else rng.random() < 0.35:
        b["izz"] = rnd(lo.default_izz(b) * rng.uniform(0.5, 2.0))
    b["type"] = rng.randint(1, 2)
    return b


def scene_of(params, bodies, pair_coeff=(), gravity=(0.0, 0.0), **run):
    s = {"model": "lammps-2025", "params": params, "pair_coeff": list(pair_coeff),
         "gravity": [float(gravity[0]), float(gravity[1])], "bodies": bodies}
    s.update(run)
    return s


# ============================================================================================
# two-body generator
# ============================================================================================

PLACEMENTS = ["disk-disk", "disk-vertex", "disk-edge", "vertex-vertex", "vertex-edge",
              "parallel-edges", "multi-contact", "skip"]
REGIMES = ["overlap", "contact", "cohesive", "past-cutoff", "cutoff-0"]


def _gap(rng, regime, rmin, cd, rc):
    """Target surface separation R for the primary feature."""
    if regime == "overlap":
        return -rng.uniform(0.02, 0.6) * cd
    if regime == "contact":
        return rng.uniform(0.05, 0.95) * EPS * rmin
    if regime == "cohesive":
        if rng.random() < 0.25:
            return rng.uniform(1.2 * EPS * rmin, 1e-3)
        return rng.uniform(2.0 * EPS * rmin, 0.98 * rc)
    if regime == "past-cutoff":
        return rc + 10.0 ** rng.uniform(-7.0, -1.5)
    if regime == "cutoff-0":
        u = rng.random()
        if u < 0.4:
            return -rng.uniform(0.02, 0.6) * cd
        if u < 0.7:
            return rng.uniform(0.05, 0.95) * EPS * rmin
        return 10.0 ** rng.uniform(-6.0, -1.5)
    raise ValueError(regime)


class ShapePicker:
    """Round-robin over shape families so that each gets a similar share."""

    def __init__(self, rng):
        self.rng = rng
        self.count = {f: 0 for f in SHAPE_FAMILIES}

    def pick(self, allowed=SHAPE_FAMILIES):
        lo_ = min(self.count[f] for f in allowed)
        f = self.rng.choice([f for f in allowed if self.count[f] == lo_])
        self.count[f] += 1
        return f


def _place(rng, placement, regime, picker, long_faces=False):
    """Return (params, bodyA, bodyB, fams) or None."""
    params = random_params(rng, regime)
    rc = params["cutoff"]
    if placement == "disk-disk":
        famA, famB = "disk", "disk"
    elif placement in ("disk-vertex", "disk-edge"):
        famA, famB = picker.pick(), "disk"
    else:
        famA = picker.pick()
        famB = famA if rng.random() < 0.25 else picker.pick()
    sizeA = rng.uniform(1.0, 2.0) if long_faces else None
    sizeB = rng.uniform(1.0, 2.0) if long_faces else None
    if long_faces:
        # j_a > 1 needs two contacts more than 2*delta_ua apart
        u = rng.random()
        params["delta_ua"] = 0.5 if u < 0.5 else (1.0 if u < 0.75 else rnd(rng.uniform(0.1, 0.5)))
    vA = make_shape(rng, famA, sizeA)
    vB = make_shape(rng, famB, sizeB)
    rrA = rnd(rng.uniform(0.05, 0.5))
    rrB = rnd(rng.uniform(0.05, 0.5))
    if placement == "multi-contact":
        rrA = rnd(rng.uniform(0.15, 0.5))
        rrB = rnd(rng.uniform(0.15, 0.5))
    cd = rrA + rrB
    rmin = min(rrA, rrB)
    cA = (rng.uniform(-3, 3), rng.uniform(-3, 3))
    thA = rng.uniform(-math.pi, math.pi)
    if placement == "skip":
        thB = rng.uniform(-math.pi, math.pi)
        bA = {"vertices": vA, "rounded_radius": rrA, "theta": thA}
        bB = {"vertices": vB, "rounded_radius": rrB, "theta": thB}
        dist = (lo.body_radius(bA) + lo.body_radius(bB) + rc) * (1.0 + 10.0 ** rng.uniform(-7, -2))
        a = rng.uniform(-math.pi, math.pi)
        cB = (cA[0] + dist * math.cos(a), cA[1] + dist * math.sin(a))
    else:
        R = _gap(rng, regime, rmin, cd, rc)
        pA = [(cA[0] + x, cA[1] + y) for x, y in (_rot(v, thA) for v in vA)]
        if placement == "disk-disk":
            a = rng.uniform(-math.pi, math.pi)
            cB = (cA[0] + (cd + R) * math.cos(a), cA[1] + (cd + R) * math.sin(a))
            thB = rng.uniform(-math.pi, math.pi)
        elif placement in ("vertex-vertex", "disk-vertex"):
            ka = rng.randrange(len(vA))
            da, halfA = vertex_dir(vA, ka)
            n = _rot(da, thA + rng.uniform(-0.5, 0.5) * halfA)
            pb = (pA[ka][0] + n[0] * (cd + R), pA[ka][1] + n[1] * (cd + R))
            kb = rng.randrange(len(vB))
            db, halfB = vertex_dir(vB, kb)
            target = _angle((-n[0], -n[1])) + rng.uniform(-0.5, 0.5) * min(halfB, 1.2)
            thB = target - _angle(db) if len(vB) > 1 else rng.uniform(-math.pi, math.pi)
            vb = _rot(vB[kb], thB)
            cB = (pb[0] - vb[0], pb[1] - vb[1])
        elif placement in ("vertex-edge", "disk-edge"):
            ea = rng.randrange(len(edges_of(vA)))
            e0, e1 = edges_of(vA)[ea]
            nA = _rot(edge_normal(vA, ea, rng), thA)
            t0 = rng.uniform(0.1, 0.9)
            P = (pA[e0][0] + t0 * (pA[e1][0] - pA[e0][0]), pA[e0][1] + t0 * (pA[e1][1] - pA[e0][1]))
            pb = (P[0] + nA[0] * (cd + R), P[1] + nA[1] * (cd + R))
            kb = rng.randrange(len(vB))
            db, halfB = vertex_dir(vB, kb)
            jit = rng.uniform(-0.8, 0.8) * (min(halfB, 1.3) if len(vB) > 2 else 1.2)
            thB = (_angle((-nA[0], -nA[1])) + jit - _angle(db)) if len(vB) > 1 else rng.uniform(-3, 3)
            vb = _rot(vB[kb], thB)
            cB = (pb[0] - vb[0], pb[1] - vb[1])
        elif placement in ("parallel-edges", "multi-contact"):
            ea = rng.randrange(len(edges_of(vA)))
            e0, e1 = edges_of(vA)[ea]
            nbody = edge_normal(vA, ea, rng)
            if rng.random() < 0.5:
                # A's edge exactly horizontal or vertical in space: the normal lines of the
                # contacts are (nearly) vertical or horizontal (delta_a branches)
                thA = rng.choice([0.5, 1.5, 0.5, 1.5, 1.0, 2.0]) * math.pi - _angle(nbody)
                pA = [(cA[0] + x, cA[1] + y) for x, y in (_rot(v, thA) for v in vA)]
            nA = _rot(nbody, thA)
            eb = rng.randrange(len(edges_of(vB)))
            f0, f1 = edges_of(vB)[eb]
            nB = edge_normal(vB, eb, rng)
            if placement == "multi-contact":
                tilt = rng.choice([-1, 1]) * 10.0 ** rng.uniform(-4, -0.5)
            else:
                tilt = rng.choice([-1, 1]) * 10.0 ** rng.uniform(-5, -1.5)
            thB = _angle((-nA[0], -nA[1])) + tilt - _angle(nB)
            LA = math.hypot(pA[e1][0] - pA[e0][0], pA[e1][1] - pA[e0][1])
            tau = ((pA[e1][0] - pA[e0][0]) / LA, (pA[e1][1] - pA[e0][1]) / LA)
            s = rng.uniform(-0.3, 0.3) * LA
            MA = (0.5 * (pA[e0][0] + pA[e1][0]), 0.5 * (pA[e0][1] + pA[e1][1]))
            mb = _rot((0.5 * (vB[f0][0] + vB[f1][0]), 0.5 * (vB[f0][1] + vB[f1][1])), thB)
            MB = (MA[0] + s * tau[0] + nA[0] * (cd + R), MA[1] + s * tau[1] + nA[1] * (cd + R))
            cB = (MB[0] - mb[0], MB[1] - mb[1])
        else:
            raise ValueError(placement)
    bA = random_body(rng, vA, cA, thA, rr=rrA)
    bB = random_body(rng, vB, cB, thB, rr=rrB)
    return params, bA, bB, (famA, famB)


def gen_two_body(rng, placement, regime, picker, max_tries=20000):
    """A knife-edge-free two-body scene for (placement, regime); returns (scene, info)."""
    want_contacts = 4 if rng.random() < 0.4 else 3
    for _ in range(max_tries):
        long_faces = placement in ("parallel-edges", "multi-contact")
        params, bA, bB, fams = _place(rng, placement, regime, picker, long_faces)
        bodies = [bA, bB]
        if rng.random() < 0.5:
            bodies = [bB, bA]
            fams = fams[::-1]
        sc = scene_of(params, bodies, random_pair_coeff(rng))
        rep = classify_scene(sc)
        if rep["knife"]:
            continue
        if any(r.min_rel_R < -0.9 for r in rep["reports"]):
            continue   # cores too deep in each other
        if placement == "multi-contact":
            nc = max([len(r.contacts) for r in rep["reports"]] + [0])
            if nc < want_contacts:
                continue
        return sc, {"branches": sorted(rep["branches"]), "shapes": "-".join(fams)}
    raise RuntimeError("could not place %s/%s" % (placement, regime))


def two_body_schedule(total=360):
    """(placement, regime) list."""
    plan = {"disk-disk": 40, "disk-vertex": 30, "disk-edge": 35, "vertex-vertex": 55,
            "vertex-edge": 75, "parallel-edges": 70, "multi-contact": 30, "skip": 25}
    scale = total / float(sum(plan.values()))
    out = []
    for pl, cnt in plan.items():
        cnt = max(1, int(round(cnt * scale)))
        if pl == "skip":
            regs = ["skip"]
        elif pl == "parallel-edges":
            regs = ["overlap", "contact", "overlap", "contact", "cohesive", "past-cutoff", "cutoff-0"]
        elif pl == "multi-contact":
            regs = ["overlap"]
        else:
            regs = REGIMES
        for k in range(cnt):
            out.append((pl, regs[k % len(regs)]))
    return out


# ============================================================================================
# many-body generator
# ============================================================================================

def gen_many_body(rng, nbodies, spacing=1.25, params=None, families=None, max_tries=400,
                  fixed=(), velocity_scale=1.0, converge=0.0, rr_range=(0.05, 0.3),
                  size_range=(0.3, 0.65), jitter=0.2, origin=(0.0, 0.0), base=None,
                  min_rel_R=-0.8):
    """Dense jittered-grid packing; each body is redrawn until no pair with the bodies
    already placed is knife-edge.  `base` = bodies placed before (e.g. fixed walls)."""
    if params is None:
        params = random_params(rng)
        if params["cutoff"] == 0.0:
            params["cutoff"] = rnd(rng.uniform(0.05, 0.3))
    families = families or ["disk"] + SHAPE_FAMILIES
    side = int(math.ceil(math.sqrt(nbodies)))
    bodies = list(base or [])
    nbase = len(bodies)
    sites = [(origin[0] + (k % side - 0.5 * (side - 1)) * spacing,
              origin[1] + (k // side - 0.5 * (side - 1)) * spacing) for k in range(nbodies)]
    ctr = (sum(s[0] for s in sites) / nbodies, sum(s[1] for s in sites) / nbodies)
    for k, site in enumerate(sites):
        for _ in range(max_tries):
            fam = rng.choice(families)
            size = rng.uniform(*size_range)
            verts = make_shape(rng, fam, size)
            c = (site[0] + rng.uniform(-jitter, jitter) * spacing,
                 site[1] + rng.uniform(-jitter, jitter) * spacing)
            b = random_body(rng, verts, c, rng.uniform(-math.pi, math.pi),
                            rr=rng.uniform(*rr_range))
            b["velocity"] = [rnd(velocity_scale * rng.uniform(-1, 1) - converge * (c[0] - ctr[0])),
                             rnd(velocity_scale * rng.uniform(-1, 1) - converge * (c[1] - ctr[1]))]
            b["omega"] = rnd(rng.uniform(-2, 2))
            trial = scene_of(params, bodies + [b])
            rep = classify_scene(trial, new_index=len(bodies))
            if rep["knife"]:
                continue
            if any(r.min_rel_R < min_rel_R for r in rep["reports"]):
                continue
            bodies.append(b)
            break
        else:
            raise RuntimeError("could not place body %d" % (nbase + k))
    return params, bodies


def gen_trajectory_scene(rng, kind, steps=1200, dt=1e-3, snapshot_every=50):
    """Run scenes for the trajectory fixtures.

    kind "floor": 13 mobile bodies falling (gravity (0, -2)) onto a floor of 3 fixed slabs.
    kind "cluster": an 8x8 cluster of 60 mobile bodies with random velocities around 4 fixed
    hexagon posts, no gravity.  Both with cohesion, damping and friction.
    """
    params = {"c_n": rnd(rng.uniform(0.3, 1.0)), "c_t": rnd(rng.uniform(0.1, 0.5)),
              "mu": rnd(rng.uniform(0.1, 0.4)), "delta_ua": 0.5,
              "cutoff": rnd(rng.uniform(0.05, 0.15)), "k_n": 1000.0, "k_na": rnd(rng.uniform(2, 6))}
    fams = ["disk"] + SHAPE_FAMILIES
    if kind == "floor":
        walls = []
        for k in range(3):
            walls.append({"center": [rnd((k - 1) * 3.7), -2.6], "theta": 0.0,
                          "vertices": [[-1.6, -0.3], [1.6, -0.3], [1.6, 0.3], [-1.6, 0.3]],
                          "rounded_radius": 0.1, "mass": 1.0, "velocity": [0.0, 0.0],
                          "omega": 0.0, "type": 2, "fixed": True})
        params, bodies = gen_many_body(rng, 13, spacing=1.3, params=params, families=fams,
                                       velocity_scale=0.4, converge=0.4, rr_range=(0.1, 0.2),
                                       size_range=(0.3, 0.5), jitter=0.08, origin=(0.0, 0.3),
                                       base=walls, min_rel_R=-0.2)
        gravity = (0.0, -2.0)
        pcs = [{"types": [1, 2], "k_n": 1500.0, "k_na": params["k_na"]}]
    elif kind == "cluster":
        posts = []
        for (x, y) in ((-1.2, -1.2), (1.2, -1.2), (-1.2, 1.2), (1.2, 1.2)):
            verts = make_shape(rng, "hexagon", 0.45)
            posts.append({"center": [x, y], "theta": rnd(rng.uniform(-3, 3)), "vertices": verts,
                          "rounded_radius": 0.1, "mass": 2.0, "velocity": [0.0, 0.0],
                          "omega": 0.0, "type": 2, "fixed": True})
        params, bodies = gen_many_body(rng, 60, spacing=1.2, params=params, families=fams,
                                       velocity_scale=0.8, converge=0.0, rr_range=(0.1, 0.2),
                                       size_range=(0.3, 0.45), jitter=0.08, base=posts,
                                       min_rel_R=-0.2)
        gravity = (0.0, 0.0)
        pcs = [{"types": [1, 2], "k_n": 2000.0, "k_na": params["k_na"]}]
        snapshot_every = 100
    else:
        raise ValueError(kind)
    return scene_of(params, bodies, pcs, gravity, steps=steps, dt=dt,
                    snapshot_every=snapshot_every)


def gen_small_run_scene(rng, nbodies=None, steps=400, dt=1e-3, snapshot_every=50):
    """A small random run scene (4-8 mobile bodies converging, sometimes on a fixed floor with
    gravity), for the live trajectory check."""
    n = nbodies or rng.randint(4, 8)
    params = random_params(rng)
    if params["cutoff"] == 0.0 and rng.random() < 0.7:
        params["cutoff"] = rnd(rng.uniform(0.05, 0.2))
    params["k_n"] = rnd(rng.uniform(200.0, 1000.0))
    params["k_na"] = rnd(rng.uniform(0.0, 5.0))
    base, gravity = [], (0.0, 0.0)
    if rng.random() < 0.5:
        base = [{"center": [0.0, -2.4], "theta": rnd(rng.uniform(-0.05, 0.05)),
                 "vertices": [[-3.0, -0.3], [3.0, -0.3], [3.0, 0.3], [-3.0, 0.3]],
                 "rounded_radius": 0.1, "mass": 1.0, "velocity": [0.0, 0.0], "omega": 0.0,
                 "type": 1, "fixed": True}]
        gravity = (0.0, -rnd(rng.uniform(0.5, 3.0)))
    params, bodies = gen_many_body(rng, n, spacing=1.3, params=params, velocity_scale=0.4,
                                   converge=0.5, rr_range=(0.1, 0.25), size_range=(0.3, 0.5),
                                   jitter=0.08, base=base, min_rel_R=-0.2)
    return scene_of(params, bodies, random_pair_coeff(rng), gravity, steps=steps, dt=dt,
                    snapshot_every=snapshot_every)


def state_scene(scene, snap):
    """The scene with centres/thetas/velocities of a run snapshot (for the classifier)."""
    out = dict(scene)
    out["bodies"] = []
    for b, s in zip(scene["bodies"], snap["bodies"]):
        nb = dict(b)
        nb["center"] = s["center"]
        nb["theta"] = s["theta"]
        nb["velocity"] = s["velocity"]
        nb["omega"] = s["omega"]
        out["bodies"].append(nb)
    return out


def main(argv):
    import argparse
    import json
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--count", type=int, default=5)
    ap.add_argument("--many", type=int, default=0, help="bodies per scene (0: two-body)")
    a = ap.parse_args(argv)
    rng = random.Random(a.seed)
    picker = ShapePicker(rng)
    sched = two_body_schedule()
    for k in range(a.count):
        if a.many:
            params, bodies = gen_many_body(rng, a.many)
            sc = scene_of(params, bodies)
        else:
            pl, reg = sched[rng.randrange(len(sched))]
            sc, info = gen_two_body(rng, pl, reg, picker)
        print(json.dumps(sc))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
