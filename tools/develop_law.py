#!/usr/bin/env python3
"""A Python model of the LAMMPS *develop* `pair_style body/rounded/polygon` (the 2026 rewrite
with the `history` keyword), written from reading its source, for the fixture generator
(tools/gen_develop_fixtures.py) and the live check (tools/live_develop.py).

It does two things for one state (a `forces` call, i.e. LAMMPS' setup call, fresh history):

* classify: per pair, the nearest point of the other core for every vertex, the surface
  separation R, contact (R < EPSILON*rmin) or cohesion without contact, the vertex-vertex
  rule (counted in the first call only, and only when the two vertices are mutually
  nearest), the contacts, the applied contacts (the two farthest apart along the tangent of
  the first, or the one with the largest overlap) and j_a.  The result is a set of branch
  labels and a list of *knife-edge* reasons: quantities within KNIFE_REL (relative) of a
  threshold where round-off could flip a branch (R vs 0, R vs EPSILON*rmin, R vs cutoff,
  delta_a vs EPSILON*rmin, ties between nearest features, contacts or contact pairs, a
  vertex (nearly) on the other core: the source aborts with exit status 3 when a vertex is
  exactly on it).
* evaluate: the energy and the per-body forces and torques of that call, so that the
  classification can be checked against the oracle (it reproduces the oracle to round-off;
  with `history` the friction spring is unloaded in a setup call and gives no force).

Conventions as in the oracle's scene mapping: pairs (i, j) with i < j in index order, the
body frame rotated by the quaternion (cos theta/2, 0, 0, sin theta/2), angular momentum
izz * omega.  Standard library only; no LAMMPS code.
"""

import math

EPSILON = 1.0e-3      # the source's EPSILON (contact threshold EPSILON * rmin)
EFF_CONTACTS = 2
BIG = 1.0e20
KNIFE_REL = 1.0e-6    # relative margin around a threshold
ON_CORE_REL = 1.0e-3  # |d| < ON_CORE_REL * (rr_i + rr_j): vertex (nearly) on the other core


class Touch(Exception):
    """A vertex exactly on the other core: the source raises an error (exit status 3)."""


def default_izz(body):
    """Default moment of inertia about `center` (scene-format.md)."""
    m = float(body["mass"])
    v = body["vertices"]
    n = len(v)
    if n == 1:
        r = float(body["rounded_radius"])
        return 0.5 * m * r * r
    if n == 2:
        (x0, y0), (x1, y1) = v
        dx, dy = x1 - x0, y1 - y0
        mx, my = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        return m * ((dx * dx + dy * dy) / 12.0 + (mx * mx + my * my))
    a2 = s = 0.0
    for k in range(n):
        x0, y0 = v[k]
        x1, y1 = v[(k + 1) % n]
        c = x0 * y1 - x1 * y0
        a2 += c
        s += c * (x0 * x0 + x0 * x1 + x1 * x1 + y0 * y0 + y0 * y1 + y1 * y1)
    return abs(m * s / (6.0 * a2))


class Body:
    """Space-frame geometry and velocity of one body as the source sees it."""

    __slots__ = ("idx", "n", "x", "y", "rr", "er", "radius", "d", "p", "edges", "type",
                 "vx", "vy", "wz", "kind")

    def __init__(self, b, idx):
        self.idx = idx
        self.x, self.y = float(b["center"][0]), float(b["center"][1])
        th = float(b.get("theta", 0.0))
        self.rr = float(b["rounded_radius"])
        self.type = int(b.get("type", 1))
        verts = [(float(v[0]), float(v[1])) for v in b["vertices"]]
        self.n = n = len(verts)
        self.kind = kind_of(b["vertices"])
        # quat_to_mat of (w, 0, 0, k), then matvec
        w, k = math.cos(0.5 * th), math.sin(0.5 * th)
        w2, k2, twokw = w * w, k * k, 2.0 * k * w
        m00 = w2 - k2
        m01 = 0.0 - twokw
        m10 = 0.0 + twokw
        self.d = [(m00 * vx + m01 * vy, m10 * vx + m00 * vy) for vx, vy in verts]
        self.p = [(self.x + dx, self.y + dy) for dx, dy in self.d]
        er2 = max(vx * vx + vy * vy for vx, vy in verts)
        self.er = self.rr if n == 1 else math.sqrt(er2)
        self.radius = self.rr if n == 1 else self.er + self.rr
        # edges: (np1, np2, enx, eny, vsq), as body2space() stores them
        if n == 1:
            ends = []
        elif n == 2:
            ends = [(0, 1)]
        else:
            ends = [(m, 0 if m + 1 == n else m + 1) for m in range(n)]
        self.edges = []
        for np1, np2 in ends:
            a, bb = self.d[np1], self.d[np2]
            vx, vy = bb[0] - a[0], bb[1] - a[1]
            vsq = vx * vx + vy * vy
            ex = ey = 0.0
            if n > 2 and vsq > 0.0:
                ex, ey = vy, -vx
                if ex * a[0] + ey * a[1] < 0.0:
                    ex, ey = -ex, -ey
                val = ex * ex + ey * ey
                if val > 0.0:
                    sc = 1.0 / math.sqrt(val)
                    ex, ey = ex * sc, ey * sc
            self.edges.append((np1, np2, ex, ey, vsq))
        # velocity; omega through angmom_to_omega(izz * omega) with the quaternion frame
        fixed = bool(b.get("fixed", False))
        vel = b.get("velocity", [0.0, 0.0])
        om = float(b.get("omega", 0.0))
        if fixed:
            vel, om = [0.0, 0.0], 0.0
        self.vx, self.vy = float(vel[0]), float(vel[1])
        izz = float(b["izz"]) if b.get("izz") is not None else default_izz(b)
        ez2 = w * w + k * k
        self.wz = ((izz * om) * ez2) / izz * ez2


