#!/usr/bin/env python3
"""Experiments behind docs/periodic-lammps-notes.md, run against the real LAMMPS binary.

    python3 tools/check_periodic_rules.py [--seed 1] [--scenes 40] [--quick]

Prints one line per claim (PASS/FAIL with the measured numbers) and exits 1 if any
claim fails.  Every LAMMPS evaluation goes through tools/lammps_oracle.py (its settings:
`neighbor SKIN nsq`, `newton on`, `atom_modify map array sort 0 0.0`, one rank,
`comm_modify vel yes`, `boundary p p p` / `p f p`, re-neighbouring every step).

Claims:
  A  ghosts and half neighbour list: the binary's own list (Python library API) equals the
     model of periodic_scenes.lammps_pairs -- same pairs, same order, bitwise the same ghost
     coordinates -- on random p p / p f scenes, small boxes (images of images) included.
  B  roles: the periodic forces equal the sum of open-space two-body evaluations of the
     listed pairs with LAMMPS's roles (i first, tag order kept); swapping the roles of the
     ghost pairs, or always taking the lower index as i, changes the forces.
  C  self-images: a body meets half of its images (s_y > 0, or s_y = 0 and s_x > 0); the
     vertex-vertex forces of a self-image pair are dropped (equal tags), their energy counts.
  D  wrap: read_data remaps centres (loop, +-prd per period, MAX(x, lo)); pbc() at setup and
     at every re-neighbouring; `run N pre no` wraps nothing at its start; reported x is the
     wrapped x and xu = x + ix*prd.
  E  p f p: a body leaving the f extent is lost at the next re-neighbouring (error at the
     next thermo output); without re-neighbouring it stays; image y is always 0.
  F  comm cutoff: the default (= neighbour cutoff) already gives every image within reach;
     `comm_modify cutoff` larger changes nothing (12 x 12 box of data.squares squares).
  G  re-neighbouring every step versus never: same trajectory up to round-off.
  H  energy: thermo pe = classifier energy over the modelled pair list (multiplicities).
"""

import argparse
import json
import math
import os
import random
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lammps_oracle as lo  # noqa: E402
import gen_scenes as gs  # noqa: E402
import periodic_scenes as ps  # noqa: E402

rnd = gs.rnd

RESULTS = []


def claim(key, ok, text):
    RESULTS.append((key, ok, text))
    print("%s %s: %s" % ("PASS" if ok else "FAIL", key, text), flush=True)


def scale_diff(got, ref):
    """max |got - ref| / max(1, max |ref|) over fx, fy (together) and tz, pe."""
    worst = 0.0
    fs = max([1.0] + [abs(b[k]) for b in ref["bodies"] for k in ("fx", "fy")])
    ts = max([1.0] + [abs(b["tz"]) for b in ref["bodies"]])
    for a, b in zip(got["bodies"], ref["bodies"]):
        worst = max(worst, abs(a["fx"] - b["fx"]) / fs, abs(a["fy"] - b["fy"]) / fs,
                    abs(a["tz"] - b["tz"]) / ts)
    return max(worst, abs(got["pe"] - ref["pe"]) / max(1.0, abs(ref["pe"])))


def open_pair_scene(scene, i, j, xi, xj, swap=False):
    """Open-space two-body scene of pair (i at xi, j at xj): the first body is LAMMPS's i
    (local index 0), and the IDs keep the tag order of (i, j).  Returns (scene, tags)."""
    bi = dict(scene["bodies"][i], center=[xi[0], xi[1]])
    bj = dict(scene["bodies"][j], center=[xj[0], xj[1]])
    if swap:
        bi, bj, i, j = bj, bi, j, i
    sc = {k: v for k, v in scene.items() if k != "box"}
    sc["bodies"] = [bi, bj]
    tags = [1, 2] if i <= j else [2, 1]
    return sc, tags


