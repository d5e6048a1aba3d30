#!/usr/bin/env python3
"""Live parity check: fresh random scenes, LAMMPS (the oracle) versus the rapier-dem CLI.

    python3 tools/live_parity.py --seed 7 --count 50 --bin target/release/rapier-dem
    python3 tools/live_parity.py --seed random --count 200 --bin target/release/rapier-dem
    python3 tools/live_parity.py --trajectory --seed 3 --count 3 --bin target/release/rapier-dem

Forces mode (default): `count` scenes from tools/gen_scenes.py (80 % two-body over every
placement/regime, 20 % many-body of 3-30 bodies), each evaluated by LAMMPS and by
`BIN forces SCENE.json`.  A scene passes when, separately for the forces (fx and fy), the
torques (tz) and pe, |ours - LAMMPS| <= tol * max(1, largest |LAMMPS value| of that quantity
in the scene).

Trajectory mode: small run scenes (4-8 bodies, 400 steps), `BIN run SCENE.json --engine
ENGINE`; centres and theta within --pos-tol (1e-9), velocities and omega within --vel-tol
(1e-8), pe and ke within --vel-tol, all times max(1, |LAMMPS value|).

Periodic boxes (--periodic; scenes with a "box" key, docs/periodic-lammps-notes.md):
forces mode draws from the generators of tools/periodic_scenes.py (through the x / y
boundary and the corner, p p and p f, two images of a pair, self-images, the 12 x 12 box
of data.squares squares, dense periodic packings); same tolerance.  --trajectory: 6-16
body periodic run scenes (p p or p f, drifting across the boundary), 1000 steps; compared
on the UNWRAPPED centre u = center + image*L (L = hi - lo, periodic axes) within
--pos-tol, because a body that sits within round-off of the boundary may be wrapped on
one side by LAMMPS and on the other by the Rust kernel (wrapped centres then differ by a
whole L while u agrees); image flags must agree except for such a body (LAMMPS centre
within --pos-tol*max(1, L) of lo or hi), and every centre must lie in [lo, hi) on the
periodic axes; theta, velocity, omega, pe, ke as in open space.

One line per failure, then exactly `N passed, M failed`; exit status 1 if any failed.
--bin may be a command line, e.g. --bin "python3 tools/lammps_oracle.py" (the oracle
against itself).
"""

import argparse
import json
import math
import os
import random
import shlex
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lammps_oracle as lo  # noqa: E402
import gen_scenes as gs  # noqa: E402
import periodic_scenes as ps  # noqa: E402


def forces_scenes(seed, count):
    rng = random.Random("%s-live-forces" % seed)
    picker = gs.ShapePicker(rng)
    sched = gs.two_body_schedule()
    for k in range(count):
        if rng.random() < 0.8:
            pl, reg = sched[rng.randrange(len(sched))]
            sc, info = gs.gen_two_body(rng, pl, reg, picker)
            yield "%d:%s/%s:%s" % (k, pl, reg, info["shapes"]), sc
        else:
            n = rng.randint(3, 30)
            params, bodies = gs.gen_many_body(rng, n, spacing=rng.uniform(1.0, 1.4))
            yield "%d:many-body-%d" % (k, n), gs.scene_of(params, bodies, gs.random_pair_coeff(rng))


def run_scenes(seed, count, oracle):
    rng = random.Random("%s-live-run" % seed)
    k = 0
    while k < count:
        sc = gs.gen_small_run_scene(rng)
        dense = oracle.run(dict(sc, snapshot_every=1))
        if dense is None:
            continue
        if any(gs.classify_scene(gs.state_scene(sc, s))["knife"] for s in dense["snapshots"]):
            continue
        yield "%d:run-%d-bodies%s" % (k, len(sc["bodies"]),
                                     "-floor" if sc["gravity"][1] else ""), sc
        k += 1