def kind_of(verts):
    n = len(verts)
    if n == 1:
        return "disk"
    if n == 2:
        return "rod"
    if n == 3:
        return "triangle" if _regular(verts) else "irregular"
    if n == 4:
        return "square" if _regular(verts) else "irregular"
    if n == 5:
        return "pentagon" if _regular(verts) else "irregular"
    if n == 6:
        return "hexagon" if _regular(verts) else "irregular"
    return "irregular"


def _regular(verts):
    n = len(verts)
    L = [math.hypot(verts[(k + 1) % n][0] - verts[k][0], verts[(k + 1) % n][1] - verts[k][1])
         for k in range(n)]
    r = [math.hypot(x, y) for x, y in verts]
    return max(L) - min(L) <= 1e-6 * max(L) and max(r) - min(r) <= 1e-6 * max(r)


class NP:
    """Result of nearest_point()."""
    __slots__ = ("d", "h", "n", "nv", "early", "inside")


def nearest_point(B, xp, dcut, knife=None, L=1.0):
    """The source's nearest_point(): nearest point h on the core of B to xp.

    Returns NP(d signed distance, h, n unit normal, nv vertex index or -1, early = returned
    the lower bound without h, inside = xp inside the core).  Appends knife-edge reasons."""
    r = NP()
    r.early = r.inside = False
    x0, x1 = xp
    nv = 0
    hx, hy = B.x + B.d[0][0], B.y + B.d[0][1]
    dx, dy = x0 - hx, x1 - hy
    dmin = dx * dx + dy * dy
    if not B.edges:
        for m in range(1, B.n):
            px, py = B.x + B.d[m][0], B.y + B.d[m][1]
            dx, dy = x0 - px, x1 - py
            dsq = dx * dx + dy * dy
            if dsq < dmin:
                dmin, nv, hx, hy = dsq, m, px, py
    smax, emax, sds = -BIG, -1, []
    for ne, (np1, np2, ex, ey, vsq) in enumerate(B.edges):
        if vsq == 0.0:
            continue
        da = B.d[np1]
        ux, uy = x0 - (B.x + da[0]), x1 - (B.y + da[1])
        sd = ux * ex + uy * ey
        sds.append(sd)
        if emax < 0 or sd > smax:
            smax, emax = sd, ne
    if B.n > 2 and emax >= 0 and smax > dcut:
        r.d, r.h, r.n, r.nv, r.early = smax, None, None, -1, True
        return r
    if B.n > 2 and emax >= 0 and smax < 0.0:
        if knife is not None:
            s2 = sorted(sds)
            if len(s2) > 1 and s2[-1] - s2[-2] <= KNIFE_REL * L:
                knife.append("inside the core: nearest-edge tie")
        ex, ey = B.edges[emax][2], B.edges[emax][3]
        r.d, r.h, r.n, r.nv, r.inside = smax, (x0 - smax * ex, x1 - smax * ey), (ex, ey), -1, True
        return r
    first = True
    cands = []
    for ne, (np1, np2, ex, ey, vsq) in enumerate(B.edges):
        ax, ay = B.x + B.d[np1][0], B.y + B.d[np1][1]
        ux, uy = x0 - ax, x1 - ay
        if ux * ex + uy * ey < 0.0:
            continue
        bx, by = B.x + B.d[np2][0], B.y + B.d[np2][1]
        vx, vy = bx - ax, by - ay
        t = (ux * vx + uy * vy) / vsq if vsq > 0.0 else 0.0
        if t <= 0.0:
            px, py, nvp = ax, ay, np1
        elif t >= 1.0:
            px, py, nvp = bx, by, np2
        else:
            px, py, nvp = ax + t * vx, ay + t * vy, -1
        dx, dy = x0 - px, x1 - py
        dsq = dx * dx + dy * dy
        cands.append((t, dsq))
        if first or dsq < dmin:
            first = False
            dmin, nv, hx, hy = dsq, nvp, px, py
    d = math.sqrt(dmin)
    if knife is not None:
        # a projection at an end of an edge (t ~ 0 or 1) at the nearest distance: whether the
        # nearest feature is the vertex or the edge depends on round-off
        for t, dsq in cands:
            if (abs(t) <= KNIFE_REL or abs(t - 1.0) <= KNIFE_REL) and \
                    abs(math.sqrt(dsq) - d) <= KNIFE_REL * max(d, L):
                knife.append("nearest feature: vertex/edge tie (t ~ 0 or 1)")
                break
    if d == 0.0:
        raise Touch("a vertex touches the core of body %d" % (B.idx + 1))
    r.d, r.h, r.n, r.nv = d, (hx, hy), ((x0 - hx) / d, (x1 - hy) / d), nv
    return r