def reconstruct(o, scene, pairs, swap_ghost=False, lower_i=False):
    """Forces of the scene as the sum of open-space pair evaluations (None if a pair is a
    self-image pair with applied vertex-vertex terms, which open space cannot express)."""
    n = len(scene["bodies"])
    acc = [[0.0, 0.0, 0.0] for _ in range(n)]
    pe = 0.0
    for p in pairs:
        i, j, xi, xj = p["i"], p["j"], p["xi"], p["xj"]
        ghost = p["shift"] != (0, 0)
        swap = ghost and (swap_ghost or (lower_i and i > j))
        sc, tags = open_pair_scene(scene, i, j, xi, xj, swap)
        if i == j:
            rep = gs.classify_scene(sc)
            if "vertex-vertex-applied" in rep["branches"]:
                return None
        case = lo._build_case(sc, "forces", tags=tags)
        res = o._call(case)
        if res is None:
            raise RuntimeError("open pair failed: %s" % o.last_error)
        owners = [j, i] if swap else [i, j]
        for k, t in enumerate(tags):
            b = res["bodies"][t - 1]
            acc[owners[k]][0] += b["fx"]
            acc[owners[k]][1] += b["fy"]
            acc[owners[k]][2] += b["tz"]
        pe += res["pe"]
    return {"pe": pe, "bodies": [{"fx": a[0], "fy": a[1], "tz": a[2]} for a in acc]}


# ============================================================================================

def transposed(sc):
    """The mirror image of a scene in the line y = x (a p f box becomes f p)."""
    out = json.loads(json.dumps(sc))
    for b in out["bodies"]:
        b["center"] = b["center"][::-1]
        b["vertices"] = [v[::-1] for v in b["vertices"]]
        b["theta"] = -b.get("theta", 0.0)
        if "velocity" in b:
            b["velocity"] = b["velocity"][::-1]
        b["omega"] = -b.get("omega", 0.0)
    bx = out["box"]
    out["box"] = {"lo": bx["lo"][::-1], "hi": bx["hi"][::-1], "periodic": bx["periodic"][::-1]}
    return out


def random_scenes(seed, count):
    rng = random.Random("%s-check" % seed)
    picker = gs.ShapePicker(rng)
    out = []
    k = 0
    while len(out) < count:
        u = k % 5
        k += 1
        if u == 0:
            pl = rng.choice(["vertex-edge", "parallel-edges", "vertex-vertex", "multi-contact"])
            reg = "overlap" if pl == "multi-contact" else rng.choice(["overlap", "contact",
                                                                     "cohesive"])
            sc, _ = ps.through_boundary(rng, pl, reg,
                                        picker, rng.choice(["x", "y", "corner"]), "pp")
        elif u == 1:
            sc, _ = ps.two_images(rng, rng.choice(["pp", "pf"]), picker)
        elif u == 2:
            sc, _ = ps.self_image(rng, rng.choice(["pp", "pf"]), picker, rng.random() < 0.5)
        elif u == 3:
            sc = ps.periodic_many_body(rng, rng.randint(2, 4), rng.uniform(1.0, 1.4), "pf")
            sc = transposed(sc)     # f p
        else:
            sc = ps.periodic_many_body(rng, rng.randint(2, 4), rng.uniform(1.0, 1.4),
                                       rng.choice(["pp", "pf"]))
        out.append(sc)
    return out


def check_lists(o, scenes):
    npairs = nghost = nscene = 0
    bad = []
    for sc in scenes:
        r = o.probe(sc)
        if r is None:
            bad.append("LAMMPS failed: %s" % o.last_error)
            continue
        cent = [a["x"] for a in r["atoms"]]
        eg = [(k, p) for k, _, p in ps.ghosts(sc, cent)]
        lg = [(g["tag"] - 1, tuple(g["x"])) for g in r["ghosts"]]
        em = [(p["i"], p["j"], p["xi"], p["xj"]) for p in
              ps.lammps_pairs(sc, centers=cent, reach_only=False)]
        lp = [(p["itag"] - 1, p["jtag"] - 1, tuple(p["ix"]), tuple(p["jx"])) for p in r["pairs"]]
        if eg != lg or em != lp:
            bad.append("box %s: ghosts %s, pairs %s" % (sc["box"], eg == lg, em == lp))
        # the per-unordered-pair restatement (notes section 1, step 3) gives the same roles
        for p in ps.lammps_pairs(sc, centers=cent, reach_only=False):
            i, j, sh = p["i"], p["j"], p["shift"]
            a, b = min(i, j), max(i, j)
            s_ab = sh if i <= j else (-sh[0], -sh[1])
            if ps.role_rule(a, b, s_ab) != (i, j, sh):
                bad.append("role_rule(%d, %d, %s) = %s, list has %s" % (
                    a, b, s_ab, ps.role_rule(a, b, s_ab), (i, j, sh)))
        nscene += 1
        npairs += len(lp)
        nghost += len(lg)
    claim("A", not bad, "%d scenes, %d neighbour-list pairs and %d ghosts identical to the model "
          "(order, tags, bitwise coordinates; roles = role_rule)%s" % (nscene, npairs, nghost,
                                                    "; " + bad[0] if bad else ""))