def periodic_forces_scenes(seed, count):
    rng = random.Random("%s-live-periodic-forces" % seed)
    picker = gs.ShapePicker(rng)
    sched = gs.two_body_schedule()
    for k in range(count):
        u = rng.random()
        ppf = "pp" if rng.random() < 0.6 else "pf"
        if u < 0.35:
            pl, reg = sched[rng.randrange(len(sched))]
            mode = rng.choice(["x", "y", "corner"]) if ppf == "pp" else "x"
            sc, _ = ps.through_boundary(rng, pl, reg, picker, mode, ppf)
            name = "through-%s/%s:%s/%s" % (mode, ppf, pl, reg)
        elif u < 0.5:
            sc, _ = ps.through_boundary(rng, "multi-contact", "overlap", picker, "x", ppf)
            name = "roles-multi-contact/%s" % ppf
        elif u < 0.62:
            sc, _ = ps.two_images(rng, ppf, picker)
            name = "two-images/%s" % ppf
        elif u < 0.74:
            other = rng.random() < 0.5
            sc, _ = ps.self_image(rng, ppf, picker, other)
            name = "self-image%s/%s" % ("+other" if other else "", ppf)
        elif u < 0.8:
            want = rng.choice(["pair-direct-and-image", "pair-through-2-images",
                               "interacting-through-corner"])
            sc, _ = ps.squares_12(rng, want)
            name = "squares-12/" + want
        else:
            side = rng.randint(2, 5)
            sc = ps.periodic_many_body(rng, side, rng.uniform(0.95, 1.3), ppf,
                                       holes=rng.randint(0, side))
            name = "many-body-%d/%s" % (len(sc["bodies"]), ppf)
        yield "%d:%s" % (k, name), sc


def periodic_run_scenes(seed, count, oracle):
    rng = random.Random("%s-live-periodic-run" % seed)
    k = 0
    while k < count:
        sc = ps.small_run_scene(rng)
        dense = oracle.run(dict(sc, snapshot_every=1))
        if dense is None:
            continue
        if any(ps.classify_periodic(ps.state_scene(sc, s))["knife"] for s in dense["snapshots"]):
            continue
        yield "%d:run-%d-bodies-%s" % (k, len(sc["bodies"]),
                                       "pp" if all(sc["box"]["periodic"]) else "pf"), sc
        k += 1