def normal_force(R, kn, kna, cut):
    """(energy, fe, fc) of the source's normal_force()."""
    if R > cut:
        return 0.0, 0.0, 0.0
    dna = cut - R
    fc = -kna * dna
    energy = -0.5 * kna * dna * dna
    fe = 0.0
    if R < 0.0:
        fe = -kn * R
        energy += 0.5 * kn * R * R
    return energy, fe, fc


def near(val, thr, scale):
    return abs(val - thr) <= KNIFE_REL * max(abs(thr), scale)


class Params:
    __slots__ = ("c_n", "c_t", "mu", "delta_ua", "cut", "history", "coeff")

    def __init__(self, scene):
        p = scene["params"]
        self.c_n, self.c_t, self.mu = float(p["c_n"]), float(p["c_t"]), float(p["mu"])
        self.delta_ua = float(p["delta_ua"])
        if self.delta_ua < 0:
            self.delta_ua = 1.0
        self.cut = float(p["cutoff"])
        self.history = scene.get("history") not in (None, False)
        self.coeff = {}
        default = (float(p["k_n"]), float(p["k_na"]))
        self.coeff[None] = default
        for e in scene.get("pair_coeff", []):
            a, b = sorted(int(t) for t in e["types"])
            self.coeff[(a, b)] = (float(e["k_n"]), float(e["k_na"]))

    def k(self, ti, tj):
        return self.coeff.get(tuple(sorted((ti, tj))), self.coeff[None])


class Contact:
    __slots__ = ("ib", "jb", "vertex", "jvertex", "xv", "xe", "n", "sep", "fe", "fc", "energy")


class PairResult:
    def __init__(self, i, j):
        self.i, self.j = i, j
        self.labels = set()
        self.knife = []
        self.evaluated = False
        self.contacts = []
        self.applied = []        # indices into contacts
        self.j_a = 1.0
        self.n_direct = 0
        self.n_inter = 0         # interactions counted (contacts + direct cohesion)
        self.energy = 0.0
        self.f = {}              # body index -> [fx, fy, tz]
        self.min_rel_R = math.inf
        self.vv_accepted = 0
        self.vv_rejected = 0


def _add(res, body, x, fx, fy):
    """Force (fx, fy) on `body` acting at point x: force and torque about its centre."""
    acc = res.f.setdefault(body.idx, [0.0, 0.0, 0.0])
    acc[0] += fx
    acc[1] += fy
    acc[2] += (x[0] - body.x) * fy - (x[1] - body.y) * fx