def check_roles(o, scenes):
    worst = 0.0
    swapped, loweri = [], []
    used = skipped = 0
    for sc in scenes:
        ref = o.forces(sc)
        pairs = ps.lammps_pairs(sc)
        rec = reconstruct(o, sc, pairs)
        if rec is None:
            skipped += 1
            continue
        used += 1
        worst = max(worst, scale_diff(rec, ref))
        if any(p["shift"] != (0, 0) and p["i"] != p["j"] for p in pairs):
            swapped.append(scale_diff(reconstruct(o, sc, pairs, swap_ghost=True), ref))
            if any(p["shift"] != (0, 0) and p["i"] > p["j"] for p in pairs):
                loweri.append(scale_diff(reconstruct(o, sc, pairs, lower_i=True), ref))
    claim("B1", worst <= 1e-12, "%d scenes (%d skipped: self-image vertex-vertex): LAMMPS "
          "forces = sum of open-space pair evaluations with the modelled roles, max scaled "
          "diff %.2e" % (used, skipped, worst))
    big = sum(1 for d in swapped if d > 1e-6)
    claim("B2", big > 0, "swapping the roles of every ghost pair: %d of %d scenes change by "
          "> 1e-6 (max %.3g); 'i = lower index' for the ghost pairs: %d of %d change (max %.3g)"
          % (big, len(swapped), max(swapped + [0.0]), sum(1 for d in loweri if d > 1e-6),
             len(loweri), max(loweri + [0.0])))


def check_self_image(o):
    # a diamond (square rotated by pi/4 + 0.05) whose right tip meets the left tip of its own
    # x image: vertex-vertex interactions only
    b = {"center": [0.0, 0.0], "theta": math.pi / 4 + 0.05,
         "vertices": [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]],
         "rounded_radius": 0.1, "mass": 1.0, "velocity": [0.0, 0.0], "omega": 0.0}
    d = lo.space_vertices(b)
    xr, yr = max(d)
    xl, yl = min(d)
    params = {"c_n": 0.5, "c_t": 0.2, "mu": 0.1, "delta_ua": 0.5, "cutoff": 0.2,
              "k_n": 100.0, "k_na": 5.0}
    gap = math.sqrt(0.25 ** 2 - (yr - yl) ** 2)   # tip distance 0.25: R = 0.05 (cohesive)
    L = xr - xl + gap
    sc = gs.scene_of(params, [b])
    sc["box"] = ps.box_dict((-L / 2, -10.0), (L / 2, 10.0), (True, False))
    r = o.probe(sc)
    sh = [(p["itag"], p["jtag"], round((p["jx"][0] - p["ix"][0]) / L)) for p in r["pairs"]]
    rep = ps.classify_periodic(sc)
    pairs = ps.lammps_pairs(sc)
    sc2, tags = open_pair_scene(sc, 0, 0, pairs[0]["xi"], pairs[0]["xj"])
    op = o._call(lo._build_case(sc2, "forces", tags=tags))
    tz_open = op["bodies"][0]["tz"] + op["bodies"][1]["tz"]
    a = r["atoms"][0]
    ok = (sh == [(1, 1, 1)] and abs(a["tz"]) < 1e-14 and r["pe"] > 0
          and abs(r["pe"] - rep["energy"]) <= 1e-12 * max(1.0, r["pe"]) and abs(tz_open) > 1e-3)
    claim("C1", ok, "square against its own x image, corner to corner: list %s (only s=+1), "
          "pe %.6g (classifier %.6g), torque %.2e; the same pair in open space with tags 1 < 2 "
          "applies vertex-vertex: torque %.6g" % (sh, r["pe"], rep["energy"], a["tz"], tz_open))
    # data.squares square alone in a 4.8 x 4.8 p p box: 4 self pairs of the 8 neighbours
    sc = gs.scene_of(ps.SQUARES_PARAMS, [{"center": [2.0, 2.3], "theta": 0.1,
                                           "vertices": ps.SQ4, "rounded_radius": 0.25,
                                           "mass": 1.0, "izz": 2.67}])
    sc["box"] = ps.box_dict((0.0, 0.0), (4.8, 4.8), (True, True))
    r = o.probe(sc)
    sh = sorted((round((p["jx"][0] - p["ix"][0]) / 4.8), round((p["jx"][1] - p["ix"][1]) / 4.8))
                for p in r["pairs"])
    claim("C2", sh == [(-1, 1), (0, 1), (1, 0), (1, 1)], "one square in a 4.8 x 4.8 box: self "
          "pairs with shifts %s (of 8 neighbour images), %d ghosts (images of images up to "
          "+-2 periods)" % (sh, r["nghost"]))