def call_bin(cmd, args, timeout):
    p = subprocess.run(cmd + args, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError("exit %d: %s" % (p.returncode, p.stderr.strip()[-300:]))
    return json.loads(p.stdout)


def compare_forces(ours, ref, tol):
    errs = []
    if len(ours.get("bodies", [])) != len(ref["bodies"]):
        return ["%d bodies in the output, LAMMPS %d" % (len(ours.get("bodies", [])),
                                                         len(ref["bodies"]))]
    fscale = max([1.0] + [abs(b[k]) for b in ref["bodies"] for k in ("fx", "fy")])
    tscale = max([1.0] + [abs(b["tz"]) for b in ref["bodies"]])
    for i, (a, b) in enumerate(zip(ours["bodies"], ref["bodies"])):
        for key, scale in (("fx", fscale), ("fy", fscale), ("tz", tscale)):
            d = abs(a[key] - b[key]) if math.isfinite(a[key]) else math.inf
            if not d <= tol * scale:
                errs.append("body %d %s: ours %r, LAMMPS %r, diff %.3e (tol %.3e)" % (
                    i, key, a[key], b[key], d, tol * scale))
    d = abs(ours["pe"] - ref["pe"]) if math.isfinite(ours["pe"]) else math.inf
    if not d <= tol * max(1.0, abs(ref["pe"])):
        errs.append("pe: ours %r, LAMMPS %r, diff %.3e" % (ours["pe"], ref["pe"], d))
    return errs


def compare_run(ours, ref, pos_tol, vel_tol, box=None):
    errs = []
    so, sr = ours.get("snapshots", []), ref["snapshots"]
    if [s["step"] for s in so] != [s["step"] for s in sr]:
        return ["snapshot steps %s, LAMMPS %s" % ([s["step"] for s in so][:8],
                                                 [s["step"] for s in sr][:8])]

    def chk(what, a, b, tol):
        d = abs(a - b) if math.isfinite(a) else math.inf
        if not d <= tol * max(1.0, abs(b)):
            errs.append("%s: ours %r, LAMMPS %r, diff %.3e" % (what, a, b, d))

    for s_o, s_r in zip(so, sr):
        st = s_r["step"]
        chk("step %d pe" % st, s_o["pe"], s_r["pe"], vel_tol)
        chk("step %d ke" % st, s_o["ke"], s_r["ke"], vel_tol)
        if len(s_o["bodies"]) != len(s_r["bodies"]):
            errs.append("step %d: %d bodies, LAMMPS %d" % (st, len(s_o["bodies"]),
                                                          len(s_r["bodies"])))
            break
        for i, (a, b) in enumerate(zip(s_o["bodies"], s_r["bodies"])):
            for c in (0, 1):
                if box is not None and box.per[c]:
                    L = box.prd[c]
                    ia = a.get("image", [0, 0])[c]
                    ib = b["image"][c]
                    # unwrapped centres (a wrap decided differently at round-off level moves
                    # the wrapped centre by L, not the unwrapped one)
                    chk("step %d body %d unwrapped center[%d]" % (st, i, c),
                        a["center"][c] + ia * L, b["center"][c] + ib * L, pos_tol)
                    if not box.lo[c] <= a["center"][c] < box.hi[c]:
                        errs.append("step %d body %d center[%d] = %r outside [%r, %r)" % (
                            st, i, c, a["center"][c], box.lo[c], box.hi[c]))
                    edge = pos_tol * max(1.0, L)
                    near = (b["center"][c] - box.lo[c] <= edge
                            or box.hi[c] - b["center"][c] <= edge)
                    if ia != ib and not near:
                        errs.append("step %d body %d image[%d]: ours %r, LAMMPS %r" % (
                            st, i, c, ia, ib))
                else:
                    chk("step %d body %d center[%d]" % (st, i, c), a["center"][c],
                        b["center"][c], pos_tol)
                chk("step %d body %d velocity[%d]" % (st, i, c), a["velocity"][c],
                    b["velocity"][c], vel_tol)
            chk("step %d body %d theta" % (st, i), a["theta"], b["theta"], pos_tol)
            chk("step %d body %d omega" % (st, i), a["omega"], b["omega"], vel_tol)
        if errs:
            break
    return errs


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", default="random", help="integer, or 'random'")
    ap.add_argument("--count", type=int, default=None,
                    help="scenes (default 50; with --periodic 20, or 1 with --trajectory)")
    ap.add_argument("--bin", required=True, help="the rapier-dem binary (or a command line)")
    ap.add_argument("--tol", type=float, default=1e-10)
    ap.add_argument("--trajectory", action="store_true", help="compare `run` trajectories")
    ap.add_argument("--periodic", action="store_true", help="periodic-box scenes (\"box\" key)")
    ap.add_argument("--engine", default="kernel", help="--engine for `run` (trajectory mode)")
    ap.add_argument("--pos-tol", type=float, default=1e-9)
    ap.add_argument("--vel-tol", type=float, default=1e-8)
    ap.add_argument("--keep", help="directory to save the scenes that failed")
    ap.add_argument("--timeout", type=float, default=300.0)
    a = ap.parse_args(argv)
    if a.count is None:
        a.count = (1 if a.trajectory else 20) if a.periodic else 50
    if a.seed == "random":
        seed = random.SystemRandom().randrange(1, 2 ** 31)
        print("seed %d" % seed, flush=True)
    else:
        seed = int(a.seed)
    cmd = shlex.split(a.bin)
    oracle = lo.Oracle()
    tmp = tempfile.mkdtemp(prefix="rdem_live_")
    passed = failed = 0
    if a.periodic:
        scenes = (periodic_run_scenes(seed, a.count, oracle) if a.trajectory
                  else periodic_forces_scenes(seed, a.count))
    else:
        scenes = run_scenes(seed, a.count, oracle) if a.trajectory else forces_scenes(seed, a.count)
    for name, sc in scenes:
        path = os.path.join(tmp, "scene.json")
        with open(path, "w") as fh:
            json.dump(sc, fh)
        ref = oracle.run(sc) if a.trajectory else oracle.forces(sc)
        if ref is None:
            print("SKIP %s: LAMMPS failed: %s" % (name, oracle.last_error), flush=True)
            continue
        try:
            if a.trajectory:
                ours = call_bin(cmd, ["run", path, "--engine", a.engine], a.timeout)
                errs = compare_run(ours, ref, a.pos_tol, a.vel_tol,
                                   ps.Box(sc) if lo.scene_box(sc) else None)
            else:
                ours = call_bin(cmd, ["forces", path], a.timeout)
                errs = compare_forces(ours, ref, a.tol)
        except Exception as e:  # crash, timeout, bad JSON, missing keys
            errs = ["%s: %s" % (type(e).__name__, e)]
        if errs:
            failed += 1
            print("FAIL seed %d scene %s: %s%s" % (seed, name, errs[0],
                                                   " (+%d more)" % (len(errs) - 1)
                                                   if len(errs) > 1 else ""), flush=True)
            if a.keep:
                os.makedirs(a.keep, exist_ok=True)
                fn = os.path.join(a.keep, "seed%d_%s.json" % (seed, name.split(":")[0]))
                with open(fn, "w") as fh:
                    json.dump({"name": name, "scene": sc, "lammps": ref}, fh)
        else:
            passed += 1
    oracle.close()
    try:
        os.remove(os.path.join(tmp, "scene.json"))
    except OSError:
        pass
    os.rmdir(tmp)
    print("%d passed, %d failed" % (passed, failed), flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
