#!/usr/bin/env python3
"""Periodic boxes for rapier-dem scenes (model "lammps-2025"): a model of which pairs
LAMMPS 22 Jul 2025 evaluates, with which roles, and random periodic scenes.

Scene key (see docs/periodic-lammps-notes.md):
    "box": {"lo": [x, y], "hi": [x, y], "periodic": [bool, bool]}
A periodic axis is LAMMPS `p` with the box's lo/hi; a non-periodic axis is unbounded
(LAMMPS `f` with a padded extent, as in open space).

The pair model (`lammps_pairs`) emulates, for one MPI rank, `comm_style brick` borders()
(ghost creation, in LAMMPS's order) and the `neighbor nsq` half list with newton on
(npair_nsq.cpp: local-local pairs i < j, ghost pairs by the tag-parity rule, equal tags by
the coordinate rule).  tools/check_periodic_rules.py checks it against the binary's own
neighbour list (same pairs, same order, bitwise the same ghost coordinates).

`classify_periodic` runs the knife-edge classifier of gen_scenes.py on every pair LAMMPS
evaluates, with LAMMPS's roles, so periodic fixtures are as free of knife-edge states as
the open-space ones.  The generators build the periodic fixture and live scenes.
Written from the LAMMPS documentation, the source as a reference, and black-box tests.
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lammps_oracle as lo  # noqa: E402
import gen_scenes as gs  # noqa: E402

rnd = gs.rnd
BIG = 1.0e20

SQ4 = [[-2.0, -2.0], [-2.0, 2.0], [2.0, 2.0], [2.0, -2.0]]   # data.squares: side 4
# in.squares parameters (c_n c_t mu delta_ua cut_inner; k_n k_na)
SQUARES_PARAMS = {"c_n": 0.1, "c_t": 0.1, "mu": 0.1, "delta_ua": 0.5, "cutoff": 0.5,
                  "k_n": 100.0, "k_na": 2.0}


# ============================================================================================
# LAMMPS model: wrap, ghosts, half neighbour list
# ============================================================================================

class Box:
    """lo, hi, periodic, prd = hi - lo (as LAMMPS computes it) of the scene's box."""

    def __init__(self, scene):
        b = lo.scene_box(scene)
        if b is None:
            raise ValueError("scene has no periodic box")
        self.lo, self.hi, self.per = b
        self.prd = [self.hi[0] - self.lo[0], self.hi[1] - self.lo[1]]

    def length(self, a):
        return self.prd[a] if self.per[a] else 0.0


def remap(x, lo_, hi_, prd):
    """read_data's Domain::remap on one periodic coordinate: (wrapped x, image)."""
    img = 0
    while x < lo_:
        x += prd
        img -= 1
    while x >= hi_:
        x -= prd
        img += 1
    return max(x, lo_), img


def pbc_step(x, img, lo_, hi_, prd):
    """Domain::pbc() on one periodic coordinate (called at setup and every re-neighbouring)."""
    if x < lo_:
        x += prd
        img -= 1
    if x >= hi_:
        x -= prd
        x = max(x, lo_)
        img += 1
    return x, img


def wrapped_centers(scene):
    """Centres and images after read_data (remap) for a periodic scene."""
    box = Box(scene)
    out = []
    for b in scene["bodies"]:
        c = [float(b["center"][0]), float(b["center"][1])]
        img = [0, 0]
        for a in (0, 1):
            if box.per[a]:
                c[a], img[a] = remap(c[a], box.lo[a], box.hi[a], box.prd[a])
        out.append((c, img))
    return out


def _type_maxerad(scene):
    """Pair style's maxerad per type (max enclosing radius of the type's bodies)."""
    ntypes = max([int(b.get("type", 1)) for b in scene["bodies"]] +
                 [int(t) for pc in scene.get("pair_coeff", []) for t in pc["types"]] + [1])
    m = [0.0] * (ntypes + 1)
    for b in scene["bodies"]:
        t = int(b.get("type", 1))
        if len(b["vertices"]) == 1:
            er = float(b["rounded_radius"])
        else:
            er = max(math.sqrt(x * x + y * y) for (x, y) in lo.space_vertices(b))
        m[t] = max(m[t], er)
    return m