def _run_case(o, scene, check="no", chunks=None, skin=None, box_pad=None):
    case = lo._build_case(scene, "run", skin=skin, box_pad=box_pad)
    case["cmds"] = [c.replace("check no", "check " + check).replace("check yes", "check " + check)
                    if c.startswith("neigh_modify") else c for c in case["cmds"]]
    if chunks:
        case["every"] = chunks
    res = o._call(case)
    if res is None:
        return None, o.last_error
    return res["raw"], None


def drifting_scene(seed):
    """9 bodies on a 3 x 3 periodic grid (box 3.6), drifting by (2.5, 1.7): most of them cross
    a boundary within 1000 steps of 1e-3."""
    rng = random.Random(seed)
    params = ps._params(rng)
    params.update(k_n=500.0, k_na=2.0, cutoff=0.1)
    sc = ps.periodic_many_body(rng, 3, 1.2, "pp", params=params, rr_range=(0.1, 0.2),
                               size_range=(0.3, 0.45), jitter=0.08, velocity_scale=0.3,
                               drift=(2.5, 1.7), min_rel_R=-0.2)
    sc.update(steps=1000, dt=1e-3, snapshot_every=1000)
    return sc


def check_wrap(o):
    box = ps.box_dict((0.0, -1.0), (3.0, 2.0), (True, True))
    disk = {"vertices": [[0.0, 0.0]], "rounded_radius": 0.2, "mass": 1.0}
    cs = [[3.3, 0.5], [-1e-17, 0.5], [1.2 - 2.5 * 3.0, 2.0 + 4.4], [1.0, -1.0 - 0.1]]
    bodies = [dict(disk, center=c) for c in cs]
    params = {"c_n": 0.0, "c_t": 0.0, "mu": 0.0, "delta_ua": 1.0, "cutoff": 0.0,
              "k_n": 10.0, "k_na": 0.0}
    sc = gs.scene_of(params, bodies)
    sc["box"] = box
    r = o.probe(sc)
    model = ps.wrapped_centers(sc)
    got = [(a["x"], a["image"]) for a in r["atoms"]]
    exact = all(tuple(g[0]) == tuple(m[0]) and list(g[1]) == list(m[1]) for g, m in zip(got, model))
    claim("D1", exact, "read_data remap: inputs %s -> LAMMPS x, image %s (model bitwise equal: %s)"
          % (cs, [(g[0], g[1]) for g in got], exact))

    # a disk crossing x = hi during a run: re-neighbouring every step wraps it at once
    b = {"center": [2.95, 0.5], "vertices": [[0.0, 0.0]], "rounded_radius": 0.2, "mass": 1.0,
         "velocity": [1.0, 0.0], "omega": 0.0}
    sc = gs.scene_of(params, [b], steps=10, dt=0.01, snapshot_every=1)
    sc["box"] = box
    raw_no, _ = _run_case(o, sc, "no")
    raw_yes, _ = _run_case(o, sc, "yes", skin=50.0)
    xs_no = [(step, state[0][0][0], state[0][4][0]) for step, _, state in raw_no]
    xs_yes = [(step, state[0][0][0], state[0][4][0]) for step, _, state in raw_yes]
    # model: x += dt*v each step (v constant), then pbc_step
    x, img, ok_model = 2.95, 0, True
    for step, xl, il in xs_no[1:]:
        x = x + 0.01 * 1.0
        x, img = ps.pbc_step(x, img, 0.0, 3.0, 3.0)
        ok_model &= (x == xl and img == il)
    wrapped_at = [s for s, xx, ii in xs_no if ii == 1][:1]
    unwrapped_yes = max(xx for s, xx, ii in xs_yes)
    claim("D2", ok_model and unwrapped_yes > 3.0 and all(ii == 0 for _, _, ii in xs_yes),
          "disk crossing x = hi: check no (rebuild every step) wraps at step %s, x and image "
          "bitwise as 'x += dt*v; pbc()' every step (%s); check yes, skin 50 (no rebuild): x "
          "reaches %.3f > hi, image stays 0" % (wrapped_at, ok_model, unwrapped_yes))

    # chunked (run K pre no) vs one long run: bitwise equal snapshots, periodic
    sc = drifting_scene(11)
    box_ = sc["box"]
    sc["steps"], sc["snapshot_every"] = 300, 1
    dense = o.run(sc)
    sc2 = dict(sc, snapshot_every=100)
    chunk = o.run(sc2)
    by = {s["step"]: s for s in dense["snapshots"]}
    same = all(by[s["step"]] == s for s in chunk["snapshots"])
    crossed = sum(1 for b in dense["snapshots"][-1]["bodies"] if b["image"] != [0, 0])
    claim("D3", same, "%d-body periodic run, 300 steps: chunks of 1 and of 100 steps (run K pre "
          "no) "
          "give bitwise equal snapshots (%d bodies ended with non-zero image flags)" % (
              len(sc["bodies"]), crossed))

    inside = all(box_["lo"][a] <= b["center"][a] < box_["hi"][a]
                 for s in dense["snapshots"] for b in s["bodies"] for a in (0, 1)
                 if box_["periodic"][a])
    claim("D4", inside, "every reported centre (extract_atom x) of that run lies in [lo, hi) "
          "on the periodic axes")