def _damping_friction(res, P, bi, bj, pc, n, fne, friction):
    """damping_friction() for a setup call: damping always; Coulomb friction without history;
    with history the spring is unloaded (zero force) and only accumulated."""
    vix = bi.vx + (-bi.wz * (pc[1] - bi.y))
    viy = bi.vy + (bi.wz * (pc[0] - bi.x))
    vjx = bj.vx + (-bj.wz * (pc[1] - bj.y))
    vjy = bj.vy + (bj.wz * (pc[0] - bj.x))
    vrx, vry = vix - vjx, viy - vjy
    vnnr = vrx * n[0] + vry * n[1]
    vnx, vny = vnnr * n[0], vnnr * n[1]
    vtx, vty = vrx - vnx, vry - vny
    fx = -P.c_n * vnx - P.c_t * vtx
    fy = -P.c_n * vny - P.c_t * vty
    if P.c_n > 0 or P.c_t > 0:
        res.labels.add("damping")
    vtmag = math.sqrt(vtx * vtx + vty * vty)
    if friction and P.history:
        if fne > 0.0:
            res.labels.add("friction-history (unloaded spring)")
    elif friction and fne > 0.0 and vtmag > 0.0:
        if P.mu > 0:
            a, b = P.mu * fne, P.c_t * vtmag
            res.labels.add("friction-coulomb" if a < b else "friction-capped-by-c_t")
            if near(a, b, max(a, b)):
                res.knife.append("friction: mu*fne ~ c_t*|v_t|")
        scale = min(P.mu * fne, P.c_t * vtmag) / vtmag
        fx -= scale * vtx
        fy -= scale * vty
    _add(res, bi, pc, fx, fy)
    _add(res, bj, pc, -fx, -fy)


def _contact_point(xi, xj, n, rri, rrj):
    return (0.5 * ((xi[0] - rri * n[0]) + (xj[0] + rrj * n[0])),
            0.5 * ((xi[1] - rri * n[1]) + (xj[1] + rrj * n[1])))


def _sphere_sphere(res, P, bi, bj, kn, kna):
    cut = P.cut
    delx, dely = bi.x - bj.x, bi.y - bj.y
    rij = math.sqrt(delx * delx + dely * dely)
    cd = bi.rr + bj.rr
    rmin = min(bi.rr, bj.rr)
    res.labels.add("disk-disk")
    if rij < ON_CORE_REL * cd:
        res.knife.append("disk centres (nearly) coincide")
        if rij == 0.0:
            raise Touch("coincident disks")
    R = rij - cd
    res.min_rel_R = R / cd if cd > 0 else R
    L = EPSILON * max(rmin, 1e-300)
    for thr, what in ((0.0, "R vs 0"), (EPSILON * rmin, "R vs EPSILON*rmin"), (cut, "R vs cutoff")):
        if near(R, thr, L):
            res.knife.append("disk-disk " + what)
    energy, fe, fc = normal_force(R, kn, kna, cut)
    fpair = fe + fc
    fx, fy = delx * fpair / rij, dely * fpair / rij
    _add(res, bi, (bi.x, bi.y), fx, fy)
    _add(res, bj, (bj.x, bj.y), -fx, -fy)
    res.energy += energy
    if R > cut:
        res.labels.add("disk-disk-beyond-cutoff")
    else:
        res.n_inter = 1
        res.labels.add("disk-disk-overlap" if R < 0 else (
            "disk-disk-touch" if R <= EPSILON * rmin else "disk-disk-cohesive"))
    if R <= EPSILON * rmin:
        n = (delx / rij, dely / rij)
        pc = _contact_point((bi.x, bi.y), (bj.x, bj.y), n, bi.rr, bj.rr)
        _damping_friction(res, P, bi, bj, pc, n, fe, 1)