def oracle_skin(scene):
    """The skin the oracle passes to LAMMPS for a periodic scene (see lammps_oracle.py)."""
    max_rr = max(float(b["rounded_radius"]) for b in scene["bodies"])
    return max(2.0 * max_rr + float(scene["params"]["cutoff"]), 1.0) + 1.0


def ghosts(scene, centers, skin=None):
    """Ghost atoms as comm_brick borders() creates them on one rank, in LAMMPS's order.

    centers: wrapped positions of the owned atoms (index k = tag k + 1).  Returns a list of
    (owner index, shift (sx, sy), (x, y)); each hop adds +-prd to the coordinate of the atom
    (or ghost) it copies, so an image k periods away is x + prd + prd ... (k roundings)."""
    box = Box(scene)
    if skin is None:
        skin = oracle_skin(scene)
    me = _type_maxerad(scene)
    nt = len(me) - 1
    cut = max(math.sqrt((me[a] + me[b]) ** 2) + skin
              for a in range(1, nt + 1) for b in range(1, nt + 1))
    atoms = [(k, (0, 0), (c[0], c[1])) for k, c in enumerate(centers)]
    nlocal = len(atoms)
    for dim in (0, 1):
        if not box.per[dim]:
            continue   # one rank, non-periodic: no swaps in this dimension
        lo_, hi_, prd = box.lo[dim], box.hi[dim], box.prd[dim]
        maxneed = int(cut / prd) + 1
        mid = 0.5 * (lo_ + hi_)
        nlast = 0
        for ineed in range(2 * maxneed):
            if ineed % 2 == 0:
                nfirst, nlast = nlast, len(atoms)
                slo, shi, sgn = (-BIG if ineed < 2 else mid), lo_ + cut, 1
            else:
                slo, shi, sgn = hi_ - cut, (BIG if ineed < 2 else mid), -1
            new = []
            for (k, s, p) in atoms[nfirst:nlast]:
                if slo <= p[dim] <= shi:
                    q = list(p)
                    q[dim] = p[dim] + sgn * prd
                    ss = list(s)
                    ss[dim] += sgn
                    new.append((k, tuple(ss), tuple(q)))
            atoms += new
    return atoms[nlocal:]


def lammps_pairs(scene, skin=None, centers=None, reach_only=True):
    """The pairs LAMMPS evaluates for a periodic scene, in LAMMPS's order.

    Each pair: dict(i, j, shift, xi, xj) = body i (LAMMPS's i, local) against the image of
    body j at xj = x_j + shift*prd (computed hop by hop, bitwise as LAMMPS), i.e. the neighbour
    list of npair_nsq.cpp (half, newton on) on the ghosts of `ghosts()`.  reach_only: keep only
    the pairs the pair style does not skip (r <= radius_i + radius_j + cutoff)."""
    if centers is None:
        centers = [c for c, _ in wrapped_centers(scene)]
    if skin is None:
        skin = oracle_skin(scene)
    bodies = scene["bodies"]
    n = len(bodies)
    me = _type_maxerad(scene)
    typ = [int(b.get("type", 1)) for b in bodies]
    radius = [lo.body_radius(b) for b in bodies]
    rc = float(scene["params"]["cutoff"])
    allat = [(k, (0, 0), (centers[k][0], centers[k][1])) for k in range(n)]
    allat += ghosts(scene, centers, skin)
    out = []
    for i in range(n):
        itag = i + 1
        xi, yi = allat[i][2]
        for jj in range(i + 1, len(allat)):
            k, s, (xj, yj) = allat[jj]
            if jj >= n:
                jtag = k + 1
                if itag > jtag:
                    if (itag + jtag) % 2 == 0:
                        continue
                elif itag < jtag:
                    if (itag + jtag) % 2 == 1:
                        continue
                else:   # z equal in 2D: compare y, then x
                    if yj < yi:
                        continue
                    if yj == yi and xj < xi:
                        continue
            dx, dy = xi - xj, yi - yj
            rsq = dx * dx + dy * dy   # (+ dz*dz = 0)
            cn = math.sqrt((me[typ[i]] + me[typ[k]]) ** 2) + skin
            if rsq > cn * cn:
                continue
            if reach_only and math.sqrt(rsq) > radius[i] + radius[k] + rc:
                continue
            out.append({"i": i, "j": k, "shift": s, "xi": (xi, yi), "xj": (xj, yj)})
    return out


