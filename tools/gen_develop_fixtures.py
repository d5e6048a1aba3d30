#!/usr/bin/env python3
"""Generate the LAMMPS-develop parity fixtures of rapier-dem ("model": "lammps-develop").

    python3 tools/gen_develop_fixtures.py --seed 20260722 --out tests/fixtures/lammps-develop
    python3 tools/gen_develop_fixtures.py --seed 20260722 --out DIR --only sequences
    python3 tools/gen_develop_fixtures.py --table [--out DIR]      # coverage table of DIR

Writes two_body.json, many_body.json, sequences/*.json, trajectories/*.json and
manifest.json.  Every expected value is the output of the LAMMPS-develop oracle
(shared/oracles/lammps-develop, run through tools/develop_oracle.py from the directory it
was built in); scenes come from tools/gen_scenes.py's shape and parameter helpers and are
placed here for the branches of the develop law; tools/develop_law.py (a Python model of
that law) labels the branches and rejects knife-edge states, and its energy and forces are
checked against the oracle for every two-body and many-body case.  Deterministic: the same
seed gives byte-identical files.  Never edit the outputs by hand: regenerate them.
"""

import argparse
import collections
import json
import math
import os
import random
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import develop_law as dl  # noqa: E402
import develop_oracle as do  # noqa: E402
import gen_scenes as gs  # noqa: E402

MODEL = "lammps-develop"
KINDS = ["disk", "rod", "triangle", "square", "pentagon", "hexagon", "irregular"]
NONDISK = KINDS[1:]
POLYGONS = KINDS[2:]
MODEL_TOL = 1e-12          # the Python model must reproduce the oracle to this (relative)
SIG = 12                   # significant digits of generated inputs
rnd = gs.rnd


def log(*a):
    print(*a, file=sys.stderr, flush=True)


# ============================================================================================
# output
# ============================================================================================

