#!/usr/bin/env python3
"""Generate the LAMMPS parity fixtures of rapier-dem.

    python3 tools/gen_fixtures.py --seed 20250722 --out tests/fixtures/lammps-2025

Writes two_body.json, many_body.json, worked_examples.json,
trajectories/traj_16.json, trajectories/traj_64.json and manifest.json.
Every expected value comes from LAMMPS (tools/lammps_oracle.py); scenes come from
tools/gen_scenes.py and are free of knife-edge states (see there).  Deterministic
for a given seed.  Never edit the outputs by hand: regenerate them.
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

SQ = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]


def log(*a):
    print(*a, file=sys.stderr, flush=True)


def dumps(obj, depth, indent=0):
    """JSON with the first `depth` levels of containers expanded, the rest on one line."""
    if depth <= 0 or not isinstance(obj, (dict, list)) or not obj:
        return json.dumps(obj, separators=(", ", ": "))
    pad = " " * (indent + 1)
    if isinstance(obj, dict):
        items = [pad + json.dumps(k) + ": " + dumps(v, depth - 1, indent + 1)
                 for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + " " * indent + "}"
    return ("[\n" + ",\n".join(pad + dumps(v, depth - 1, indent + 1) for v in obj) + "\n" +
            " " * indent + "]")


def write(path, obj, depth):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as fh:
        fh.write(dumps(obj, depth) + "\n")
    log("wrote %s (%.0f KB)" % (path, os.path.getsize(path) / 1024.0))


def all_finite(obj):
    if isinstance(obj, float):
        return math.isfinite(obj)
    if isinstance(obj, dict):
        return all(all_finite(v) for v in obj.values())
    if isinstance(obj, list):
        return all(all_finite(v) for v in obj)
    return True


ENERGY_CHECK = {"checked": 0, "failed": 0, "max_rel": 0.0}


def energy_check(scene, pe, what):
    """The classifier's energy (sum of e(R) over the interactions it found) must equal the
    LAMMPS pe: this validates the classification model against the binary."""
    e = gs.classify_scene(scene, rel=0.0)["energy"]
    rel = abs(e - pe) / max(1.0, abs(pe))
    ENERGY_CHECK["checked"] += 1
    ENERGY_CHECK["max_rel"] = max(ENERGY_CHECK["max_rel"], rel)
    if rel > 1e-9:
        ENERGY_CHECK["failed"] += 1
        log("  CLASSIFIER ENERGY MISMATCH %s: classifier %r, LAMMPS %r" % (what, e, pe))
        return False
    return True


def param_facets(scene):
    p = scene["params"]
    f = ["damping-on" if (p["c_n"] > 0 or p["c_t"] > 0) else "damping-off",
         "friction-on" if p["mu"] > 0 else "friction-off",
         "delta_ua-0.5" if p["delta_ua"] == 0.5 else ("delta_ua-1" if p["delta_ua"] == 1.0
                                                      else "delta_ua-other"),
         "cutoff-0" if p["cutoff"] == 0 else "cutoff>0"]
    if scene.get("pair_coeff"):
        f.append("pair_coeff-override")
    if any("izz" in b for b in scene["bodies"]):
        f.append("explicit-izz")
    if any(len(b["vertices"]) >= 3 and gs._signed_area2(b["vertices"]) < 0
           for b in scene["bodies"]):
        f.append("clockwise-polygon")
    return f


# ============================================================================================
# two-body
# ============================================================================================

def gen_two_body_cases(seed, oracle, total):
    rng = random.Random("%s-two_body" % seed)
    picker = gs.ShapePicker(rng)
    cases, crashes = [], 0
    for idx, (pl, reg) in enumerate(gs.two_body_schedule(total)):
        while True:
            sc, info = gs.gen_two_body(rng, pl, reg, picker)
            exp = oracle.forces(sc)
            if exp is None or not all_finite(exp):
                crashes += 1
                log("  redraw %s/%s: %s" % (pl, reg, oracle.last_error or "non-finite"))
                continue
            energy_check(sc, exp["pe"], "two-body %d" % idx)
            break
        cases.append({"name": "tb%03d-%s-%s" % (idx, pl, reg), "category": "%s/%s" % (pl, reg),
                      "shapes": info["shapes"], "branches": info["branches"],
                      "facets": param_facets(sc), "scene": sc, "expected": exp})
    return cases, crashes


# ============================================================================================
# many-body
# ============================================================================================

def gen_many_body_cases(seed, oracle, sizes=(20, 80, 200)):
    out = []
    for n in sizes:
        rng = random.Random("%s-many_body-%d" % (seed, n))
        for attempt in range(20):
            params = gs.random_params(rng)
            params["cutoff"] = gs.rnd(rng.uniform(0.05, 0.3))
            if params["mu"] == 0.0:
                params["mu"] = gs.rnd(rng.uniform(0.05, 0.6))
            if params["c_n"] == 0.0:
                params["c_n"] = gs.rnd(rng.uniform(0.05, 1.5))
            params, bodies = gs.gen_many_body(rng, n, spacing=1.1, params=params)
            sc = gs.scene_of(params, bodies, gs.random_pair_coeff(rng))
            exp = oracle.forces(sc)
            if exp is None or not all_finite(exp):
                log("  many-body %d redraw: %s" % (n, oracle.last_error))
                continue
            rep = gs.classify_scene(sc)
            assert not rep["knife"], rep["knife"]
            energy_check(sc, exp["pe"], "many-body %d" % n)
            npairs = sum(1 for r in rep["reports"] if r.n_inter)
            out.append({"name": "many_%d" % n, "category": "many-body",
                        "branches": sorted(rep["branches"]), "facets": param_facets(sc),
                        "interacting_pairs": npairs, "attempt": attempt,
                        "scene": sc, "expected": exp})
            log("  many_%d: %d interacting pairs, %d contacts" % (
                n, npairs, sum(len(r.contacts) for r in rep["reports"])))
            break
        else:
            raise RuntimeError("many-body %d failed" % n)
    return out


# ============================================================================================
# worked examples (design note lammps-2025-kernel.md section 6)
# ============================================================================================

def _wb(center, verts=SQ, rr=0.1, mass=1.0, theta=0.0, v=(0.0, 0.0), L=0.0):
    b = {"center": [float(center[0]), float(center[1])], "theta": float(theta),
         "vertices": verts, "rounded_radius": rr, "mass": mass,
         "velocity": [float(v[0]), float(v[1])], "omega": 0.0}
    b["omega"] = L / lo.default_izz(b)   # the note gives the angular momentum L
    return b


def _ws(p, bodies):
    keys = ("c_n", "c_t", "mu", "delta_ua", "cutoff", "k_n", "k_na")
    return gs.scene_of({k: float(x) for k, x in zip(keys, p)}, bodies)


def _nv(key, value, body=None, tol=None):
    d = {"key": key, "value": value, "tol": tol if tol is not None else 1e-12 * max(1.0, abs(value))}
    if body is not None:
        d["body"] = body
    return d


def worked_examples():
    ex = []
    ex.append(("E1", "two squares: one vertex-vertex (applied), one EDGE contact of B1's vertex 2, "
               "B2's vertex 3 contacts two edges of B1",
               _ws((1, 0.5, 0.2, 1, 0.1, 100, 2),
                   [_wb((0, 0)), _wb((2.15, 0.3), theta=0.3, v=(-0.5, 0.1), L=0.2)]),
               [_nv("fx", 12.200053318219886, 0), _nv("fy", 24.753586367005106, 0),
                _nv("tz", 12.993916520319571, 0), _nv("fx", -0.5428568126533653, 1),
                _nv("fy", -43.69154026271708, 1), _nv("tz", 52.55266662233454, 1),
                _nv("pe", 3.910177878886618)]))
    e2 = [_nv("fx", 0.0, 0, 0.0), _nv("fy", 0.0, 0, 0.0), _nv("tz", 0.0, 0, 0.0),
          _nv("fx", 0.0, 1, 0.0), _nv("fy", 0.0, 1, 0.0), _nv("tz", 0.0, 1, 0.0),
          _nv("pe", 1.914, tol=1e-12)]
    ex.append(("E2", "disk in the corner of a square: two EDGE contacts of one vertex, delta_a = 0, "
               "no force at all (square first)",
               _ws((0.7, 0.4, 0.3, 0.5, 0.1, 100, 2),
                   [_wb((0, 0)), _wb((-0.95, -0.93), verts=[[0.0, 0.0]])]), e2))
    ex.append(("E2-swapped", "E2 with the disk first",
               _ws((0.7, 0.4, 0.3, 0.5, 0.1, 100, 2),
                   [_wb((-0.95, -0.93), verts=[[0.0, 0.0]]), _wb((0, 0))]), e2))
    ex.append(("E3", "corner to corner, cohesive only: vertex-vertex found twice per call, force "
               "applied twice from the tag-1 side, energy counted 4x",
               _ws((0.7, 0.4, 0.3, 0.5, 0.1, 100, 2), [_wb((0, 0)), _wb((2.15, 2.15))]),
               [_nv("fx", 0.2485281374238574, 0), _nv("fy", 0.2485281374238574, 0),
                _nv("tz", 0.0, 0, 1e-15), _nv("pe", 0.009116882454314131)]))
    ex.append(("E3-mirror", "E3 with the tags and data-file order swapped (no note numbers: forces "
               "equal by symmetry)",
               _ws((0.7, 0.4, 0.3, 0.5, 0.1, 100, 2), [_wb((2.15, 2.15)), _wb((0, 0))]),
               [_nv("fx", -0.2485281374238574, 0, 1e-12), _nv("fy", -0.2485281374238574, 0, 1e-12),
                _nv("pe", 0.009116882454314131)]))
    ex.append(("E4", "two disks: damping on centre velocities, no mu, no torque",
               _ws((1, 1, 0.5, 1, 0.1, 10, 1),
                   [_wb((0, 0), verts=[[0.0, 0.0]], rr=0.5, v=(0.3, -0.2), L=0.5),
                    _wb((0.95, 0.2), verts=[[0.0, 0.0]], rr=0.5, v=(-0.4, 0.1), L=-0.3)]),
               [_nv("fx", -0.8876428713688156, 0), _nv("fy", 0.26049623760656515, 0),
                _nv("pe", 0.0013385197209385428)]))
    ex.append(("E5", "face to face: two contacts 1.5 apart, j_a = 3.75 scales the whole force",
               _ws((0.5, 0.2, 0.1, 0.2, 0.05, 100, 1),
                   [_wb((0, 0), v=(0.1, 0)),
                    _wb((0.5, 2.18), theta=0.001, v=(0, -0.1), L=0.05)]),
               [_nv("fx", -0.002664131156892834, 0), _nv("fy", -15.314587689764183, 0),
                _nv("tz", -3.3593193387570546, 0), _nv("tz", -4.2939651242714785, 1),
                _nv("pe", 0.03903759584657688)]))
    ex.append(("E6", "rod on a square: a rod tip has both a vertex-vertex and an EDGE interaction",
               _ws((0.5, 0.5, 0.2, 1, 0.1, 100, 1),
                   [_wb((0, 0)), _wb((0.2, 1.15), verts=[[-0.8, 0.0], [0.8, 0.0]], mass=0.5,
                                     theta=0.05, v=(0.2, -0.1), L=0.1)]),
               [_nv("fx", -0.25540080337725024, 1), _nv("fy", 11.885092816879423, 1),
                _nv("tz", -8.25164100903316, 1), _nv("pe", 0.40806514778339675)]))
    ex.append(("E7", "45-degree squares (diameter 1) at r = 3.2, cutoff 0.3, overlapping by 0.63; "
               "LAMMPS sees the pair only with a large skin (oracle); with skin 0.3 it misses it",
               _ws((0, 0, 0, 1, 0.3, 100, 1),
                   [_wb((0, 0), rr=0.5, theta=math.pi / 4), _wb((3.2, 0), rr=0.5, theta=math.pi / 4)]),
               [_nv("fx", -125.085, 0, 1e-3)]))
    return ex


def gen_worked(oracle):
    out, warnings = [], []
    for name, desc, sc, note in worked_examples():
        exp = oracle.forces(sc)
        if exp is None:
            raise RuntimeError("%s: LAMMPS failed: %s" % (name, oracle.last_error))
        case = {"name": name, "description": desc, "scene": sc, "expected": exp,
                "note_values": note}
        if name == "E7":
            small = oracle.forces(sc, skin=0.3)
            case["lammps_skin_0.3"] = small
            if any(abs(b[k]) > 0 for b in small["bodies"] for k in ("fx", "fy", "tz")):
                warnings.append("E7 skin 0.3: LAMMPS found an interaction (note says none)")
        cmp_ = []
        for nv in note:
            got = exp["pe"] if nv["key"] == "pe" else exp["bodies"][nv["body"]][nv["key"]]
            diff = abs(got - nv["value"])
            ok = diff <= nv["tol"]
            cmp_.append({"key": nv["key"], "body": nv.get("body"), "note": nv["value"],
                         "lammps": got, "abs_diff": diff, "within_tol": ok})
            if not ok:
                warnings.append("%s %s[%s]: note %r, LAMMPS %r" % (
                    name, nv["key"], nv.get("body"), nv["value"], got))
        case["note_comparison"] = cmp_
        out.append(case)
    return out, warnings


# ============================================================================================
# trajectories
# ============================================================================================

def gen_trajectory(seed, oracle, kind, max_attempts=12):
    for attempt in range(max_attempts):
        rng = random.Random("%s-traj-%s-%d" % (seed, kind, attempt))
        sc = gs.gen_trajectory_scene(rng, kind)
        dense_sc = dict(sc, snapshot_every=1)
        dense = oracle.run(dense_sc)
        if dense is None:
            log("  traj %s attempt %d: LAMMPS failed: %s" % (kind, attempt, oracle.last_error))
            continue
        knife, branches, min_rel_R = [], set(), math.inf
        for snap in dense["snapshots"]:
            rep = gs.classify_scene(gs.state_scene(sc, snap))
            branches |= rep["branches"]
            for r in rep["reports"]:
                min_rel_R = min(min_rel_R, r.min_rel_R)
            if rep["knife"]:
                knife.append((snap["step"], rep["knife"][0]))
        if knife:
            log("  traj %s attempt %d: %d knife-edge steps, first %s" % (
                kind, attempt, len(knife), knife[0]))
            continue
        for snap in dense["snapshots"][::10]:
            energy_check(gs.state_scene(sc, snap), snap["pe"], "traj %s step %d" % (
                kind, snap["step"]))
        out = oracle.run(sc)
        byid = {s["step"]: s for s in dense["snapshots"]}
        assert all(byid[s["step"]] == s for s in out["snapshots"]), "chunked run differs"
        # sensitivity: relative 1e-12 change of every initial velocity
        pert = json.loads(json.dumps(sc))
        for b in pert["bodies"]:
            if not b.get("fixed"):
                b["velocity"] = [v * (1.0 + 1e-12) for v in b["velocity"]]
        po = oracle.run(pert)
        sens = max(abs(a - b) for s1, s2 in zip(out["snapshots"], po["snapshots"])
                   for b1, b2 in zip(s1["bodies"], s2["bodies"])
                   for a, b in zip(b1["center"] + b1["velocity"] + [b1["theta"], b1["omega"]],
                                   b2["center"] + b2["velocity"] + [b2["theta"], b2["omega"]]))
        nfixed = sum(1 for b in sc["bodies"] if b.get("fixed"))
        maxdisp = max(math.hypot(b1["center"][0] - b0["center"][0],
                                 b1["center"][1] - b0["center"][1])
                      for b0, b1 in zip(out["snapshots"][0]["bodies"],
                                        out["snapshots"][-1]["bodies"]))
        info = {"kind": kind, "attempt": attempt, "bodies": len(sc["bodies"]), "fixed": nfixed,
                "branches_along_trajectory": sorted(branches),
                "min_R_over_cd": min_rel_R, "max_displacement": maxdisp,
                "sensitivity_1e-12": sens,
                "knife_check": "classifier at every step, margin %g" % gs.KNIFE_REL}
        log("  traj %s: attempt %d ok, min R/cd %.3f, sensitivity %.2e" % (
            kind, attempt, min_rel_R, sens))
        return {"name": "traj_%d" % len(sc["bodies"]), "info": info, "scene": sc,
                "expected": out}
    raise RuntimeError("no clean trajectory for %s" % kind)


# ============================================================================================

def coverage_table(manifest):
    """Markdown coverage table (for tools/README.md) from a manifest."""
    tb = manifest["two_body"]
    lines = ["| facet | value | cases |", "|---|---|---|"]
    for title, key in (("placement", "per_placement"), ("regime", "per_regime"),
                       ("shape family", "per_shape_family"), ("branch", "per_branch"),
                       ("parameters", "per_facet")):
        for k, v in tb[key].items():
            lines.append("| %s | %s | %d |" % (title, k, v))
    return "\n".join(lines)


def main(argv):
    if argv[:1] == ["--table"]:
        with open(argv[1]) as fh:
            print(coverage_table(json.load(fh)))
        return 0
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--two-body", type=int, default=360, help="number of two-body cases")
    ap.add_argument("--only", choices=["two_body", "many_body", "worked", "traj"], action="append")
    a = ap.parse_args(argv)
    only = set(a.only or ["two_body", "many_body", "worked", "traj"])
    t0 = time.time()
    oracle = lo.Oracle()
    manifest_path = os.path.join(a.out, "manifest.json")
    manifest = {}
    if os.path.exists(manifest_path) and a.only:
        with open(manifest_path) as fh:
            manifest = json.load(fh)
    manifest.update({
        "generator": "tools/gen_fixtures.py",
        "seed": a.seed,
        "command": "python3 tools/gen_fixtures.py --seed %d --out %s%s" % (
            a.seed, a.out, "" if a.two_body == 360 else " --two-body %d" % a.two_body),
        "lammps": lo.lammps_version(),
        "lammps_settings": "units lj; dimension 2; boundary f f p; atom_style body rounded/polygon "
                           "Nmin Nmax; atom_modify map array sort 0 0.0; neighbor SKIN nsq "
                           "(SKIN >= 2*max rr + cutoff + 1 + drift); neigh_modify delay 0 every 1 "
                           "check yes; comm_modify vel yes; thermo_modify norm no; fix nve/body "
                           "(non-fixed) + fix gravity + fix enforce2d",
        "knife_edge_margin": gs.KNIFE_REL,
    })
    warnings = list(manifest.get("warnings", [])) if a.only else []

    if "two_body" in only:
        log("two-body cases ...")
        cases, crashes = gen_two_body_cases(a.seed, oracle, a.two_body)
        write(os.path.join(a.out, "two_body.json"), cases, 2)
        cnt = lambda f: dict(sorted(collections.Counter(x for c in cases for x in f(c)).items()))  # noqa
        manifest["two_body"] = {
            "cases": len(cases), "lammps_crashes_redrawn": crashes,
            "per_category": cnt(lambda c: [c["category"]]),
            "per_placement": cnt(lambda c: [c["category"].split("/")[0]]),
            "per_regime": cnt(lambda c: [c["category"].split("/")[1]]),
            "per_shape_family": cnt(lambda c: sorted(set(c["shapes"].split("-")))),
            "per_shape_pair": cnt(lambda c: ["-".join(sorted(c["shapes"].split("-")))]),
            "per_branch": cnt(lambda c: c["branches"]),
            "per_facet": cnt(lambda c: c["facets"]),
        }
    if "many_body" in only:
        log("many-body scenes ...")
        mb = gen_many_body_cases(a.seed, oracle)
        write(os.path.join(a.out, "many_body.json"), mb, 2)
        manifest["many_body"] = {c["name"]: {"bodies": len(c["scene"]["bodies"]),
                                             "interacting_pairs": c["interacting_pairs"],
                                             "branches": c["branches"]} for c in mb}
    if "worked" in only:
        log("worked examples ...")
        we, w = gen_worked(oracle)
        warnings = [x for x in warnings if not x.startswith("E")] + w
        for x in w:
            log("WARNING: LAMMPS disagrees with the design note: " + x)
        write(os.path.join(a.out, "worked_examples.json"), we, 2)
        manifest["worked_examples"] = {
            c["name"]: {"max_abs_diff_vs_note": max(x["abs_diff"] for x in c["note_comparison"]),
                        "all_within_tol": all(x["within_tol"] for x in c["note_comparison"])}
            for c in we}
    if "traj" in only:
        log("trajectories ...")
        manifest["trajectories"] = {}
        for kind in ("floor", "cluster"):
            tr = gen_trajectory(a.seed, oracle, kind)
            write(os.path.join(a.out, "trajectories", tr["name"] + ".json"), tr, 3)
            info = dict(tr["info"])
            sc = tr["scene"]
            info.update({"steps": sc["steps"], "dt": sc["dt"], "snapshot_every": sc["snapshot_every"],
                         "gravity": sc["gravity"], "params": sc["params"]})
            manifest["trajectories"][tr["name"]] = info
    manifest["classifier_energy_check"] = dict(
        ENERGY_CHECK, what="pe of LAMMPS vs the sum of e(R) over the interactions the Python "
                           "classifier finds (two-body, many-body, every 10th trajectory step)")
    manifest["warnings"] = warnings
    oracle.close()
    write(manifest_path, manifest, 3)
    log("done in %.0f s" % (time.time() - t0))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