def role_rule(a, b, s):
    """The rule of lammps_pairs restated without ghosts: for bodies a <= b (indices) and a
    lattice shift s != (0, 0) between body a and the image b + s, which body is LAMMPS's i.
    Returns (i, j, shift of j's image relative to i)."""
    if a == b:
        return (a, a, s) if (s[1] > 0 or (s[1] == 0 and s[0] > 0)) else None
    if s == (0, 0):
        return (a, b, s)
    if (a + b) % 2 == 0:           # tag sum (a+1)+(b+1) even: the lower tag is i
        return (a, b, s)
    return (b, a, (-s[0], -s[1]))  # odd: the higher tag is i, against the image a - s


# ============================================================================================
# periodic classifier (knife-edge check and branches with LAMMPS's roles)
# ============================================================================================

def _geo_at(body, idx, center):
    b = dict(body)
    b["center"] = [center[0], center[1]]
    return gs.Geo(b, idx)


def classify_periodic(scene, rel=gs.KNIFE_REL, only=None):
    """gen_scenes.classify_scene for a periodic scene: every pair LAMMPS evaluates (images
    included), with LAMMPS's roles and tags (a self-image pair has equal tags: its vertex-
    vertex forces are dropped both ways).  `only` = a body index: pairs involving it.
    Extra keys: pairs (i, j, shift, n_inter), features (set of strings)."""
    params = gs._params_of(scene)
    coeff = {}
    for pc in scene.get("pair_coeff", []):
        a, b = sorted(int(t) for t in pc["types"])
        coeff[(a, b)] = (float(pc["k_n"]), float(pc["k_na"]))
    centers = [c for c, _ in wrapped_centers(scene)]
    knife, branches, reports, pairs = [], set(), [], []
    feats = set()
    if params["cutoff"] == 0.0:
        branches.add("cutoff-0")
    shifts_of = {}
    for pr in lammps_pairs(scene, centers=centers):
        i, j, s = pr["i"], pr["j"], pr["shift"]
        if only is not None and only not in (i, j):
            continue
        bi, bj = scene["bodies"][i], scene["bodies"][j]
        gi = _geo_at(bi, i, pr["xi"])
        gj = _geo_at(bj, j, pr["xj"])
        kk = coeff.get(tuple(sorted((gi.type, gj.type))))
        pp = params if kk is None else dict(params, k_n=kk[0], k_na=kk[1])
        rep = gs.classify_pair(gi, gj, pp, rel=rel)
        knife += [(i, j, s, k) for k in rep.knife]
        branches |= rep.branches
        if rep.evaluated:
            reports.append(rep)
        pairs.append({"i": i, "j": j, "shift": list(s), "n_inter": rep.n_inter})
        # features of the evaluated pairs (within reach; past-cutoff ones have n_inter 0)
        if i == j:
            feats.add("self-image-in-reach")
        elif s != (0, 0):
            feats.add("through-boundary")
            if s[0] and s[1]:
                feats.add("through-corner")
            feats.add("i-lower-tag" if i < j else "i-higher-tag")
        if rep.n_inter:
            if i == j:
                feats.add("self-image")
            elif s != (0, 0):
                feats.add("interacting-through-boundary")
                if s[0] and s[1]:
                    feats.add("interacting-through-corner")
            key = (min(i, j), max(i, j))
            shifts_of.setdefault(key, set()).add(s if i <= j else (-s[0], -s[1]))
    for key, ss in shifts_of.items():
        if key[0] != key[1] and len(ss) >= 2:
            feats.add("pair-through-2-images" if (0, 0) not in ss else "pair-direct-and-image")
        if key[0] != key[1] and len(ss) >= 3:
            feats.add("pair-3+-images")
    return {"knife": knife, "branches": branches, "reports": reports, "pairs": pairs,
            "features": feats, "energy": sum(r.energy for r in reports)}