def check_lost(o):
    params = {"c_n": 0.0, "c_t": 0.0, "mu": 0.0, "delta_ua": 1.0, "cutoff": 0.0,
              "k_n": 10.0, "k_na": 0.0}
    b = {"center": [1.0, 0.0], "vertices": [[0.0, 0.0]], "rounded_radius": 0.2, "mass": 1.0,
         "velocity": [0.3, 2.0], "omega": 0.0}
    b2 = dict(b, center=[2.0, 0.0], velocity=[0.0, 0.0])
    sc = gs.scene_of(params, [b, b2], steps=200, dt=0.01, snapshot_every=50)
    sc["box"] = ps.box_dict((0.0, -5.0), (3.0, 5.0), (True, False))
    _, err = _run_case(o, sc, "no", box_pad=0.5)
    raw2, _ = _run_case(o, sc, "yes", skin=40.0, box_pad=0.5)
    ylast = raw2[-1][2][0][0][1] if raw2 else None
    yhi = 0.0 + 0.2 + 0.5
    full = o.run(sc)
    imgy = {tuple(bb["image"])[1] for s in full["snapshots"] for bb in s["bodies"]}
    claim("E", err is not None and "Lost atoms" in err and raw2 is not None and ylast > yhi
          and imgy == {0},
          "p f p, body leaving the f extent (y hi %.2f): rebuild every step -> '%s'; no rebuild "
          "-> run completes with y = %.3f outside the box; the oracle's padded extent: run ok, "
          "image y always 0" % (yhi, (err or "").strip().splitlines()[0][:60],
                                ylast or float("nan")))