def _vertex_against_edge(res, P, bi, bj, first, kn, kna):
    cut = P.cut
    rri, rrj = bi.rr, bj.rr
    cd = rri + rrj
    rmin = min(rri, rrj)
    L = EPSILON * max(rmin, 1e-300)
    energy = 0.0
    for ni in range(bi.n):
        xpi = bi.p[ni]
        dist = math.sqrt((xpi[0] - bj.x) ** 2 + (xpi[1] - bj.y) ** 2)
        if dist > bj.er + rrj + rri + cut:
            continue
        np_ = nearest_point(bj, xpi, rri + rrj + cut, res.knife, L)
        R = np_.d - cd
        if near(R, cut, L):
            res.knife.append("R vs cutoff")
        if R > cut:
            continue
        if abs(np_.d) < ON_CORE_REL * cd:
            res.knife.append("vertex (nearly) on the other core (exit 3 when exactly on it)")
        res.min_rel_R = min(res.min_rel_R, R / cd if cd > 0 else R)
        if np_.nv >= 0:
            if not first:
                res.labels.add("vertex-vertex-second-call-skipped")
                continue
            if bi.n > 1:
                m = nearest_point(bi, np_.h, BIG, res.knife, L)
                if m.nv != ni:
                    res.labels.add("vertex-vertex-rejected-not-mutual")
                    res.vv_rejected += 1
                    continue
            res.vv_accepted += 1
            if bi.n == 1:
                res.labels.add("disk-vertex")
            elif bj.n == 1:
                res.labels.add("vertex-disk")
            else:
                res.labels.add("vertex-vertex")
        else:
            res.labels.add("disk-edge" if bi.n == 1 else "vertex-edge")
        if np_.inside:
            res.labels.add("inside-core")
        res.n_inter += 1
        for thr, what in ((0.0, "R vs 0"), (EPSILON * rmin, "R vs EPSILON*rmin")):
            if near(R, thr, L):
                res.knife.append(what)
        ev, fe, fc = normal_force(R, kn, kna, cut)
        n = np_.n
        if R < EPSILON * rmin:
            c = Contact()
            c.ib, c.jb, c.vertex, c.jvertex = bi, bj, ni, np_.nv
            c.xv, c.xe, c.n = xpi, np_.h, n
            c.fe = (n[0] * fe, n[1] * fe)
            c.fc = (n[0] * fc, n[1] * fc)
            c.sep, c.energy = R, ev
            res.contacts.append(c)
            res.labels.add("contact-overlap" if R < 0 else "contact-touch")
        else:
            res.n_direct += 1
            res.labels.add("cohesive-direct")
            energy += ev
            fx, fy = n[0] * fc, n[1] * fc
            _add(res, bi, xpi, fx, fy)
            _add(res, bj, np_.h, -fx, -fy)
    res.energy += energy


def _contact_forces(res, P, c, j_a, friction):
    bi, bj = c.ib, c.jb
    pc = _contact_point(c.xv, c.xe, c.n, bi.rr, bj.rr)
    res.energy += c.energy
    fx = c.fe[0] + c.fc[0] * j_a
    fy = c.fe[1] + c.fc[1] * j_a
    _add(res, bi, pc, fx, fy)
    _add(res, bj, pc, -fx, -fy)
    fne = math.sqrt(c.fe[0] * c.fe[0] + c.fe[1] * c.fe[1])
    _damping_friction(res, P, bi, bj, pc, c.n, fne, friction)


def contact_separation(c1, c2):
    return abs(-c1.n[1] * (c2.xv[0] - c1.xv[0]) + c1.n[0] * (c2.xv[1] - c1.xv[1]))


def pair(bi, bj, P):
    """Classify and evaluate the pair (bi, bj), bi the lower index.  Raises Touch."""
    res = PairResult(bi.idx, bj.idx)
    kn, kna = P.k(bi.type, bj.type)
    r = math.sqrt((bi.x - bj.x) ** 2 + (bi.y - bj.y) ** 2)
    thr = bi.radius + bj.radius + P.cut
    if near(r, thr, 0.0):
        res.knife.append("centre distance vs radius_i + radius_j + cutoff")
    if r > thr:
        res.labels.add("skip-rule")
        return res
    res.evaluated = True
    if bi.n == 1 and bj.n == 1:
        _sphere_sphere(res, P, bi, bj, kn, kna)
        return res
    _vertex_against_edge(res, P, bi, bj, 1, kn, kna)
    _vertex_against_edge(res, P, bj, bi, 0, kn, kna)
    cs = res.contacts
    nc = len(cs)
    if res.n_inter == 0:
        res.labels.add("beyond-cutoff")
    if nc:
        res.labels.add("contacts-%s" % (nc if nc < 4 else "4+"))
    if nc and res.n_direct:
        res.labels.add("contact-and-cohesive-direct")
    if nc > 0:
        rmin = min(bi.rr, bj.rr)
        L = EPSILON * max(rmin, 1e-300)
        m0, n0, j_a = 0, -1, 1.0
        for m in range(1, nc):
            if cs[m].sep < cs[m0].sep:
                m0 = m
        delta_max = EPSILON * rmin
        das = []
        for m in range(nc - 1):
            for n in range(m + 1, nc):
                da = contact_separation(cs[m], cs[n])
                das.append(da)
                if near(da, EPSILON * rmin, L):
                    res.knife.append("delta_a vs EPSILON*rmin")
                if da > delta_max:
                    delta_max, m0, n0 = da, m, n
        big = sorted(d for d in das if d > EPSILON * rmin)
        if len(big) >= 2 and big[-1] - big[-2] <= KNIFE_REL * max(big[-1], L):
            res.knife.append("tie between the two largest delta_a")
        if n0 < 0 and nc >= 2:
            seps = sorted(c.sep for c in cs)
            if seps[1] - seps[0] <= KNIFE_REL * max(abs(seps[0]), L):
                res.knife.append("tie between the largest overlaps")
        if n0 >= 0:
            j_a = max(delta_max / (EFF_CONTACTS * P.delta_ua), 1.0)
            if near(delta_max / (EFF_CONTACTS * P.delta_ua), 1.0, 1.0):
                res.knife.append("j_a ~ 1")
            res.labels.add("two-applied-ja>1" if j_a > 1.0 else "two-applied-ja=1")
            if nc > 2:
                res.labels.add("contacts-unapplied")
            if not P.history and P.mu > 0 and near(cs[n0].sep, cs[m0].sep, L):
                # without history the friction acts at the applied contact with the larger
                # overlap
                res.knife.append("applied contacts: equal overlaps (friction contact)")
        else:
            res.labels.add("one-applied")
            if nc >= 2:
                res.labels.add("contacts-unapplied")
                res.labels.add("delta_a-below-threshold")
        res.j_a = j_a
        friction_m = 1
        if n0 >= 0 and cs[n0].sep < cs[m0].sep:
            friction_m = 0
            if not P.history:
                res.labels.add("friction-contact-second")
        friction_n = 1 - friction_m
        if P.history:
            friction_m = friction_n = 1
        res.applied = [m0] + ([n0] if n0 >= 0 else [])
        _contact_forces(res, P, cs[m0], j_a, friction_m)
        if n0 >= 0:
            _contact_forces(res, P, cs[n0], j_a, friction_n)
    return res