# ============================================================================================
# scene generators
# ============================================================================================

def box_dict(lo_, hi_, per):
    return {"lo": [float(lo_[0]), float(lo_[1])], "hi": [float(hi_[0]), float(hi_[1])],
            "periodic": [bool(per[0]), bool(per[1])]}


def _wrap_scene_centers(scene):
    """Put every centre into [lo, hi) on the periodic axes (rounded to SIG digits)."""
    box = Box(scene)
    for b in scene["bodies"]:
        for a in (0, 1):
            if box.per[a]:
                x = b["center"][a]
                while x < box.lo[a]:
                    x += box.prd[a]
                while x >= box.hi[a]:
                    x -= box.prd[a]
                x = rnd(x)
                if x >= box.hi[a]:
                    x = rnd(x - box.prd[a])
                if x < box.lo[a]:
                    x = box.lo[a]
                b["center"][a] = x


def _extent(body):
    """Space-frame half extents of the core (x, y) around the centre."""
    if len(body["vertices"]) == 1:
        return 0.0, 0.0
    d = lo.space_vertices(body)
    return max(abs(x) for x, _ in d), max(abs(y) for _, y in d)


def _ok(rep, min_rel_R=-0.8):
    if rep["knife"]:
        return False
    if any(r.min_rel_R < min_rel_R for r in rep["reports"]):
        return False
    return True


def _far_L(scene, idx):
    """A box length along idx large enough that no body meets its own image."""
    rc = float(scene["params"]["cutoff"])
    return max(2.0 * lo.body_radius(b) for b in scene["bodies"]) + rc + 0.5


def move_through(sc, rng, mode, ppf, extra=(0.5, 4.0)):
    """Give the open two-body scene `sc` a box whose boundary passes between its bodies
    (mode "x", "y" or "corner"; ppf "pp" or "pf" = y not periodic), with lengths that leave
    no second image of the pair and no self-image, and wrap the centres into it (in place)."""
    if ppf == "pf" and mode != "x":
        raise ValueError("p f boxes have no y boundary")
    A, B = sc["bodies"][0], sc["bodies"][-1]
    reach = lo.body_radius(A) + lo.body_radius(B) + float(sc["params"]["cutoff"])
    d = [B["center"][0] - A["center"][0], B["center"][1] - A["center"][1]]
    lo_, hi_ = [0.0, 0.0], [0.0, 0.0]
    for a in (0, 1):
        crossing = (mode == "corner") or (mode == "x" and a == 0) or (mode == "y" and a == 1)
        m = min(A["center"][a], B["center"][a])
        M = max(A["center"][a], B["center"][a])
        L = rnd(max(reach + abs(d[a]), _far_L(sc, a)) + rng.uniform(*extra))
        if crossing and M - m > 1e-3:
            cut = rng.uniform(m + 0.1 * (M - m), M - 0.1 * (M - m))   # boundary between
            hi_[a] = rnd(cut)
            lo_[a] = rnd(hi_[a] - L)
        else:
            lo_[a] = rnd(m - rng.uniform(0.3, 0.7) * (L - (M - m)))
            hi_[a] = rnd(lo_[a] + L)
    sc["box"] = box_dict(lo_, hi_, (True, ppf == "pp"))
    _wrap_scene_centers(sc)
    return sc