def check_comm(o, seed):
    rng = random.Random("%s-squares12" % seed)
    texts, ok = [], True
    for want in ("pair-direct-and-image", "pair-through-2-images", "interacting-through-corner"):
        sc, _ = ps.squares_12(rng, want)
        ref = o.forces(sc)
        case = lo._build_case(sc, "forces")
        case["cmds"].insert(case["cmds"].index("comm_modify vel yes") + 1,
                            "comm_modify cutoff 30.0")
        big = o._call(case)
        r = o.probe(sc)
        pairs = ps.lammps_pairs(sc)
        rec = reconstruct(o, sc, pairs)
        d = scale_diff(rec, ref)
        ok &= big == ref and d <= 1e-12 and any(abs(b["fx"]) > 0 for b in ref["bodies"])
        texts.append("%s: pairs %s, %d ghosts, comm_modify cutoff 30 bitwise equal %s, "
                     "reconstruction %.1e" % (want, [(p["i"], p["j"], p["shift"]) for p in pairs],
                                              r["nghost"], big == ref, d))
    claim("F", ok, "12 x 12 box of data.squares squares (reach 6.66, neighbour cutoff 7.66): "
          + "; ".join(texts))


def check_designed_roles(o):
    """A role-sensitive open-space pair (4 contacts: which two are selected depends on which
    body is i) moved through the x boundary, with an odd and an even tag sum."""
    rng = random.Random(311)
    picker = gs.ShapePicker(rng)
    for _ in range(200):
        sc, _ = gs.gen_two_body(rng, "multi-contact", "overlap", picker)
        ref = o.forces(sc)
        sw = o._call(lo._build_case(dict(sc, bodies=sc["bodies"][::-1]), "forces", tags=[2, 1]))
        if sw is None or ref is None:
            continue
        sw = {"pe": sw["pe"], "bodies": sw["bodies"]}
        if scale_diff(sw, ref) > 1e-3:
            break
    odd = ps.move_through(json.loads(json.dumps(sc)), rng, "x", "pp", extra=(4.0, 5.0))
    even = json.loads(json.dumps(odd))
    box = ps.Box(even)
    far = {"center": [rnd(box.lo[0] + 0.5 * box.prd[0]), rnd(box.lo[1] + 0.5 * box.prd[1])],
           "vertices": [[0.0, 0.0]], "rounded_radius": 0.01, "mass": 1.0}
    even["bodies"].insert(1, far)
    rep_e = ps.classify_periodic(even)
    assert not any(p["n_inter"] and 1 in (p["i"], p["j"]) for p in rep_e["pairs"])
    p_odd = o.forces(odd)
    p_even = o.forces(even)
    p_even = {"pe": p_even["pe"], "bodies": [p_even["bodies"][0], p_even["bodies"][2]]}
    d_odd_sw, d_odd_ref = scale_diff(p_odd, sw), scale_diff(p_odd, ref)
    d_even_ref, d_even_sw = scale_diff(p_even, ref), scale_diff(p_even, sw)
    claim("B3", d_odd_sw < 1e-9 and d_even_ref < 1e-9 and d_odd_ref > 1e-3 and d_even_sw > 1e-3,
          "a 4-contact pair whose open-space result depends on the roles (diff %.3g), moved "
          "through the x boundary: tags 1, 2 (odd sum) = open space with the higher tag as i "
          "(diff %.1e; vs lower tag as i %.3g); tags 1, 3 (even sum) = open space with the lower "
          "tag as i (diff %.1e; vs higher %.3g)" % (scale_diff(sw, ref), d_odd_sw, d_odd_ref,
                                                   d_even_ref, d_even_sw))


def check_rebuild(o):
    sc = drifting_scene(5)
    sc.update(steps=1000, dt=1e-3, snapshot_every=1000)
    raw_no, _ = _run_case(o, sc, "no")
    raw_yes, _ = _run_case(o, sc, "yes", skin=30.0)
    box = ps.Box(sc)
    worst = 0.0
    for (_, _, st1), (_, _, st2) in zip(raw_no, raw_yes):
        for a, b in zip(st1, st2):
            for ax in (0, 1):
                u1 = a[0][ax] + a[4][ax] * box.length(ax)
                u2 = b[0][ax] + b[4][ax] * box.length(ax)
                worst = max(worst, abs(u1 - u2))
    crossed = sum(1 for st in raw_no[-1][2] if st[4] != (0, 0) and st[4] != [0, 0])
    claim("G", worst < 1e-9 and crossed > 0, "%d bodies (%d crossed the boundary), 1000 steps: "
          "rebuild every step vs never (skin 30): max difference of unwrapped centres %.2e "
          "(round-off of the wraps only)" % (len(sc["bodies"]), crossed, worst))