class SceneResult:
    def __init__(self, n):
        self.pe = 0.0
        self.bodies = [[0.0, 0.0, 0.0] for _ in range(n)]
        self.knife = []           # (i, j, reason)
        self.labels = set()
        self.reports = []         # PairResult of the evaluated pairs
        self.touch = None         # message when the oracle would exit with status 3


def evaluate(scene, only=None):
    """Classify and evaluate every pair of the scene (or only the pairs with body `only`)."""
    P = Params(scene)
    bodies = [Body(b, k) for k, b in enumerate(scene["bodies"])]
    nb = len(bodies)
    out = SceneResult(nb)
    if P.cut == 0.0:
        out.labels.add("cutoff-0")
    if only is None:
        pairs = ((i, j) for i in range(nb) for j in range(i + 1, nb))
    else:
        pairs = ((min(k, only), max(k, only)) for k in range(nb) if k != only)
    for i, j in pairs:
        bi, bj = bodies[i], bodies[j]
        # cheap prefilter well outside the pruning distance
        if abs(bi.x - bj.x) > 1.001 * (bi.radius + bj.radius + P.cut) + 1e-9 or \
                abs(bi.y - bj.y) > 1.001 * (bi.radius + bj.radius + P.cut) + 1e-9:
            continue
        try:
            res = pair(bi, bj, P)
        except Touch as e:
            out.touch = "pair (%d, %d): %s" % (i, j, e)
            out.knife.append((i, j, "vertex exactly on the other core (exit 3)"))
            continue
        out.knife += [(i, j, k) for k in res.knife]
        out.labels |= res.labels
        if res.evaluated:
            out.reports.append(res)
            out.pe += res.energy
            for k, f in res.f.items():
                acc = out.bodies[k]
                acc[0] += f[0]
                acc[1] += f[1]
                acc[2] += f[2]
    return out


def compare_to(out, ref):
    """Largest relative differences (forces, torques, pe) between the model and an oracle
    `forces` answer, each relative to max(1, largest |value| of that quantity)."""
    fs = max([1.0] + [abs(b[k]) for b in ref["bodies"] for k in ("fx", "fy")])
    ts = max([1.0] + [abs(b["tz"]) for b in ref["bodies"]])
    ef = max([0.0] + [abs(a[0] - b["fx"]) / fs for a, b in zip(out.bodies, ref["bodies"])] +
             [abs(a[1] - b["fy"]) / fs for a, b in zip(out.bodies, ref["bodies"])])
    et = max([0.0] + [abs(a[2] - b["tz"]) / ts for a, b in zip(out.bodies, ref["bodies"])])
    ep = abs(out.pe - ref["pe"]) / max(1.0, abs(ref["pe"]))
    return ef, et, ep