def dumps(obj, depth, indent=0, compact=False):
    """JSON with the first `depth` levels of containers expanded, the rest on one line."""
    if depth <= 0 or not isinstance(obj, (dict, list)) or not obj:
        return json.dumps(obj, separators=(",", ":") if compact else (", ", ": "))
    pad = " " * (indent + 1)
    if isinstance(obj, dict):
        items = [pad + json.dumps(k) + ": " + dumps(v, depth - 1, indent + 1, compact)
                 for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + " " * indent + "}"
    return ("[\n" + ",\n".join(pad + dumps(v, depth - 1, indent + 1, compact) for v in obj) +
            "\n" + " " * indent + "]")


def write(path, obj, depth, compact=False):
    d = os.path.dirname(path)
    if d:
        os.makedirs(d, exist_ok=True)
    with open(path, "w") as fh:
        fh.write(dumps(obj, depth, compact=compact) + "\n")
    log("wrote %s (%.0f KB)" % (path, os.path.getsize(path) / 1024.0))


def all_finite(obj):
    if isinstance(obj, float):
        return math.isfinite(obj)
    if isinstance(obj, dict):
        return all(all_finite(v) for v in obj.values())
    if isinstance(obj, list):
        return all(all_finite(v) for v in obj)
    return obj is not None


class Stats:
    """Bookkeeping of one generator run (all deterministic)."""

    def __init__(self):
        self.redraws = collections.Counter()       # reason -> count
        self.model_checked = 0
        self.model_max = [0.0, 0.0, 0.0]           # forces, torques, pe
        self.model_failed = []
        self.energy_checked = 0
        self.energy_max = 0.0
        self.oracle_errors = collections.Counter()

    def model_check(self, scene, ref, what):
        out = dl.evaluate(scene)
        e = dl.compare_to(out, ref)
        self.model_checked += 1
        self.model_max = [max(a, b) for a, b in zip(self.model_max, e)]
        if max(e) > MODEL_TOL:
            self.model_failed.append(what)
            log("  MODEL MISMATCH %s: %s" % (what, e))
        return out

    def energy_check(self, scene, pe, what):
        """pe only (frames of sequences and trajectories: history does not change pe)."""
        out = dl.evaluate(scene)
        rel = abs(out.pe - pe) / max(1.0, abs(pe))
        self.energy_checked += 1
        self.energy_max = max(self.energy_max, rel)
        if rel > MODEL_TOL:
            self.model_failed.append(what + " (energy)")
            log("  ENERGY MISMATCH %s: model %r, oracle %r" % (what, out.pe, pe))
        return out


# ============================================================================================
# scene pieces
# ============================================================================================

def scene_of(params, bodies, pair_coeff=(), history=None, **extra):
    s = {"model": MODEL, "params": params, "pair_coeff": list(pair_coeff), "bodies": bodies}
    if history is not None:
        s["history"] = history
    s.update(extra)
    return s


def random_history(rng, k_n):
    """None (no history keyword), {} (default k_t = 2/7 k_n) or {"k_t": K}."""
    u = rng.random()
    if u < 0.4:
        return None
    if u < 0.7:
        return {}
    return {"k_t": rnd(k_n * rng.uniform(0.1, 1.0))}


def random_pair_coeff(rng, history):
    pcs = gs.random_pair_coeff(rng)
    if history is not None:
        for e in pcs:
            if rng.random() < 0.5:
                e["k_t"] = rnd(e["k_n"] * rng.uniform(0.1, 1.0))
    return pcs


def facets(scene):
    p = scene["params"]
    f = ["damping-on" if (p["c_n"] > 0 or p["c_t"] > 0) else "damping-off",
         "friction-on" if p["mu"] > 0 else "friction-off",
         "delta_ua-0.5" if p["delta_ua"] == 0.5 else ("delta_ua-1" if p["delta_ua"] == 1.0
                                                      else "delta_ua-other"),
         "cutoff-0" if p["cutoff"] == 0 else "cutoff>0"]
    h = scene.get("history")
    f.append("history-off" if h is None else ("history-k_t" if "k_t" in h else "history-default"))
    pcs = scene.get("pair_coeff", [])
    if pcs:
        f.append("pair_coeff-override")
        types = set(int(b.get("type", 1)) for b in scene["bodies"])
        if any(sorted(e["types"]) == sorted(types) if len(types) == 2 else
               e["types"] == [min(types)] * 2 for e in pcs):
            f.append("pair_coeff-applies")
    if any("k_t" in e for e in pcs):
        f.append("pair_coeff-k_t")
    if any("izz" in b for b in scene["bodies"]):
        f.append("explicit-izz")
    if any(len(b["vertices"]) >= 3 and gs._signed_area2(b["vertices"]) < 0
           for b in scene["bodies"]):
        f.append("clockwise-polygon")
    if any(b.get("fixed") for b in scene["bodies"]):
        f.append("fixed-body")
    return f


def shape(rng, kind, size=None):
    if kind == "disk":
        return [[0.0, 0.0]]
    return gs.make_shape(rng, kind, size)


def body(rng, verts, center, theta, rr):
    b = gs.random_body(rng, verts, center, theta, rr=rr)
    return b


def vertex_dir(verts, k):
    return gs.vertex_dir(verts, k)


def inradius(verts):
    """Distance from the body-frame origin to the nearest edge line (polygons)."""
    nr = gs.edge_normals(verts)
    return min(abs(nr[k][0] * verts[k][0] + nr[k][1] * verts[k][1]) for k in range(len(verts)))


def _space(verts, th, c):
    return [(c[0] + x, c[1] + y) for x, y in (gs._rot(v, th) for v in verts)]


def _orient_vertex(verts, kb, direction, jitter):
    """theta of a body whose vertex kb points along `direction` (+ jitter)."""
    if len(verts) == 1:
        return 0.0
    db, _ = vertex_dir(verts, kb)
    return gs._angle(direction) + jitter - gs._angle(db)


# ============================================================================================
# two-body placements
# ============================================================================================
# Every placement returns (params, bodyA, bodyB, order_fixed) or raises Redraw.

class Redraw(Exception):
    pass


def _gap(rng, regime, rmin, cd, rc):
    if regime == "contact":       # 0 < R < EPS*rmin (touch without overlap)
        return rng.uniform(0.05, 0.95) * dl.EPSILON * rmin
    return gs._gap(rng, regime, rmin, cd, rc)


def _rr(rng, lo=0.05, hi=0.5):
    return rnd(rng.uniform(lo, hi))


def place(rng, placement, regime, kA, kB):
    params = gs.random_params(rng, regime)
    rc = params["cutoff"]
    long_faces = placement in ("parallel-ja", "parallel-edges", "mixed")
    sizeA = rng.uniform(1.0, 2.0) if placement == "parallel-ja" else None
    sizeB = rng.uniform(1.0, 2.0) if long_faces else None
    if placement == "multi-contact":
        sizeA = rng.uniform(0.2, 0.5)
        sizeB = rng.uniform(1.0, 2.0)
    if placement == "parallel-ja":
        params["delta_ua"] = rnd(rng.uniform(0.1, 0.45)) if rng.random() < 0.6 else 0.5
    vA, vB = shape(rng, kA, sizeA), shape(rng, kB, sizeB)
    rrA, rrB = _rr(rng), _rr(rng)
    if placement == "multi-contact":
        rrA, rrB = _rr(rng, 0.3, 0.6), _rr(rng, 0.3, 0.6)
    cd, rmin = rrA + rrB, min(rrA, rrB)
    cA = (rng.uniform(-3, 3), rng.uniform(-3, 3))
    thA = rng.uniform(-math.pi, math.pi)
    pA = _space(vA, thA, cA)
    order_fixed = False
    if placement == "skip":
        thB = rng.uniform(-math.pi, math.pi)
        rA = max(math.hypot(*v) for v in vA) + rrA if len(vA) > 1 else rrA
        rB = max(math.hypot(*v) for v in vB) + rrB if len(vB) > 1 else rrB
        dist = (rA + rB + rc) * (1.0 + 10.0 ** rng.uniform(-5, -1.5))
        a = rng.uniform(-math.pi, math.pi)
        cB = (cA[0] + dist * math.cos(a), cA[1] + dist * math.sin(a))
    elif placement == "disk-disk":
        R = _gap(rng, regime, rmin, cd, rc)
        a = rng.uniform(-math.pi, math.pi)
        cB = (cA[0] + (cd + R) * math.cos(a), cA[1] + (cd + R) * math.sin(a))
        thB = rng.uniform(-math.pi, math.pi)
    elif placement in ("vertex-vertex", "disk-vertex"):
        # A's vertex ka and B's vertex kb point at each other, within both normal cones
        R = _gap(rng, regime, rmin, cd, rc)
        ka = rng.randrange(len(vA))
        da, halfA = vertex_dir(vA, ka)
        n = gs._rot(da, thA + rng.uniform(-0.6, 0.6) * halfA)
        pb = (pA[ka][0] + n[0] * (cd + R), pA[ka][1] + n[1] * (cd + R))
        kb = rng.randrange(len(vB))
        _, halfB = vertex_dir(vB, kb)
        thB = (_orient_vertex(vB, kb, (-n[0], -n[1]), rng.uniform(-0.6, 0.6) * min(halfB, 1.2))
               if len(vB) > 1 else rng.uniform(-math.pi, math.pi))
        vb = gs._rot(vB[kb], thB)
        cB = (pb[0] - vb[0], pb[1] - vb[1])
    elif placement == "vertex-vertex-rejected":
        # B's vertex b faces A's edge e near its end a (b projects into e), and points at a:
        # a's nearest feature of B is b, but b's nearest feature of A is the edge e, so the
        # vertex-vertex term of a is rejected (A first) and b's vertex-edge term counts
        R = _gap(rng, regime, rmin, cd, rc)
        edges = gs.edges_of(vA)
        ea = rng.randrange(len(edges))
        e0, e1 = edges[ea]
        if rng.random() < 0.5:
            e0, e1 = e1, e0
        nA = gs._rot(gs.edge_normal(vA, ea, rng), thA)
        L = math.hypot(pA[e1][0] - pA[e0][0], pA[e1][1] - pA[e0][1])
        t = 1.0 - rng.uniform(0.02, 0.25) * min(1.0, 2.0 * (cd + max(R, 0.0)) / L)
        P = (pA[e0][0] + t * (pA[e1][0] - pA[e0][0]), pA[e0][1] + t * (pA[e1][1] - pA[e0][1]))
        pb = (P[0] + nA[0] * (cd + R), P[1] + nA[1] * (cd + R))
        a = pA[e1]
        to_a = gs._unit((a[0] - pb[0], a[1] - pb[1]))
        kb = rng.randrange(len(vB))
        _, halfB = vertex_dir(vB, kb)
        thB = _orient_vertex(vB, kb, to_a, rng.uniform(-0.5, 0.5) * min(halfB, 1.2))
        vb = gs._rot(vB[kb], thB)
        cB = (pb[0] - vb[0], pb[1] - vb[1])
        order_fixed = True
    elif placement in ("vertex-edge", "disk-edge", "inside-core"):
        # B's vertex kb against the interior of A's edge ea (inside-core: pushed through it)
        if placement == "inside-core":
            depth = rng.uniform(0.03, 0.3) * inradius(vA)
            R = -cd - depth
        else:
            R = _gap(rng, regime, rmin, cd, rc)
        edges = gs.edges_of(vA)
        ea = rng.randrange(len(edges))
        e0, e1 = edges[ea]
        nA = gs._rot(gs.edge_normal(vA, ea, rng), thA)
        t0 = rng.uniform(0.15, 0.85)
        P = (pA[e0][0] + t0 * (pA[e1][0] - pA[e0][0]), pA[e0][1] + t0 * (pA[e1][1] - pA[e0][1]))
        pb = (P[0] + nA[0] * (cd + R), P[1] + nA[1] * (cd + R))
        kb = rng.randrange(len(vB))
        _, halfB = vertex_dir(vB, kb)
        jit = rng.uniform(-0.7, 0.7) * (min(halfB, 1.3) if len(vB) > 2 else 1.2)
        thB = (_orient_vertex(vB, kb, (-nA[0], -nA[1]), jit) if len(vB) > 1
               else rng.uniform(-3, 3))
        vb = gs._rot(vB[kb], thB)
        cB = (pb[0] - vb[0], pb[1] - vb[1])
    elif placement in ("parallel-edges", "parallel-ja", "multi-contact", "mixed"):
        # an edge of B facing an edge of A, (nearly) anti-parallel
        R = _gap(rng, regime, rmin, cd, rc)
        if placement == "multi-contact":
            R = -rng.uniform(0.5, 0.95) * cd
        edges = gs.edges_of(vA)
        ea = rng.randrange(len(edges))
        e0, e1 = edges[ea]
        nbody = gs.edge_normal(vA, ea, rng)
        if rng.random() < 0.4:
            # A's edge axis-aligned in space
            thA = rng.choice([0.5, 1.0, 1.5, 2.0]) * math.pi - gs._angle(nbody)
            pA = _space(vA, thA, cA)
        nA = gs._rot(nbody, thA)
        fb = gs.edges_of(vB)
        eb = rng.randrange(len(fb))
        f0, f1 = fb[eb]
        nB = gs.edge_normal(vB, eb, rng)
        if placement == "mixed":
            tilt = rng.choice([-1, 1]) * 10.0 ** rng.uniform(-2.5, -0.7)
        elif placement == "multi-contact":
            tilt = rng.choice([-1, 1]) * 10.0 ** rng.uniform(-4, -0.8)
        else:
            tilt = rng.choice([-1, 1]) * 10.0 ** rng.uniform(-5, -1.5)
        thB = gs._angle((-nA[0], -nA[1])) + tilt - gs._angle(nB)
        LA = math.hypot(pA[e1][0] - pA[e0][0], pA[e1][1] - pA[e0][1])
        tau = ((pA[e1][0] - pA[e0][0]) / LA, (pA[e1][1] - pA[e0][1]) / LA)
        s = rng.uniform(-0.4, 0.4) * LA
        MA = (0.5 * (pA[e0][0] + pA[e1][0]), 0.5 * (pA[e0][1] + pA[e1][1]))
        mb = gs._rot((0.5 * (vB[f0][0] + vB[f1][0]), 0.5 * (vB[f0][1] + vB[f1][1])), thB)
        MB = (MA[0] + s * tau[0] + nA[0] * (cd + R), MA[1] + s * tau[1] + nA[1] * (cd + R))
        cB = (MB[0] - mb[0], MB[1] - mb[1])
    else:
        raise ValueError(placement)
    bA = body(rng, vA, cA, thA, rrA)
    bB = body(rng, vB, cB, thB, rrB)
    return params, bA, bB, order_fixed


PLACEMENT_WANT = {
    "disk-disk": {"overlap": ["disk-disk-overlap"], "contact": ["disk-disk-touch"],
                  "cohesive": ["disk-disk-cohesive"], "past-cutoff": ["skip-rule"],
                  "cutoff-0": ["disk-disk"]},
    "disk-vertex": ["disk-vertex|vertex-disk"],
    "disk-edge": ["disk-edge"],
    "vertex-vertex": ["vertex-vertex"],
    "vertex-vertex-rejected": ["vertex-vertex-rejected-not-mutual", "vertex-edge"],
    "vertex-edge": ["vertex-edge"],
    "inside-core": ["inside-core"],
    "parallel-edges": ["contacts-2|cohesive-direct|beyond-cutoff"],
    "parallel-ja": ["two-applied-ja>1"],
    "multi-contact": ["contacts-3|contacts-4+"],
    "mixed": ["contact-and-cohesive-direct"],
    "skip": ["skip-rule"],
}
REGIME_WANT = {"overlap": "contact-overlap", "contact": "contact-touch",
               "cohesive": "cohesive-direct", "past-cutoff": "beyond-cutoff"}


def wanted(placement, regime, labels):
    w = PLACEMENT_WANT[placement]
    if isinstance(w, dict):
        w = w[regime]
    else:
        w = list(w)
        if regime in REGIME_WANT and placement not in ("skip", "inside-core", "parallel-ja",
                                                       "multi-contact", "mixed"):
            if regime == "past-cutoff":
                w = ["beyond-cutoff"]     # nothing interacts: no placement label
            else:
                w.append(REGIME_WANT[regime])
    return all(any(x in labels for x in alt.split("|")) for alt in w)


def kind_pairs(kinds_a, kinds_b):
    out = []
    for a in kinds_a:
        for b in kinds_b:
            if (b, a) not in out and (a, b) not in out:
                out.append((a, b))
    return out


def two_body_schedule():
    """[(placement, regime, kindA, kindB)]: every placement over its kind pairs and regimes."""
    regs5 = ["overlap", "contact", "cohesive", "past-cutoff", "cutoff-0"]
    nd_pairs = kind_pairs(NONDISK, NONDISK)                 # 21
    out = []

    def add(pl, regs, pairs, count):
        for k in range(count):
            a, b = pairs[k % len(pairs)]
            out.append((pl, regs[k % len(regs)], a, b))

    add("disk-disk", regs5, [("disk", "disk")], 30)
    add("disk-vertex", regs5, [(k, "disk") for k in NONDISK], 30)
    add("disk-edge", regs5, [(k, "disk") for k in NONDISK], 30)
    add("vertex-vertex", ["overlap", "contact", "cohesive", "cutoff-0", "overlap", "cohesive",
                          "past-cutoff"], nd_pairs, 42)
    add("vertex-vertex-rejected", ["overlap", "contact", "cohesive", "cutoff-0"], nd_pairs, 21)
    add("vertex-edge", regs5 + ["overlap", "cohesive"], nd_pairs, 42)
    add("inside-core", ["overlap"], kind_pairs(POLYGONS, KINDS), 28)
    add("parallel-edges", ["overlap", "contact", "overlap", "cohesive", "past-cutoff",
                           "cutoff-0", "contact"], nd_pairs, 42)
    add("parallel-ja", ["overlap", "contact", "overlap"], nd_pairs, 21)
    # the small body (A) lies face-on and deep in the long one (B); a rod is always B
    add("multi-contact", ["overlap"], [(b, a) if a == "rod" else (a, b) for a, b in nd_pairs
                                       if (a, b) != ("rod", "rod")], 20)
    add("mixed", ["cohesive"], nd_pairs, 21)
    add("skip", ["skip"], kind_pairs(KINDS, KINDS), 28)
    return out


def gen_two_body_case(rng, placement, regime, kA, kB, stats, max_tries=4000):
    """A knife-edge-free two-body scene reaching the branches of (placement, regime):
    (scene, evaluation, kinds in body order)."""
    for _ in range(max_tries):
        params, bA, bB, order_fixed = place(rng, placement, regime, kA, kB)
        history = random_history(rng, params["k_n"])
        bodies, kinds = [bA, bB], [kA, kB]
        if not order_fixed and rng.random() < 0.5:
            bodies, kinds = [bB, bA], [kB, kA]
        if rng.random() < 0.06:
            bodies[rng.randrange(2)]["fixed"] = True
        extra = {}
        if history is not None and rng.random() < 0.5:
            extra["dt"] = rnd(10.0 ** rng.uniform(-4, -2))
        sc = scene_of(params, bodies, random_pair_coeff(rng, history), history, **extra)
        ev = dl.evaluate(sc)
        if ev.touch:
            stats.redraws["vertex exactly on the other core"] += 1
            continue
        if ev.knife:
            stats.redraws["knife: " + ev.knife[0][2]] += 1
            continue
        if placement != "inside-core" and any(r.min_rel_R < -0.95 for r in ev.reports):
            stats.redraws["overlap deeper than the rounded radii"] += 1
            continue
        if not wanted(placement, regime, ev.labels):
            stats.redraws["branch not reached (%s)" % placement] += 1
            continue
        return sc, ev, kinds
    raise RuntimeError("could not place %s/%s %s-%s" % (placement, regime, kA, kB))


def pair_info(ev):
    """Contacts, applied contacts and j_a of the (only) evaluated pair."""
    if not ev.reports:
        return {"contacts": 0, "applied": 0, "j_a": 1.0}
    r = ev.reports[0]
    return {"contacts": len(r.contacts), "applied": len(r.applied), "j_a": r.j_a}


def gen_two_body_cases(seed, stats):
    rng = random.Random("%s-develop-two_body" % seed)
    cases = []
    for idx, (pl, reg, kA, kB) in enumerate(two_body_schedule()):
        while True:
            sc, ev, kinds = gen_two_body_case(rng, pl, reg, kA, kB, stats)
            st, exp, err = do.call("forces", sc)
            if st != 0 or not all_finite(exp):
                stats.oracle_errors["two-body exit %d: %s" % (st, err.strip()[:80])] += 1
                log("  oracle refused %s/%s: %d %s" % (pl, reg, st, err.strip()))
                continue
            break
        name = "tb%03d-%s-%s" % (idx, pl, reg)
        stats.model_check(sc, exp, name)
        info = pair_info(ev)
        cases.append({"name": name, "category": "%s/%s" % (pl, reg),
                      "shapes": "-".join(kinds), "branches": sorted(ev.labels),
                      "facets": facets(sc), "contacts": info["contacts"],
                      "applied": info["applied"], "j_a": info["j_a"],
                      "scene": sc, "expected": exp})
    return cases


# ============================================================================================
# many-body packings
# ============================================================================================

def gen_packing(rng, n, stats, params, history=None, spacing=1.1, families=None,
                rr_range=(0.05, 0.3), size_range=(0.3, 0.65), jitter=0.2, origin=(0.0, 0.0),
                base=(), velocity_scale=1.0, omega_scale=2.0, min_rel_R=-0.8, pair_coeff=(),
                cols=None, max_tries=600, explicit_izz=None):
    """Jittered-grid packing of n bodies after the bodies `base` (e.g. fixed walls); each new
    body is redrawn until none of its pairs is knife-edge (tools/develop_law.py)."""
    families = families or KINDS
    cols = cols or int(math.ceil(math.sqrt(n)))
    rows = int(math.ceil(n / float(cols)))
    bodies = [json.loads(json.dumps(b)) for b in base]
    ev = dl.evaluate(scene_of(params, bodies, pair_coeff, history))
    if ev.knife or ev.touch:
        raise RuntimeError("the base bodies are knife-edge: %s" % (ev.knife or ev.touch))
    for k in range(n):
        site = (origin[0] + (k % cols - 0.5 * (cols - 1)) * spacing,
                origin[1] + (k // cols - 0.5 * (rows - 1)) * spacing)
        for _ in range(max_tries):
            fam = rng.choice(families)
            verts = shape(rng, fam, rng.uniform(*size_range))
            c = (site[0] + rng.uniform(-jitter, jitter) * spacing,
                 site[1] + rng.uniform(-jitter, jitter) * spacing)
            b = gs.random_body(rng, verts, c, rng.uniform(-math.pi, math.pi),
                               rr=rng.uniform(*rr_range), explicit_izz=explicit_izz)
            b["velocity"] = [rnd(velocity_scale * rng.uniform(-1, 1)),
                             rnd(velocity_scale * rng.uniform(-1, 1))]
            b["omega"] = rnd(omega_scale * rng.uniform(-1, 1))
            trial = scene_of(params, bodies + [b], pair_coeff, history)
            ev = dl.evaluate(trial, only=len(bodies))
            if ev.touch or ev.knife:
                stats.redraws["many-body knife: " + (ev.knife[0][2] if ev.knife else "touch")] += 1
                continue
            if any(r.min_rel_R < min_rel_R for r in ev.reports):
                stats.redraws["many-body: overlap too deep"] += 1
                continue
            bodies.append(b)
            break
        else:
            raise RuntimeError("could not place body %d of %d" % (k, n))
    return bodies


MANY_BODY = [  # name, bodies, history, spacing, fixed walls
    ("many_20", 20, None, 0.95, False),
    ("many_20_history", 20, {}, 0.95, False),
    ("many_80", 80, None, 0.95, True),
    ("many_80_history", 80, "k_t", 0.95, True),
    ("many_200", 200, None, 1.0, False),
    ("many_200_history", 200, "k_t", 1.0, False),
]


def gen_many_body_cases(seed, stats):
    out = []
    for name, n, hist, spacing, walls in MANY_BODY:
        rng = random.Random("%s-develop-%s" % (seed, name))
        params = gs.random_params(rng)
        params["cutoff"] = rnd(rng.uniform(0.05, 0.3))
        params["mu"] = params["mu"] or rnd(rng.uniform(0.05, 0.6))
        params["c_n"] = params["c_n"] or rnd(rng.uniform(0.05, 1.5))
        params["delta_ua"] = rnd(rng.uniform(0.2, 0.6))
        history = None if hist is None else ({"k_t": rnd(params["k_n"] * 0.4)}
                                             if hist == "k_t" else {})
        pcs = random_pair_coeff(rng, history) or [
            {"types": [1, 2], "k_n": rnd(params["k_n"] * 1.5), "k_na": params["k_na"]}]
        base = []
        side = int(math.ceil(math.sqrt(n))) * spacing
        if walls:
            for k, (cx, cy, hw, hh) in enumerate(((0.0, -0.5 * side - 0.45, 0.5 * side + 1, 0.3),
                                                  (-0.5 * side - 0.45, 0.6, 0.3, 0.5 * side))):
                base.append({"center": [rnd(cx), rnd(cy)], "theta": 0.0,
                             "vertices": [[-hw, -hh], [hw, -hh], [hw, hh], [-hw, hh]],
                             "rounded_radius": 0.1, "mass": 10.0, "type": 2, "fixed": True})
        bodies = gen_packing(rng, n, stats, params, history, spacing=spacing, base=base,
                             pair_coeff=pcs)
        sc = scene_of(params, bodies, pcs, history)
        st, exp, err = do.call("forces", sc)
        if st != 0:
            raise RuntimeError("%s: oracle exit %d: %s" % (name, st, err))
        ev = stats.model_check(sc, exp, name)
        assert not ev.knife and not ev.touch, (ev.knife, ev.touch)
        inter = [r for r in ev.reports if r.n_inter]
        info = {"bodies": len(bodies), "fixed": sum(1 for b in bodies if b.get("fixed")),
                "interacting_pairs": len(inter),
                "contacts": sum(len(r.contacts) for r in inter),
                "pairs_with_two_applied": sum(1 for r in inter if len(r.applied) == 2),
                "pairs_with_ja>1": sum(1 for r in inter if r.j_a > 1.0)}
        log("  %s: %s" % (name, info))
        out.append({"name": name, "category": "many-body", "branches": sorted(ev.labels),
                    "facets": facets(sc), "info": info, "scene": sc, "expected": exp})
    return out


# ============================================================================================
# sequences (history carried across calls)
# ============================================================================================

def box(hw, hh):
    return [[-hw, -hh], [hw, -hh], [hw, hh], [-hw, hh]]


def floor_body(hw=6.0, hh=0.3, rr=0.1, x=0.0, y=0.0):
    return {"center": [x, y], "theta": 0.0, "vertices": box(hw, hh), "rounded_radius": rr,
            "mass": 10.0, "type": 2, "fixed": True}


def r12(x):
    """States are inputs: 10 significant digits keep them physically exact enough (overlaps
    are ~1e-3) and the files small."""
    return float("%.10g" % x)


def state_of(bodies_xy, fixed):
    """One sequence state from [(x, y, theta, vx, vy, omega)] (fixed bodies: centre, theta)."""
    st = []
    for (x, y, th, vx, vy, om), fx in zip(bodies_xy, fixed):
        e = {"center": [r12(x), r12(y)], "theta": r12(th)}
        if not fx:
            e["velocity"] = [r12(vx), r12(vy)]
            e["omega"] = r12(om)
        st.append(e)
    return st


def seq_block_sliding(rng, nstates=520):
    """Prescribed kinematics: a block pressed into a fixed floor (overlap and tilt
    oscillating), dragged right, back left, held still, then right again: the tangential
    spring loads, saturates at mu*F_n (sliding), unloads on reversal, holds while at rest."""
    k_n = rnd(rng.uniform(800, 1200))
    params = {"c_n": rnd(rng.uniform(0.5, 2.0)), "c_t": rnd(rng.uniform(0.2, 1.0)),
              "mu": rnd(rng.uniform(0.3, 0.6)), "delta_ua": rnd(rng.uniform(0.3, 0.45)),
              "cutoff": rnd(rng.uniform(0.02, 0.06)), "k_n": k_n,
              "k_na": rnd(rng.uniform(1.0, 5.0))}
    k_t = rnd(k_n * rng.uniform(0.15, 0.3))
    dt = 2e-3
    hw, hh, rr = rnd(rng.uniform(0.4, 0.6)), rnd(rng.uniform(0.2, 0.35)), 0.1
    blk = {"center": [0.0, 0.0], "theta": 0.0, "vertices": box(hw, hh), "rounded_radius": rr,
           "mass": 1.0, "type": 1}
    floor = floor_body()
    scene = scene_of(params, [floor, blk], [], {"k_t": k_t}, dt=dt)
    top = 0.3 + 0.1 + rr          # centre height of the block at R = 0 is top + hh
    d0, d1 = rng.uniform(0.006, 0.012), rng.uniform(0.001, 0.003)
    th_amp = rng.uniform(0.001, 0.004)
    T1, T2 = rng.uniform(0.4, 0.8), rng.uniform(0.3, 0.6)
    vmax = rng.uniform(0.15, 0.3)
    phases = [(0.0, vmax), (0.25, -vmax), (0.55, 0.0), (0.7, 0.5 * vmax)]

    def pose(t):
        delta = d0 + d1 * math.sin(2 * math.pi * t / T1)
        return top + hh - delta, th_amp * math.sin(2 * math.pi * t / T2)

    states, x, prev = [], -1.0, None
    for k in range(nstates):
        t = k * dt
        vx = [v for (f, v) in phases if f * nstates * dt <= t + 1e-12][-1] if k else 0.0
        if k:
            x += dt * vx
        y, th = pose(t)
        if prev is None:
            vy = om = 0.0
        else:
            vy, om = (y - prev[0]) / dt, (th - prev[1]) / dt
        prev = (y, th)
        states.append(state_of([(0.0, 0.0, 0.0, 0, 0, 0), (x, y, th, vx, vy, om)],
                               [True, False]))
    info = {"kind": "prescribed kinematics", "dt": dt, "k_t": k_t,
            "motion": "x velocity %s from the fractions %s of the sequence; overlap %.4g + "
                      "%.4g sin(2 pi t / %.3g); tilt %.3g sin(2 pi t / %.3g); velocities are "
                      "the differences of consecutive states over dt (half-step velocities)" % (
                          [rnd(v) for _, v in phases], [f for f, _ in phases], d0, d1, T1,
                          th_amp, T2)}
    return scene, states, info


def _run_states(scene, stats, what):
    """States of an oracle run (snapshot_every = 1): centres and thetas of every step, with
    half-step velocities (x(k) - x(k-1)) / dt, which the integrator used at step k."""
    run = do.run(dict(scene, snapshot_every=1))
    snaps = run["snapshots"]
    dt = scene["dt"]
    fixed = [bool(b.get("fixed")) for b in scene["bodies"]]
    states = []
    for k, s in enumerate(snaps):
        rows = []
        for i, b in enumerate(s["bodies"]):
            if k == 0:
                vx, vy = b["velocity"]
                om = b["omega"]
            else:
                p = snaps[k - 1]["bodies"][i]
                vx = (b["center"][0] - p["center"][0]) / dt
                vy = (b["center"][1] - p["center"][1]) / dt
                om = (b["theta"] - p["theta"]) / dt
            rows.append((b["center"][0], b["center"][1], b["theta"], vx, vy, om))
        states.append(state_of(rows, fixed))
    return states, snaps


def _settled_gap(m_g, k_n, k_na, cut, ncontacts=1):
    """Overlap delta > 0 where ncontacts * (k_n delta - k_na (cut + delta)) = m g."""
    return (m_g / ncontacts + k_na * cut) / (k_n - k_na)


def seq_disk_rolling(rng, nstates=520):
    """Oracle run: a disk launched along a fixed floor under tilted gravity, sliding with
    backspin mismatch until the tangential spring makes it roll without slipping."""
    k_n = rnd(rng.uniform(800, 1500))
    params = {"c_n": rnd(rng.uniform(0.5, 2.0)), "c_t": rnd(rng.uniform(0.2, 1.0)),
              "mu": rnd(rng.uniform(0.3, 0.6)), "delta_ua": 0.5,
              "cutoff": rnd(rng.uniform(0.02, 0.05)), "k_n": k_n, "k_na": rnd(rng.uniform(0, 3))}
    g = [rnd(rng.uniform(0.1, 0.3)), -1.0]
    r, m = rnd(rng.uniform(0.4, 0.6)), 1.0
    delta = _settled_gap(m, k_n, params["k_na"], params["cutoff"])
    y0 = 0.3 + 0.1 + r - delta
    disk = {"center": [-4.0, rnd(y0)], "theta": 0.0, "vertices": [[0.0, 0.0]],
            "rounded_radius": r, "mass": m, "velocity": [rnd(rng.uniform(0.4, 0.8)), 0.0],
            "omega": rnd(rng.uniform(-1.0, 0.5)), "type": 1}
    dt = 2e-3
    scene = scene_of(params, [floor_body(), disk], [], {"k_t": rnd(k_n * 2.0 / 7.0)}, dt=dt,
                     gravity=g, steps=nstates - 1)
    states, snaps = _run_states(scene, None, "disk")
    last = snaps[-1]["bodies"][1]
    slip = last["velocity"][0] + last["omega"] * r
    info = {"kind": "oracle run", "dt": dt, "gravity": g, "steps": nstates - 1,
            "final_slip_velocity": slip, "final_velocity": last["velocity"][0]}
    return scene, states, info, snaps


def seq_block_resting(rng, nstates=520):
    """Oracle run: a block started at rest at its settled height on a fixed floor under tilted
    gravity (tan < mu): the tangential spring holds it (static friction)."""
    k_n = rnd(rng.uniform(800, 1500))
    mu = rnd(rng.uniform(0.6, 0.9))
    params = {"c_n": rnd(rng.uniform(1.0, 3.0)), "c_t": rnd(rng.uniform(1.5, 3.0)), "mu": mu,
              "delta_ua": rnd(rng.uniform(0.3, 0.5)), "cutoff": rnd(rng.uniform(0.02, 0.05)),
              "k_n": k_n, "k_na": rnd(rng.uniform(0, 3))}
    g = [rnd(rng.uniform(0.15, 0.25)), -1.0]
    hw, hh, rr, m = rnd(rng.uniform(0.4, 0.6)), rnd(rng.uniform(0.25, 0.4)), 0.1, 1.0
    delta = _settled_gap(m, k_n, params["k_na"], params["cutoff"], 2)
    blk = {"center": [0.3, rnd(0.3 + 0.1 + rr + hh - delta)], "theta": 0.0,
           "vertices": box(hw, hh), "rounded_radius": rr, "mass": m, "velocity": [0.0, 0.0],
           "omega": 0.0, "type": 1}
    dt = 1e-3
    scene = scene_of(params, [floor_body(), blk], [], {"k_t": rnd(k_n * rng.uniform(0.2, 0.4))},
                     dt=dt, gravity=g, steps=nstates - 1)
    states, snaps = _run_states(scene, None, "block")
    last = snaps[-1]["bodies"][1]
    info = {"kind": "oracle run", "dt": dt, "gravity": g, "steps": nstates - 1,
            "final_velocity": last["velocity"], "final_displacement_x":
            last["center"][0] - blk["center"][0]}
    return scene, states, info, snaps


def seq_square_stack(rng, nstates=520, nsq=3):
    """Oracle run: nsq squares stacked face-on on a fixed floor (decreasing sizes, offsets),
    settling under gravity, the top one pushed sideways."""
    k_n = rnd(rng.uniform(800, 1500))
    params = {"c_n": rnd(rng.uniform(1.0, 3.0)), "c_t": rnd(rng.uniform(0.5, 1.5)),
              "mu": rnd(rng.uniform(0.4, 0.8)), "delta_ua": rnd(rng.uniform(0.2, 0.4)),
              "cutoff": rnd(rng.uniform(0.02, 0.05)), "k_n": k_n, "k_na": rnd(rng.uniform(0, 3))}
    bodies = [floor_body()]
    y_top, rr = 0.3 + 0.1, 0.1
    halves = sorted((rnd(rng.uniform(0.3, 0.55)) for _ in range(nsq)), reverse=True)
    for k, h in enumerate(halves):
        load = float(nsq - k)
        delta = _settled_gap(load, k_n, params["k_na"], params["cutoff"], 2)
        cy = y_top + rr + h - delta
        bodies.append({"center": [rnd(rng.uniform(-0.06, 0.06)), rnd(cy)], "theta": 0.0,
                       "vertices": box(h, h), "rounded_radius": rr, "mass": 1.0,
                       "velocity": [0.0, 0.0], "omega": 0.0, "type": 1})
        y_top = cy + h + rr
    bodies[-1]["velocity"] = [rnd(rng.uniform(0.1, 0.3)), 0.0]
    dt = 1e-3
    g = [0.0, -1.0]
    scene = scene_of(params, bodies, [{"types": [1, 2], "k_n": rnd(k_n * 1.2),
                                       "k_na": params["k_na"], "k_t": rnd(k_n * 0.3)}],
                     {"k_t": rnd(k_n * rng.uniform(0.2, 0.4))}, dt=dt, gravity=g,
                     steps=nstates - 1)
    states, snaps = _run_states(scene, None, "stack")
    info = {"kind": "oracle run", "dt": dt, "gravity": g, "steps": nstates - 1,
            "squares": nsq, "final_velocities": [b["velocity"] for b in snaps[-1]["bodies"][1:]]}
    return scene, states, info, snaps


SEQUENCES = [("block_sliding", seq_block_sliding), ("disk_rolling", seq_disk_rolling),
             ("block_resting", seq_block_resting), ("square_stack", seq_square_stack)]


def seq_scene(scene):
    """The scene of a sequence file: no run keys (gravity, steps, snapshot_every)."""
    return {k: v for k, v in scene.items() if k not in ("gravity", "steps", "snapshot_every")}


def state_scene(scene, state):
    """The scene with the poses and velocities of one sequence state."""
    out = dict(scene)
    out["bodies"] = []
    for b, s in zip(scene["bodies"], state):
        nb = dict(b)
        nb["center"] = s["center"]
        nb["theta"] = s.get("theta", 0.0)
        nb["velocity"] = s.get("velocity", [0.0, 0.0])
        nb["omega"] = s.get("omega", 0.0)
        out["bodies"].append(nb)
    return out


def check_states(scene, states, stats, what, every_energy=None, frames=None):
    """Knife-edge check of every state; energies against the oracle frames."""
    labels, knife = set(), []
    for k, st in enumerate(states):
        sc = state_scene(scene, st)
        if frames is not None and every_energy and k % every_energy == 0:
            ev = stats.energy_check(sc, frames[k]["pe"], "%s state %d" % (what, k))
        else:
            ev = dl.evaluate(sc)
        labels |= ev.labels
        if ev.knife or ev.touch:
            knife.append((k, ev.knife[0][2] if ev.knife else ev.touch))
    return labels, knife


def make_sequence(name, builder, rng, stats, nstates=520, max_attempts=10):
    for attempt in range(max_attempts):
        res = builder(rng, nstates)
        scene, states, info = res[0], res[1], res[2]
        sscene = seq_scene(scene)
        labels, knife = check_states(sscene, states, stats, name)
        if knife:
            stats.redraws["sequence %s: knife at state %d: %s" % (name, knife[0][0],
                                                                   knife[0][1])] += 1
            log("  %s attempt %d: knife at state %d: %s" % (name, attempt, knife[0][0],
                                                             knife[0][1]))
            continue
        seq = {"scene": sscene, "states": states, "setup_first": True}
        exp = do.sequence(seq)
        check_states(sscene, states, stats, name, every_energy=5, frames=exp["frames"])
        fr = exp["frames"]
        info = dict(info, attempt=attempt, states=len(states),
                    branches_along_sequence=sorted(labels),
                    final_w=fr[-1]["w"],
                    max_abs_friction_force=max(abs(b["fx"]) for f in fr for b in f["bodies"]))
        mu = sscene["params"]["mu"]
        # the mobile body resting on the fixed floor (body 0): tangential over mu * normal force
        b1 = [f["bodies"][1] for f in fr]
        info["max_abs_fx_over_mu_fy_body_1"] = max(abs(b["fx"]) / (mu * b["fy"]) for b in b1
                                                   if b["fy"] > 0)
        if len(res) > 3:
            snaps = res[3]
            info["max_pe_diff_vs_run"] = max(abs(f["pe"] - s["pe"]) for f, s in zip(fr, snaps))
        return {"name": name, "info": info, "sequence": seq, "expected": exp}
    raise RuntimeError("no clean sequence for %s" % name)


def gen_sequences(seed, stats, nstates=520):
    out = []
    for name, builder in SEQUENCES:
        rng = random.Random("%s-develop-seq-%s" % (seed, name))
        s = make_sequence(name, builder, rng, stats, nstates)
        log("  sequence %s: %s" % (name, {k: s["info"][k] for k in ("attempt", "states")}))
        out.append(s)
    return out


# ============================================================================================
# trajectories
# ============================================================================================

def traj_scene(rng, kind, stats, steps=1200, dt=1e-3, snapshot_every=100):
    params = {"c_n": rnd(rng.uniform(0.5, 1.5)), "c_t": rnd(rng.uniform(0.2, 0.6)),
              "mu": rnd(rng.uniform(0.2, 0.5)), "delta_ua": rnd(rng.uniform(0.1, 0.2)),
              "cutoff": rnd(rng.uniform(0.05, 0.12)), "k_n": 1000.0,
              "k_na": rnd(rng.uniform(2, 6))}
    if kind == "pile":
        n, cols, spacing = 28, 7, 1.15
        W = 0.5 * cols * spacing + 0.5
        base = [floor_body(hw=W + 0.6, hh=0.3, x=0.0, y=-2.55),
                {"center": [rnd(-W - 0.3), 1.1], "theta": 0.0, "vertices": box(0.3, 3.0),
                 "rounded_radius": 0.1, "mass": 10.0, "type": 2, "fixed": True},
                {"center": [rnd(W + 0.3), 1.1], "theta": 0.0, "vertices": box(0.3, 3.0),
                 "rounded_radius": 0.1, "mass": 10.0, "type": 2, "fixed": True}]
        gravity = [0.0, -2.0]
        history = {"k_t": rnd(rng.uniform(250, 400))}
        bodies = gen_packing(rng, n, stats, params, history, spacing=spacing, base=base,
                             rr_range=(0.1, 0.2), size_range=(0.3, 0.42), jitter=0.06,
                             origin=(0.0, 0.3), velocity_scale=0.3, omega_scale=1.0,
                             min_rel_R=-0.2, cols=cols)
        pcs = [{"types": [1, 2], "k_n": 1500.0, "k_na": params["k_na"], "k_t": 400.0}]
    elif kind == "cluster":
        params["k_na"] = rnd(rng.uniform(15, 30))
        params["cutoff"] = rnd(rng.uniform(0.15, 0.25))
        n, cols, spacing = 36, 6, 0.95
        base = [floor_body(hw=6.0, hh=0.3, x=0.0, y=-3.35)]
        gravity = [0.0, -1.0]
        history = {}
        bodies = gen_packing(rng, n, stats, params, history, spacing=spacing, base=base,
                             rr_range=(0.12, 0.2), size_range=(0.3, 0.4), jitter=0.04,
                             origin=(0.0, 0.2), velocity_scale=0.1, omega_scale=0.3,
                             min_rel_R=-0.2, cols=cols)
        pcs = [{"types": [1, 2], "k_n": 2000.0, "k_na": rnd(params["k_na"] * 0.5)}]
    else:
        raise ValueError(kind)
    return scene_of(params, bodies, pcs, history, gravity=gravity, steps=steps, dt=dt,
                    snapshot_every=snapshot_every)


def gen_trajectory(seed, kind, stats, max_attempts=8):
    for attempt in range(max_attempts):
        rng = random.Random("%s-develop-traj-%s-%d" % (seed, kind, attempt))
        sc = traj_scene(rng, kind, stats)
        dense = do.run(dict(sc, snapshot_every=1))
        labels, knife, min_rel = set(), [], math.inf
        for snap in dense["snapshots"]:
            st = [{"center": b["center"], "theta": b["theta"], "velocity": b["velocity"],
                   "omega": b["omega"]} for b in snap["bodies"]]
            ev = dl.evaluate(state_scene(sc, st))
            labels |= ev.labels
            min_rel = min([min_rel] + [r.min_rel_R for r in ev.reports])
            if ev.knife or ev.touch:
                knife.append((snap["step"], ev.knife[0][2] if ev.knife else ev.touch))
            if snap["step"] % 50 == 0:
                rel = abs(ev.pe - snap["pe"]) / max(1.0, abs(snap["pe"]))
                stats.energy_checked += 1
                stats.energy_max = max(stats.energy_max, rel)
                if rel > MODEL_TOL:
                    stats.model_failed.append("traj %s step %d (energy)" % (kind, snap["step"]))
        if knife:
            stats.redraws["trajectory %s: knife at step %d: %s" % (kind, knife[0][0],
                                                                    knife[0][1])] += 1
            log("  traj %s attempt %d: %d knife-edge steps, first %s" % (
                kind, attempt, len(knife), knife[0]))
            continue
        out = do.run(sc)
        byid = {s["step"]: s for s in dense["snapshots"]}
        assert all(byid[s["step"]] == s for s in out["snapshots"]), "sparse run differs"
        pert = json.loads(json.dumps(sc))
        for b in pert["bodies"]:
            if not b.get("fixed"):
                b["velocity"] = [v * (1.0 + 1e-12) for v in b["velocity"]]
        po = do.run(pert)
        sens = 0.0
        for s1, s2 in zip(out["snapshots"], po["snapshots"]):
            if s1["step"] > 1000:
                break
            for b1, b2 in zip(s1["bodies"], s2["bodies"]):
                for a, b in zip(b1["center"] + b1["velocity"] + [b1["theta"], b1["omega"]],
                                b2["center"] + b2["velocity"] + [b2["theta"], b2["omega"]]):
                    sens = max(sens, abs(a - b))
        if sens > 1e-6:
            stats.redraws["trajectory %s: too sensitive (%.1e)" % (kind, sens)] += 1
            log("  traj %s attempt %d: sensitivity %.2e" % (kind, attempt, sens))
            continue
        s0, s1 = out["snapshots"][0]["bodies"], out["snapshots"][-1]["bodies"]
        info = {"kind": kind, "attempt": attempt, "bodies": len(sc["bodies"]),
                "fixed": sum(1 for b in sc["bodies"] if b.get("fixed")),
                "steps": sc["steps"], "dt": sc["dt"], "snapshot_every": sc["snapshot_every"],
                "gravity": sc["gravity"], "history": sc["history"],
                "branches_along_trajectory": sorted(labels), "min_R_over_cd": min_rel,
                "max_displacement": max(math.hypot(b["center"][0] - a["center"][0],
                                                   b["center"][1] - a["center"][1])
                                        for a, b in zip(s0, s1)),
                "sensitivity_1e-12_to_step_1000": sens,
                "final_w": out["snapshots"][-1]["w"],
                "knife_check": "tools/develop_law.py at every step, margin %g" % dl.KNIFE_REL}
        log("  traj %s: attempt %d ok, min R/cd %.3f, sensitivity %.2e" % (
            kind, attempt, min_rel, sens))
        return {"name": "traj_%s_%d" % (kind, len(sc["bodies"])), "info": info, "scene": sc,
                "expected": out}
    raise RuntimeError("no clean trajectory for %s" % kind)


# ============================================================================================
# exit-status probes (documented oracle behaviour, not fixtures)
# ============================================================================================

def exit_probes():
    sq = box(1.0, 1.0)
    p = {"c_n": 0.5, "c_t": 0.2, "mu": 0.3, "delta_ua": 0.5, "cutoff": 0.1, "k_n": 100.0,
         "k_na": 2.0}
    probes = [
        ("face-on squares, cores touching (R = -(rr_i + rr_j))",
         scene_of(p, [{"center": [0.0, 0.0], "vertices": sq, "rounded_radius": 0.1, "mass": 1.0},
                      {"center": [0.5, 2.0], "vertices": sq, "rounded_radius": 0.1,
                       "mass": 1.0}])),
        ("polygon vertex at a disk centre",
         scene_of(p, [{"center": [0.0, 0.0], "vertices": sq, "rounded_radius": 0.1, "mass": 1.0},
                      {"center": [1.0, 1.0], "vertices": [[0.0, 0.0]], "rounded_radius": 0.3,
                       "mass": 1.0}])),
        ("rod tip on a square's edge",
         scene_of(p, [{"center": [0.0, 0.0], "vertices": sq, "rounded_radius": 0.1, "mass": 1.0},
                      {"center": [0.0, 1.5], "vertices": [[0.0, -0.5], [0.0, 0.5]],
                       "rounded_radius": 0.1, "mass": 1.0}])),
        ("coincident disks",
         scene_of(p, [{"center": [0.0, 0.0], "vertices": [[0.0, 0.0]], "rounded_radius": 0.3,
                       "mass": 1.0},
                      {"center": [0.0, 0.0], "vertices": [[0.0, 0.0]], "rounded_radius": 0.3,
                       "mass": 1.0}])),
    ]
    out = []
    for what, sc in probes:
        st, res, err = do.call("forces", sc)
        out.append({"what": what, "status": st, "stderr": err.strip(),
                    "output": res if st == 0 else None})
    return out


# ============================================================================================
# manifest, table, main
# ============================================================================================

def counts(cases, f):
    return dict(sorted(collections.Counter(x for c in cases for x in f(c)).items()))


def coverage_table(manifest):
    tb = manifest["two_body"]
    lines = ["| facet | value | cases |", "|---|---|---|"]
    for title, key in (("placement", "per_placement"), ("regime", "per_regime"),
                       ("shape kind", "per_shape_kind"), ("branch", "per_branch"),
                       ("contacts in the pair", "per_contact_count"),
                       ("parameters", "per_facet")):
        for k, v in tb[key].items():
            lines.append("| %s | %s | %d |" % (title, k, v))
    pairs = tb["per_shape_pair"]
    lines.append("")
    lines.append("Shape pairs (%d of %d): " % (len(pairs), len(KINDS) * (len(KINDS) + 1) // 2) +
                 ", ".join("%s %d" % kv for kv in pairs.items()))
    if "many_body" in manifest:
        lines.append("")
        lines.append("Many-body: " + "; ".join(
            "%s %d bodies (%d interacting pairs, %d contacts)" % (
                k, v["bodies"], v["interacting_pairs"], v["contacts"])
            for k, v in manifest["many_body"].items()))
    if "sequences" in manifest:
        lines.append("Sequences: " + "; ".join("%s %d states" % (k, v["states"])
                                               for k, v in manifest["sequences"].items()))
    if "trajectories" in manifest:
        lines.append("Trajectories: " + "; ".join(
            "%s %d bodies, %d steps" % (k, v["bodies"], v["steps"])
            for k, v in manifest["trajectories"].items()))
    return "\n".join(lines)


PARTS = ["two_body", "many_body", "sequences", "trajectories"]


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int)
    ap.add_argument("--out", default=os.path.join("tests", "fixtures", "lammps-develop"))
    ap.add_argument("--only", choices=PARTS, action="append")
    ap.add_argument("--table", action="store_true",
                    help="print the coverage table (alone: of the manifest in --out)")
    ap.add_argument("--oracle-dir", help="directory of the built oracle (default "
                    "$ORACLE_BIN_DIR or target/oracle-develop, built if missing)")
    a = ap.parse_args(argv)
    manifest_path = os.path.join(a.out, "manifest.json")
    if a.seed is None:
        if not a.table:
            ap.error("--seed is required (or --table alone)")
        with open(manifest_path) as fh:
            print(coverage_table(json.load(fh)))
        return 0
    if a.oracle_dir:
        do.set_bin_dir(a.oracle_dir)
    t0 = time.time()
    only = a.only or PARTS
    manifest = {}
    if a.only and os.path.exists(manifest_path):
        with open(manifest_path) as fh:
            manifest = json.load(fh)
        if manifest.get("seed") != a.seed:
            ap.error("--only with a different seed than %s" % manifest_path)
    manifest.update({
        "generator": "tools/gen_develop_fixtures.py",
        "seed": a.seed,
        "command": "python3 tools/gen_develop_fixtures.py --seed %d --out %s" % (a.seed, a.out),
        "oracle": {"version": do.version(), "source": do.SOURCE_REL.replace(os.sep, "/"),
                   "source_sha256": do.source_sha256(),
                   "how": "shared/oracles/lammps-develop built with its build.sh into a "
                          "writable directory, run through tools/develop_oracle.py"},
        "model": MODEL,
        "knife_edge_margin": dl.KNIFE_REL,
    })
    checks = manifest.setdefault("checks", {})
    failed = []
    for part in PARTS:
        if part not in only:
            continue
        stats = Stats()
        log("%s ..." % part)
        if part == "two_body":
            cases = gen_two_body_cases(a.seed, stats)
            write(os.path.join(a.out, "two_body.json"), cases, 2, compact=True)
            manifest["two_body"] = {
                "cases": len(cases),
                "per_category": counts(cases, lambda c: [c["category"]]),
                "per_placement": counts(cases, lambda c: [c["category"].split("/")[0]]),
                "per_regime": counts(cases, lambda c: [c["category"].split("/")[1]]),
                "per_shape_kind": counts(cases, lambda c: sorted(set(c["shapes"].split("-")))),
                "per_shape_pair": counts(cases, lambda c: ["-".join(sorted(
                    c["shapes"].split("-")))]),
                "per_branch": counts(cases, lambda c: c["branches"]),
                "per_contact_count": counts(cases, lambda c: ["%d contacts, %d applied" % (
                    c["contacts"], c["applied"])]),
                "per_facet": counts(cases, lambda c: c["facets"]),
            }
        elif part == "many_body":
            mb = gen_many_body_cases(a.seed, stats)
            write(os.path.join(a.out, "many_body.json"), mb, 2, compact=True)
            manifest["many_body"] = {c["name"]: dict(c["info"], branches=c["branches"],
                                                     history=c["scene"].get("history"))
                                     for c in mb}
        elif part == "sequences":
            manifest["sequences"] = {}
            for sq in gen_sequences(a.seed, stats):
                write(os.path.join(a.out, "sequences", sq["name"] + ".json"), sq, 2,
                      compact=True)
                manifest["sequences"][sq["name"]] = dict(
                    sq["info"], history=sq["sequence"]["scene"]["history"])
        elif part == "trajectories":
            manifest["trajectories"] = {}
            for kind in ("pile", "cluster"):
                tr = gen_trajectory(a.seed, kind, stats)
                write(os.path.join(a.out, "trajectories", tr["name"] + ".json"), tr, 3,
                      compact=True)
                manifest["trajectories"][tr["name"]] = tr["info"]
        checks[part] = {
            "model_vs_oracle_cases": stats.model_checked,
            "model_vs_oracle_max_rel": {"forces": stats.model_max[0],
                                        "torques": stats.model_max[1], "pe": stats.model_max[2]},
            "energy_checked_states": stats.energy_checked,
            "energy_max_rel": stats.energy_max,
            "mismatches": stats.model_failed,
            "redraws": dict(sorted(stats.redraws.items())),
            "oracle_errors": dict(sorted(stats.oracle_errors.items())),
        }
        failed += stats.model_failed
    manifest["checks"] = {k: checks[k] for k in PARTS if k in checks}
    manifest["exit_status_probes"] = exit_probes()
    write(manifest_path, manifest, 3)
    if a.table and "two_body" in manifest:
        print(coverage_table(manifest))
    log("done in %.0f s" % (time.time() - t0))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