def through_boundary(rng, placement, regime, picker, mode, ppf, max_tries=400):
    """A two-body scene of gen_scenes.gen_two_body moved so that the pair meets through the
    box boundary: mode "x", "y" or "corner"; ppf = "pp" or "pf" (y not periodic)."""
    for _ in range(max_tries):
        sc, _ = gs.gen_two_body(rng, placement, regime, picker)
        skipped = not gs.classify_scene(sc)["reports"]   # skip rule (e.g. disks past cutoff)
        move_through(sc, rng, mode, ppf)
        rep = classify_periodic(sc)
        if not _ok(rep):
            continue
        if skipped:
            # beyond reach through the boundary, but in LAMMPS's neighbour list
            full = lammps_pairs(sc, reach_only=False)
            if rep["pairs"] or not any(p["shift"] != (0, 0) and p["i"] != p["j"] and
                                       (mode != "corner" or all(p["shift"])) for p in full):
                continue
            return sc, rep
        if "through-boundary" not in rep["features"]:
            continue
        if mode == "corner" and "through-corner" not in rep["features"]:
            continue
        if len(rep["pairs"]) != 1:
            continue
        return sc, rep
    raise RuntimeError("through_boundary %s/%s %s failed" % (placement, regime, mode))


def _rand_body(rng, fam, rr_range=(0.05, 0.4), size=None):
    v = gs.make_shape(rng, fam, size)
    b = gs.random_body(rng, v, (0.0, 0.0), rng.uniform(-math.pi, math.pi),
                       rr=rng.uniform(*rr_range))
    return b


def _params(rng, regime=None):
    p = gs.random_params(rng, regime)
    if p["cutoff"] == 0.0 and rng.random() < 0.5:
        p["cutoff"] = rnd(rng.uniform(0.05, 0.4))
    return p


def two_images(rng, ppf, picker, max_tries=3000):
    """Body B between two images of body A along x (A meets B directly and through the
    boundary, or B meets two ghost images of A at once); ppf "pp" or "pf"."""
    for _ in range(max_tries):
        params = _params(rng)
        rc = params["cutoff"]
        fa, fb = picker.pick(), rng.choice(gs.SHAPE_FAMILIES + ["disk"])
        A, B = _rand_body(rng, fa), _rand_body(rng, fb)
        ra, rb = lo.body_radius(A), lo.body_radius(B)
        exa, _ = _extent(A)
        exb, _ = _extent(B)
        cd = float(A["rounded_radius"]) + float(B["rounded_radius"])
        # gaps on both sides between the cores' x extents (overlap .. cohesive)
        g1 = rng.uniform(-0.4 * cd, cd + 0.9 * rc)
        g2 = rng.uniform(-0.4 * cd, cd + 0.9 * rc)
        L = exa + exb + g1 + exa + exb + g2
        if L < 2.0 * ra + rc + 0.2:           # A would meet its own image: not this case
            continue
        x0 = rng.uniform(0.0, L)
        A["center"] = [x0, rng.uniform(-1, 1)]
        B["center"] = [x0 + exa + exb + g1, A["center"][1] + rng.uniform(-0.6, 0.6) * (ra + rb)]
        bodies = [A, B] if rng.random() < 0.5 else [B, A]
        sc = gs.scene_of(params, bodies, gs.random_pair_coeff(rng))
        ylo = -rng.uniform(3, 6)
        Ly = max(_far_L(sc, 1), 2 * (ra + rb) + rc) + rng.uniform(1.0, 3.0)
        sc["box"] = box_dict((0.0, rnd(ylo)), (rnd(L), rnd(ylo + Ly)), (True, ppf == "pp"))
        _wrap_scene_centers(sc)
        rep = classify_periodic(sc)
        if not _ok(rep):
            continue
        if not ({"pair-through-2-images", "pair-direct-and-image"} & rep["features"]):
            continue
        return sc, rep
    raise RuntimeError("two_images failed")