def role_sensitive_pair(o, seed):
    """An open-space multi-contact pair whose forces change when the roles are swapped."""
    rng = random.Random(seed)
    picker = gs.ShapePicker(rng)
    for _ in range(200):
        sc, _ = gs.gen_two_body(rng, "multi-contact", "overlap", picker)
        ref = o.forces(sc)
        sw = o._call(lo._build_case(dict(sc, bodies=sc["bodies"][::-1]), "forces", tags=[2, 1]))
        if sw is not None and ref is not None and scale_diff(sw, ref) > 1e-3:
            return sc, scale_diff(sw, ref)
    raise RuntimeError("no role-sensitive pair")


def check_role_flip(o):
    """The roles of a pair follow the wrapped positions: a role-sensitive pair translating
    rigidly across x = hi changes roles when its first body is wrapped (local-local i = lower
    index -> ghost pair, odd tag sum: i = the higher tag), so re-neighbouring every step and
    never re-neighbouring give different trajectories (not only round-off)."""
    sc, sens = role_sensitive_pair(o, 7)
    for b in sc["bodies"]:
        b["velocity"] = [2.0, 0.3]
        b["omega"] = 0.0
    reach = sum(lo.body_radius(b) for b in sc["bodies"]) + sc["params"]["cutoff"]
    xmax = max(b["center"][0] for b in sc["bodies"])
    hi = rnd(xmax + 0.02)
    sc["box"] = ps.box_dict((rnd(hi - 3.0 * reach), -50.0), (hi, 50.0), (True, False))
    sc.update(steps=60, dt=1e-3, snapshot_every=60)
    raw_no, _ = _run_case(o, sc, "no")
    raw_yes, _ = _run_case(o, sc, "yes", skin=30.0)
    box = ps.Box(sc)
    worst = 0.0
    for a, b in zip(raw_no[-1][2], raw_yes[-1][2]):
        for ax in (0, 1):
            worst = max(worst, abs((a[0][ax] + a[4][ax] * box.length(ax))
                                   - (b[0][ax] + b[4][ax] * box.length(ax))),
                        abs(a[1][ax] - b[1][ax]))
    imgs = [st[4] for st in raw_no[-1][2]]
    claim("G2", worst > 1e-6, "role-sensitive pair (swap diff %.3g) translating across x = hi, "
          "60 steps: rebuild every step vs never differ by %.3g in unwrapped centre/velocity "
          "(final images %s): the roles switch when the first body is wrapped" % (
              sens, worst, imgs))


def check_energy(o, scenes):
    worst, n = 0.0, 0
    for sc in scenes:
        ref = o.forces(sc)
        e = ps.classify_periodic(sc, rel=0.0)["energy"]
        worst = max(worst, abs(e - ref["pe"]) / max(1.0, abs(ref["pe"])))
        n += 1
    claim("H", worst <= 1e-9, "%d scenes: thermo pe = classifier energy over the modelled pairs "
          "(each image pair once, half of the self images), max rel diff %.2e" % (n, worst))


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--scenes", type=int, default=40)
    a = ap.parse_args(argv)
    o = lo.Oracle()
    scenes = random_scenes(a.seed, a.scenes)
    check_lists(o, scenes)
    check_roles(o, scenes)
    check_self_image(o)
    check_wrap(o)
    check_lost(o)
    check_designed_roles(o)
    check_comm(o, a.seed)
    check_rebuild(o)
    check_role_flip(o)
    check_energy(o, scenes)
    o.close()
    nfail = sum(1 for _, ok, _ in RESULTS if not ok)
    print("%d claims, %d failed" % (len(RESULTS), nfail))
    return 1 if nfail else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
