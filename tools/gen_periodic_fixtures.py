#!/usr/bin/env python3
"""Generate the periodic-box LAMMPS parity fixtures of rapier-dem.

    python3 tools/gen_periodic_fixtures.py --seed 20250722 --out tests/fixtures/lammps-2025-periodic

Writes few_body.json, many_body.json, trajectories/traj_gas.json,
trajectories/traj_cluster.json and manifest.json.  Scenes carry the "box" key
(docs/periodic-lammps-notes.md); every expected value comes from LAMMPS
(tools/lammps_oracle.py: boundary p p p / p f p, re-neighbouring every step).  Scenes
come from tools/periodic_scenes.py and are checked for knife-edge states on every pair
LAMMPS evaluates, with LAMMPS's roles.  For every forces case the generator also checks
that the modelled pair list (`pairs`) is exactly the binary's own neighbour list (reach
filtered).  Deterministic for a given seed.  Never edit the outputs by hand.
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
import lammps_oracle as lo  # noqa: E402
import gen_scenes as gs  # noqa: E402
import gen_fixtures as gf  # noqa: E402
import periodic_scenes as ps  # noqa: E402

rnd = gs.rnd
log = gf.log
ENERGY = {"checked": 0, "failed": 0, "max_rel": 0.0}
LIST = {"checked": 0, "failed": 0, "pairs": 0}


def energy_check(scene, pe, what):
    e = ps.classify_periodic(scene, rel=0.0)["energy"]
    rel = abs(e - pe) / max(1.0, abs(pe))
    ENERGY["checked"] += 1
    ENERGY["max_rel"] = max(ENERGY["max_rel"], rel)
    if rel > 1e-9:
        ENERGY["failed"] += 1
        log("  CLASSIFIER ENERGY MISMATCH %s: %r vs LAMMPS %r" % (what, e, pe))


def model_pairs(scene):
    return [[p["i"], p["j"], list(p["shift"])] for p in ps.lammps_pairs(scene)]


def list_check(oracle, scene, what):
    """The binary's neighbour list, filtered by the pair style's skip rule, must be the
    modelled list (same pairs, roles, shifts and order)."""
    r = oracle.probe(scene)
    box = ps.Box(scene)
    radius = [lo.body_radius(b) for b in scene["bodies"]]
    rc = float(scene["params"]["cutoff"])
    own = {a["tag"]: a["x"] for a in r["atoms"]}
    got = []
    for p in r["pairs"]:
        dx, dy = p["ix"][0] - p["jx"][0], p["ix"][1] - p["jx"][1]
        i, j = p["itag"] - 1, p["jtag"] - 1
        if math.sqrt(dx * dx + dy * dy) > radius[i] + radius[j] + rc:
            continue
        s = [int(round((p["jx"][a] - own[p["jtag"]][a]) / box.prd[a])) if box.per[a] else 0
             for a in (0, 1)]
        got.append([i, j, s])
    want = model_pairs(scene)
    LIST["checked"] += 1
    LIST["pairs"] += len(want)
    if got != want:
        LIST["failed"] += 1
        log("  PAIR LIST MISMATCH %s: LAMMPS %s, model %s" % (what, got, want))
        raise RuntimeError("pair list model disagrees with LAMMPS")
    return want


def roles_matter(oracle, scene, ref):
    """Does LAMMPS's answer change when every ghost pair between two different bodies is
    evaluated with the other body as i?  None when the scene has no such pair or a self pair
    open space cannot express."""
    import check_periodic_rules as cr
    pairs = ps.lammps_pairs(scene)
    if not any(p["shift"] != (0, 0) and p["i"] != p["j"] for p in pairs):
        return None
    sw = cr.reconstruct(oracle, scene, pairs, swap_ghost=True)
    if sw is None:
        return None
    return cr.scale_diff(sw, ref) > 1e-9


def with_spectator(rng, sc):
    """Insert a far, tiny disk as body 1 so that the pair's tags become 1 and 3 (even sum:
    the lower tag is i in its ghost pairs).  None if no clean place is found."""
    box = ps.Box(sc)
    for _ in range(200):
        c = [box.lo[a] + rng.uniform(0.0, 1.0) * box.prd[a] if box.per[a]
             else rng.uniform(-30.0, 30.0) for a in (0, 1)]
        d = {"center": [rnd(c[0]), rnd(c[1])], "theta": 0.0, "vertices": [[0.0, 0.0]],
             "rounded_radius": 0.05, "mass": 1.0, "velocity": [0.0, 0.0], "omega": 0.0}
        out = json.loads(json.dumps(sc))
        out["bodies"].insert(1, d)
        rep = ps.classify_periodic(out)
        if any(p["i"] == 1 or p["j"] == 1 for p in rep["pairs"]):
            continue
        if rep["knife"]:
            continue
        return out
    return None


def shapes_of(scene):
    fam = []
    for b in scene["bodies"]:
        n = len(b["vertices"])
        fam.append({1: "disk", 2: "rod", 3: "triangle", 4: "quad"}.get(n, "%d-gon" % n))
    return "-".join(fam)


# ============================================================================================

def few_body_schedule():
    """(category, count, maker) for few_body.json."""
    pls = ["vertex-edge", "vertex-vertex", "parallel-edges", "multi-contact", "disk-disk",
           "disk-edge", "disk-vertex", "skip"]

    def tb(mode, ppf):
        def make(rng, picker, k):
            pl = pls[k % len(pls)]
            if pl == "skip":
                reg = "skip"
            elif pl == "multi-contact":
                reg = "overlap"
            else:
                reg = gs.REGIMES[(k + k // len(pls)) % len(gs.REGIMES)]
            sc, _ = ps.through_boundary(rng, pl, reg, picker, mode, ppf)
            return sc, "%s/%s" % (pl, reg)
        return make

    def roles(ppf):
        def make(rng, picker, k):
            sc, _ = ps.through_boundary(rng, "multi-contact", "overlap", picker,
                                        rng.choice(["x", "corner"]) if ppf == "pp" else "x", ppf)
            return sc, "multi-contact/overlap"
        return make

    def two_img(ppf):
        return lambda rng, picker, k: (ps.two_images(rng, ppf, picker)[0], "two-images")

    def self_img(ppf, other):
        return lambda rng, picker, k: (ps.self_image(rng, ppf, picker, other)[0],
                                       "self-image" + ("+other" if other else ""))

    def sq12(want):
        return lambda rng, picker, k: (ps.squares_12(rng, want)[0], "squares-12/" + want)

    def outside(rng, picker, k):
        return ps.input_outside(rng, picker)[0], "centres-outside-box"

    return [
        ("through-x/pp", 24, tb("x", "pp")),
        ("through-y/pp", 12, tb("y", "pp")),
        ("through-corner/pp", 12, tb("corner", "pp")),
        ("through-x/pf", 16, tb("x", "pf")),
        ("roles-multi-contact/pp", 8, roles("pp")),
        ("roles-multi-contact/pf", 6, roles("pf")),
        ("two-images/pp", 10, two_img("pp")),
        ("two-images/pf", 8, two_img("pf")),
        ("self-image/pp", 8, self_img("pp", False)),
        ("self-image+other/pp", 4, self_img("pp", True)),
        ("self-image/pf", 6, self_img("pf", False)),
        ("self-image+other/pf", 4, self_img("pf", True)),
        ("squares-12/pp", 3, sq12("pair-direct-and-image")),
        ("squares-12-2img/pp", 3, sq12("pair-through-2-images")),
        ("squares-12-corner/pp", 2, sq12("interacting-through-corner")),
        ("centres-outside/pp", 4, outside),
    ]


def gen_few_body(seed, oracle):
    cases = []
    for cat, count, make in few_body_schedule():
        rng = random.Random("%s-few-%s" % (seed, cat))
        picker = gs.ShapePicker(rng)
        for k in range(count):
            for _ in range(50):
                sc, sub = make(rng, picker, k)
                # half of the through-boundary / roles cases get an even tag sum
                spect = (cat.startswith("through") or cat.startswith("roles")) and k % 2 == 1
                if spect:
                    sc = with_spectator(rng, sc)
                    if sc is None:
                        continue
                exp = oracle.forces(sc)
                if exp is None or not gf.all_finite(exp):
                    log("  redraw %s: %s" % (cat, oracle.last_error or "non-finite"))
                    continue
                break
            else:
                raise RuntimeError("%s: no scene" % cat)
            what = "%s %d" % (cat, k)
            pairs = list_check(oracle, sc, what)
            energy_check(sc, exp["pe"], what)
            rep = ps.classify_periodic(sc)
            rm = roles_matter(oracle, sc, exp)
            cases.append({"name": "pb%03d-%s-%d" % (len(cases), cat.replace("/", "-"), k),
                          "category": cat, "subcategory": sub, "shapes": shapes_of(sc),
                          "branches": sorted(rep["branches"]),
                          "features": sorted(rep["features"] |
                                             ({"tag-sum-even"} if spect else set())),
                          "facets": gf.param_facets(sc), "pairs": pairs, "roles_matter": rm,
                          "scene": sc, "expected": exp})
        log("  %s: %d" % (cat, count))
    return cases


def gen_many_body(seed, oracle):
    specs = [("many_pp_16", 4, 1.05, "pp", 0), ("many_pp_9_tiny", 3, 0.95, "pp", 0),
             ("many_pp_4_tiny", 2, 0.95, "pp", 0), ("many_pp_48", 7, 1.08, "pp", 1),
             ("many_pf_20", 5, 1.05, "pf", 5), ("many_pf_12_tiny", 4, 0.95, "pf", 4),
             ("many_pf_3_tiny", 2, 0.95, "pf", 1), ("many_pp_30", 6, 1.0, "pp", 6)]
    out = []
    for name, side, spacing, ppf, holes in specs:
        rng = random.Random("%s-%s" % (seed, name))
        for attempt in range(20):
            params = ps._params(rng)
            params["cutoff"] = rnd(rng.uniform(0.05, 0.3))
            if params["mu"] == 0.0:
                params["mu"] = rnd(rng.uniform(0.05, 0.6))
            if params["c_n"] == 0.0:
                params["c_n"] = rnd(rng.uniform(0.05, 1.5))
            try:
                sc = ps.periodic_many_body(rng, side, spacing, ppf, params=params, holes=holes)
            except RuntimeError as e:
                log("  %s redraw: %s" % (name, e))
                continue
            sc["pair_coeff"] = gs.random_pair_coeff(rng)
            rep = ps.classify_periodic(sc)
            if rep["knife"]:
                continue
            exp = oracle.forces(sc)
            if exp is None or not gf.all_finite(exp):
                log("  %s redraw: %s" % (name, oracle.last_error))
                continue
            pairs = list_check(oracle, sc, name)
            energy_check(sc, exp["pe"], name)
            ninter = sum(1 for r in rep["reports"] if r.n_inter)
            nghost = sum(1 for p, r in zip(pairs, rep["pairs"]) if r["n_inter"] and p[2] != [0, 0])
            out.append({"name": name, "category": "many-body/" + ppf,
                        "branches": sorted(rep["branches"]),
                        "features": sorted(rep["features"]), "facets": gf.param_facets(sc),
                        "interacting_pairs": ninter, "interacting_image_pairs": nghost,
                        "attempt": attempt, "pairs": pairs, "scene": sc, "expected": exp})
            log("  %s: %d bodies, %d interacting pairs (%d through the boundary)" % (
                name, len(sc["bodies"]), ninter, nghost))
            break
        else:
            raise RuntimeError("%s failed" % name)
    return out


# ============================================================================================

def _orientations(scene, rep):
    """{unordered body pair: set of (i, shift)} of the interacting pairs (role bookkeeping)."""
    out = {}
    for p in rep["pairs"]:
        if not p["n_inter"] or p["i"] == p["j"]:
            continue
        key = (min(p["i"], p["j"]), max(p["i"], p["j"]))
        s = tuple(p["shift"]) if p["i"] <= p["j"] else (-p["shift"][0], -p["shift"][1])
        out.setdefault(key, {})[s] = p["i"]
    return out


def gen_trajectory(seed, oracle, kind, max_attempts=12):
    for attempt in range(max_attempts):
        rng = random.Random("%s-ptraj-%s-%d" % (seed, kind, attempt))
        sc = ps.trajectory_scene(rng, kind)
        dense = oracle.run(dict(sc, snapshot_every=1))
        if dense is None:
            log("  traj %s attempt %d: LAMMPS failed: %s" % (kind, attempt, oracle.last_error))
            continue
        knife, branches, feats, min_rel_R = [], set(), collections.Counter(), math.inf
        prev, flips, wraps = None, 0, 0
        prev_img = None
        for snap in dense["snapshots"]:
            st = ps.state_scene(sc, snap)
            rep = ps.classify_periodic(st)
            branches |= rep["branches"]
            for f in rep["features"]:
                feats[f] += 1
            for r in rep["reports"]:
                min_rel_R = min(min_rel_R, r.min_rel_R)
            if rep["knife"]:
                knife.append((snap["step"], rep["knife"][0]))
            ori = _orientations(st, rep)
            if prev is not None:
                # a body pair interacting at both steps whose i changed (after a wrap)
                for key in set(ori) & set(prev):
                    if set(ori[key].values()) != set(prev[key].values()):
                        flips += 1
            prev = ori
            img = [tuple(b["image"]) for b in snap["bodies"]]
            if prev_img is not None:
                wraps += sum(1 for a, b in zip(img, prev_img) if a != b)
            prev_img = img
        if knife:
            log("  traj %s attempt %d: %d knife-edge steps, first %s" % (
                kind, attempt, len(knife), knife[0]))
            continue
        for snap in dense["snapshots"][::10]:
            energy_check(ps.state_scene(sc, snap), snap["pe"], "traj %s step %d" % (
                kind, snap["step"]))
        out = oracle.run(sc)
        byid = {s["step"]: s for s in dense["snapshots"]}
        assert all(byid[s["step"]] == s for s in out["snapshots"]), "chunked run differs"
        pert = json.loads(json.dumps(sc))
        for b in pert["bodies"]:
            b["velocity"] = [v * (1.0 + 1e-12) for v in b["velocity"]]
        po = oracle.run(pert)
        box = ps.Box(sc)

        def unwrapped(b):
            return [b["center"][a] + b["image"][a] * box.length(a) for a in (0, 1)]
        sens = max(abs(a - b) for s1, s2 in zip(out["snapshots"], po["snapshots"])
                   for b1, b2 in zip(s1["bodies"], s2["bodies"])
                   for a, b in zip(unwrapped(b1) + b1["velocity"] + [b1["theta"], b1["omega"]],
                                   unwrapped(b2) + b2["velocity"] + [b2["theta"], b2["omega"]]))
        last = out["snapshots"][-1]["bodies"]
        info = {"kind": kind, "attempt": attempt, "bodies": len(sc["bodies"]),
                "box": sc["box"], "branches_along_trajectory": sorted(branches),
                "steps_with_feature": dict(sorted(feats.items())),
                "wraps": wraps, "bodies_with_nonzero_image_at_end":
                    sum(1 for b in last if b["image"] != [0, 0]),
                "max_abs_image": max(abs(v) for s in dense["snapshots"] for b in s["bodies"]
                                     for v in b["image"]),
                "role_changes": flips,
                "min_R_over_cd": min_rel_R, "sensitivity_1e-12": sens,
                "knife_check": "periodic classifier at every step, margin %g" % gs.KNIFE_REL}
        log("  traj %s: attempt %d ok, %d wraps, %d role changes, min R/cd %.3f, sensitivity "
            "%.2e" % (kind, attempt, wraps, flips, min_rel_R, sens))
        return {"name": "traj_%s" % kind, "info": info, "scene": sc, "expected": out}
    raise RuntimeError("no clean trajectory for %s" % kind)


# ============================================================================================

def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--only", choices=["few_body", "many_body", "traj"], action="append")
    a = ap.parse_args(argv)
    only = set(a.only or ["few_body", "many_body", "traj"])
    t0 = time.time()
    oracle = lo.Oracle()
    mpath = os.path.join(a.out, "manifest.json")
    manifest = {}
    if os.path.exists(mpath) and a.only:
        with open(mpath) as fh:
            manifest = json.load(fh)
    manifest.update({
        "generator": "tools/gen_periodic_fixtures.py",
        "seed": a.seed,
        "command": "python3 tools/gen_periodic_fixtures.py --seed %d --out %s" % (a.seed, a.out),
        "lammps": lo.lammps_version(),
        "lammps_settings": "units lj; dimension 2; boundary p p p (box periodic [true, true]) or "
                           "p f p ([true, false]; y extent padded: unbounded); box lo/hi on the "
                           "periodic axes; atom_style body rounded/polygon Nmin Nmax; atom_modify "
                           "map array sort 0 0.0; neighbor SKIN nsq (SKIN = max(2*max rr + cutoff, "
                           "1) + 1); neigh_modify delay 0 every 1 check no (re-neighbour and "
                           "pbc-wrap every step); default comm cutoff; comm_modify vel yes; "
                           "thermo_modify norm no; fix nve/body + fix enforce2d",
        "knife_edge_margin": gs.KNIFE_REL,
        "rule": "docs/periodic-lammps-notes.md; `pairs` of each case = [i, j, [sx, sy]]: LAMMPS "
                "evaluates body i against the image of body j at x_j + s*L (LAMMPS order), "
                "checked against the binary's neighbour list",
    })
    if "few_body" in only:
        log("few-body cases ...")
        cases = gen_few_body(a.seed, oracle)
        gf.write(os.path.join(a.out, "few_body.json"), cases, 2)
        cnt = lambda f: dict(sorted(collections.Counter(x for c in cases for x in f(c)).items()))  # noqa
        manifest["few_body"] = {
            "cases": len(cases),
            "per_category": cnt(lambda c: [c["category"]]),
            "per_subcategory": cnt(lambda c: [c["subcategory"]]),
            "per_feature": cnt(lambda c: c["features"]),
            "per_branch": cnt(lambda c: c["branches"]),
            "per_facet": cnt(lambda c: c["facets"]),
            "roles_matter": cnt(lambda c: [str(c["roles_matter"])]),
            "bodies": cnt(lambda c: [str(len(c["scene"]["bodies"]))]),
        }
    if "many_body" in only:
        log("many-body scenes ...")
        mb = gen_many_body(a.seed, oracle)
        gf.write(os.path.join(a.out, "many_body.json"), mb, 2)
        manifest["many_body"] = {c["name"]: {"bodies": len(c["scene"]["bodies"]),
                                             "box": c["scene"]["box"],
                                             "interacting_pairs": c["interacting_pairs"],
                                             "interacting_image_pairs":
                                                 c["interacting_image_pairs"],
                                             "features": c["features"]} for c in mb}
    if "traj" in only:
        log("trajectories ...")
        manifest["trajectories"] = {}
        for kind in ("gas", "cluster"):
            tr = gen_trajectory(a.seed, oracle, kind)
            gf.write(os.path.join(a.out, "trajectories", tr["name"] + ".json"), tr, 3)
            info = dict(tr["info"])
            sc = tr["scene"]
            info.update({"steps": sc["steps"], "dt": sc["dt"],
                         "snapshot_every": sc["snapshot_every"],
                         "params": sc["params"]})
            manifest["trajectories"][tr["name"]] = info
    manifest["classifier_energy_check"] = dict(ENERGY, what="LAMMPS pe vs the classifier's sum "
                                               "of e(R) over the modelled pair list")
    if "few_body" in only or "many_body" in only:
        manifest["pair_list_check"] = dict(
            LIST, what="modelled pair list == the binary's neighbour list filtered by the skip "
                       "rule (every forces case)")
    oracle.close()
    gf.write(mpath, manifest, 3)
    log("done in %.0f s" % (time.time() - t0))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