def self_image(rng, ppf, picker, with_other, max_tries=3000):
    """A body meeting its own image along x (pp: sometimes along y and the diagonal too),
    optionally with a second body."""
    for _ in range(max_tries):
        params = _params(rng)
        rc = params["cutoff"]
        fam = picker.pick()
        A = _rand_body(rng, fam, rr_range=(0.05, 0.3))
        ex, ey = _extent(A)
        rr = float(A["rounded_radius"])
        gx = rng.uniform(-0.3 * 2 * rr, 2 * rr + 0.9 * rc)
        Lx = 2 * ex + gx
        if Lx <= 0.3:
            continue
        both = ppf == "pp" and rng.random() < 0.5
        gy = rng.uniform(-0.3 * 2 * rr, 2 * rr + 0.9 * rc)
        Ly = 2 * ey + gy if both else 2 * lo.body_radius(A) + rc + rng.uniform(0.5, 3.0)
        bodies = [A]
        if with_other:
            B = _rand_body(rng, rng.choice(gs.SHAPE_FAMILIES + ["disk"]), rr_range=(0.05, 0.3))
            rb = lo.body_radius(B)
            if not both:
                B["center"] = [rng.uniform(0, Lx), rng.choice([-1, 1]) * (lo.body_radius(A) + rb
                                                                         + rng.uniform(-0.3, 0.1))]
                Ly = max(Ly, 2 * (lo.body_radius(A) + rb) + rc + 1.0,
                         2 * rb + rc + 0.5)
            else:
                continue
            bodies = [A, B] if rng.random() < 0.5 else [B, A]
        A["center"] = [rng.uniform(0, Lx), 0.0]
        sc = gs.scene_of(params, bodies, gs.random_pair_coeff(rng))
        y0 = rng.uniform(-0.5, 0.5) * Ly
        sc["box"] = box_dict((0.0, rnd(y0 - 0.5 * Ly)), (rnd(Lx), rnd(y0 + 0.5 * Ly)),
                             (True, ppf == "pp"))
        if not both and ppf == "pp" and any(2 * lo.body_radius(b) + rc >= Ly for b in bodies):
            continue
        _wrap_scene_centers(sc)
        rep = classify_periodic(sc)
        if not _ok(rep, min_rel_R=-0.6):
            continue
        if "self-image" not in rep["features"]:
            continue
        if with_other and not any(p["n_inter"] and p["i"] != p["j"] for p in rep["pairs"]):
            continue
        return sc, rep
    raise RuntimeError("self_image failed")


def periodic_many_body(rng, side, spacing, ppf, params=None, families=None, max_tries=400,
                       rr_range=(0.05, 0.3), size_range=(0.3, 0.65), jitter=0.2,
                       velocity_scale=1.0, drift=(0.0, 0.0), min_rel_R=-0.8, holes=0):
    """A jittered side x side grid tiling a periodic box (side*spacing per periodic axis;
    p f: open in y); each body is redrawn until its pairs (images included) are clean."""
    if params is None:
        params = _params(rng)
        if params["cutoff"] == 0.0:
            params["cutoff"] = rnd(rng.uniform(0.05, 0.3))
    families = families or ["disk"] + gs.SHAPE_FAMILIES
    L = rnd(side * spacing)
    x0 = rnd(rng.uniform(-5, 5))
    y0 = rnd(rng.uniform(-5, 5))
    Ly = L if ppf == "pp" else rnd(side * spacing + 20.0)
    box = box_dict((x0, y0), (rnd(x0 + L), rnd(y0 + Ly)), (True, ppf == "pp"))
    sites = [(x0 + (k % side + 0.5) * spacing, y0 + (k // side + 0.5) * spacing)
             for k in range(side * side)]
    if holes:
        for k in sorted(rng.sample(range(len(sites)), holes), reverse=True):
            del sites[k]
    bodies = []
    for k, site in enumerate(sites):
        for _ in range(max_tries):
            fam = rng.choice(families)
            verts = gs.make_shape(rng, fam, rng.uniform(*size_range))
            c = (site[0] + rng.uniform(-jitter, jitter) * spacing,
                 site[1] + rng.uniform(-jitter, jitter) * spacing)
            b = gs.random_body(rng, verts, c, rng.uniform(-math.pi, math.pi),
                               rr=rng.uniform(*rr_range))
            b["velocity"] = [rnd(drift[0] + velocity_scale * rng.uniform(-1, 1)),
                             rnd(drift[1] + velocity_scale * rng.uniform(-1, 1))]
            b["omega"] = rnd(rng.uniform(-2, 2))
            trial = gs.scene_of(params, bodies + [b])
            trial["box"] = box
            _wrap_scene_centers(trial)
            rep = classify_periodic(trial, only=len(bodies))
            if not _ok(rep, min_rel_R):
                continue
            bodies = trial["bodies"]
            break
        else:
            raise RuntimeError("could not place body %d" % k)
    sc = gs.scene_of(params, bodies)
    sc["box"] = box
    return sc


def input_outside(rng, picker):
    """A through-boundary scene whose centres are given outside the box (up to 2.5 periods):
    checks the input wrap (read_data remap)."""
    sc, _ = through_boundary(rng, rng.choice(["vertex-edge", "parallel-edges", "vertex-vertex"]),
                             rng.choice(["overlap", "contact", "cohesive"]), picker,
                             rng.choice(["x", "corner"]), "pp")
    box = Box(sc)
    for b in sc["bodies"]:
        for a in (0, 1):
            k = rng.choice([-2, -1, 1, 2])
            b["center"][a] = rnd(b["center"][a] + k * box.prd[a])
    rep = classify_periodic(sc)
    return sc, rep


def trajectory_scene(rng, kind):
    """Periodic run scenes.

    "gas": 30 rounded squares of data.squares (side 4, rounded radius 0.25, in.squares
    parameters), a jittered 6 x 6 grid with 6 holes in a 36 x 36 p p box, thermal velocities
    plus a drift (bodies cross both boundaries), 1500 steps of dt 2e-3.
    "cluster": a cohesive cluster of 25 mixed bodies drifting diagonally across the corner of
    a small p p box (it meets its own images), 1200 steps of dt 1e-3."""
    if kind == "gas":
        params = dict(SQUARES_PARAMS)
        side, spacing = 6, 6.0
        L = side * spacing
        x0, y0 = -L / 2.0, -L / 2.0
        sites = [(x0 + (k % side + 0.5) * spacing, y0 + (k // side + 0.5) * spacing)
                 for k in range(side * side)]
        for k in sorted(rng.sample(range(len(sites)), 6), reverse=True):
            del sites[k]
        box = box_dict((x0, y0), (x0 + L, y0 + L), (True, True))
        bodies = []
        for site in sites:
            for _ in range(400):
                th = rng.uniform(-math.pi, math.pi)
                c = (site[0] + rng.uniform(-0.3, 0.3), site[1] + rng.uniform(-0.3, 0.3))
                b = {"center": [rnd(c[0]), rnd(c[1])], "theta": rnd(th), "vertices": SQ4,
                     "rounded_radius": 0.25, "mass": 1.0,
                     "velocity": [rnd(4.0 + rng.gauss(0.0, 0.7)), rnd(2.5 + rng.gauss(0.0, 0.7))],
                     "omega": rnd(rng.gauss(0.0, 0.4)), "izz": 2.67}
                trial = gs.scene_of(params, bodies + [b])
                trial["box"] = box
                _wrap_scene_centers(trial)
                if _ok(classify_periodic(trial, only=len(bodies)), -0.2):
                    bodies = trial["bodies"]
                    break
            else:
                raise RuntimeError("gas placement failed")
        sc = gs.scene_of(params, bodies, steps=1500, dt=2e-3, snapshot_every=50)
        sc["box"] = box
        return sc
    if kind == "cluster":
        params = {"c_n": rnd(rng.uniform(0.3, 1.0)), "c_t": rnd(rng.uniform(0.1, 0.5)),
                  "mu": rnd(rng.uniform(0.1, 0.4)), "delta_ua": 0.5,
                  "cutoff": rnd(rng.uniform(0.08, 0.15)), "k_n": 1000.0,
                  "k_na": rnd(rng.uniform(4, 8))}
        fams = ["disk"] + gs.SHAPE_FAMILIES
        # 5 x 5 cluster of spacing 1.05 centred on the corner of a 6.3 x 6.3 box: the cluster
        # is split over the four corners and meets its own images across the gap
        side, sp = 5, 1.05
        L = 6.3
        box = box_dict((0.0, 0.0), (L, L), (True, True))
        bodies = []
        for k in range(side * side):
            site = ((k % side - 0.5 * (side - 1)) * sp, (k // side - 0.5 * (side - 1)) * sp)
            for _ in range(400):
                fam = rng.choice(fams)
                verts = gs.make_shape(rng, fam, rng.uniform(0.3, 0.45))
                c = (site[0] + rng.uniform(-0.06, 0.06), site[1] + rng.uniform(-0.06, 0.06))
                b = gs.random_body(rng, verts, c, rng.uniform(-math.pi, math.pi),
                                   rr=rng.uniform(0.1, 0.2))
                # drift across the corner plus a slow spin of the cluster and some noise
                b["velocity"] = [rnd(1.5 - 0.3 * c[1] + rng.uniform(-0.15, 0.15)),
                                 rnd(1.0 + 0.3 * c[0] + rng.uniform(-0.15, 0.15))]
                b["omega"] = rnd(rng.uniform(-1.0, 1.0))
                b["type"] = 1
                trial = gs.scene_of(params, bodies + [b])
                trial["box"] = box
                _wrap_scene_centers(trial)
                if _ok(classify_periodic(trial, only=len(bodies)), -0.2):
                    bodies = trial["bodies"]
                    break
            else:
                raise RuntimeError("cluster placement failed")
        sc = gs.scene_of(params, bodies, steps=1200, dt=1e-3, snapshot_every=50)
        sc["box"] = box
        return sc
    raise ValueError(kind)


def small_run_scene(rng):
    """A small periodic run scene for the live trajectory check: 6-12 bodies on a periodic
    grid (p p, or p f), drifting, 1000 steps."""
    ppf = "pp" if rng.random() < 0.6 else "pf"
    side = 3 if rng.random() < 0.5 else 4
    params = _params(rng)
    params["k_n"] = rnd(rng.uniform(200.0, 1000.0))
    params["k_na"] = rnd(rng.uniform(0.0, 5.0))
    if params["cutoff"] == 0.0:
        params["cutoff"] = rnd(rng.uniform(0.05, 0.2))
    sc = periodic_many_body(rng, side, rng.uniform(1.05, 1.3), ppf, params=params,
                            rr_range=(0.1, 0.25), size_range=(0.3, 0.5), jitter=0.08,
                            velocity_scale=0.3, drift=(rng.uniform(-1, 1), rng.uniform(-1, 1)),
                            min_rel_R=-0.2, holes=rng.randint(0, side))
    sc.update({"steps": 1000, "dt": 1e-3, "snapshot_every": 50})
    return sc


def state_scene(scene, snap):
    """The scene at a run snapshot (centres as reported, i.e. wrapped)."""
    return gs.state_scene(scene, snap)


def squares_12(rng, want, nbodies=None, max_tries=20000):
    """Rounded squares of data.squares (side 4, rounded radius 0.25, reach 6.66) with the
    in.squares parameters in the 12 x 12 p p box of data.squares, placed at random until the
    classifier finds the feature `want` (e.g. "pair-direct-and-image",
    "interacting-through-corner")."""
    box = box_dict((-6.0, -6.0), (6.0, 6.0), (True, True))
    for _ in range(max_tries):
        n = nbodies or rng.randint(2, 3)
        bodies = []
        for _ in range(n):
            bodies.append({"center": [rnd(rng.uniform(-6, 6)), rnd(rng.uniform(-6, 6))],
                           "theta": rnd(rng.uniform(-math.pi, math.pi)), "vertices": SQ4,
                           "rounded_radius": 0.25, "mass": 1.0, "izz": 2.67,
                           "velocity": [rnd(rng.uniform(-1, 1)), rnd(rng.uniform(-1, 1))],
                           "omega": rnd(rng.uniform(-1, 1))})
        sc = gs.scene_of(dict(SQUARES_PARAMS), bodies)
        sc["box"] = box
        _wrap_scene_centers(sc)
        rep = classify_periodic(sc)
        if want in rep["features"] and _ok(rep, -0.5):
            return sc, rep
    raise RuntimeError("squares_12 %s failed" % want)
