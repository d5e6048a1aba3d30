#!/usr/bin/env python3
"""Live parity check against the LAMMPS-develop oracle: fresh cases, oracle versus the Rust CLI.

    python3 tools/live_develop.py --seed random --count 100 --bin target/release/rapier-dem \\
        --sequences 4 --trajectories 2
    python3 tools/live_develop.py --seed 7 --count 50 --bin "python3 tools/develop_oracle.py" \\
        --sequences 2 --trajectories 1          # the oracle against itself
    python3 tools/live_develop.py --self-test  # the comparison code against perturbed answers
    python3 tools/live_develop.py --fixtures tests/fixtures/lammps-develop --bin BIN

Cases are generated from the seed with the fixture generator (tools/gen_develop_fixtures.py,
scenes with "model": "lammps-develop"): `--count` forces cases (80 % two-body over every
placement, regime and shape pair of the fixture schedule, 20 % many-body packings of 3-30
bodies, history on or off), `--sequences` history sequences (one of the four fixture kinds
with fresh parameters, 200-520 states) and `--trajectories` run scenes (6-20 bodies falling
on a fixed floor, gravity, history, 1000 steps).  Every state is checked for knife edges
(tools/develop_law.py) before it is used.

The oracle is `$ORACLE_BIN_DIR/oracle` or `--oracle-dir DIR/oracle` (built into
target/oracle-develop from the shared sources if neither is given and it is missing).  BIN is
called as `BIN forces FILE`, `BIN sequence FILE` and `BIN run FILE --engine E` for each of
`--engines` (default kernel,rapier); it must print the rapier-dem formats (work as "w_ja",
"w_diss"; the oracle's "w": [w_ja, w_diss] is compared with them).

Tolerances: forces (fx, fy together), torques, pe, w_ja and w_diss each within `--tol`
(1e-10) times max(1, largest |oracle value| of that quantity in the case, over all frames of a
sequence); trajectories up to step `--max-step` (1000): centre and theta within `--pos-tol`
(1e-9), velocity, omega, pe, ke, w_ja, w_diss within `--vel-tol` (1e-8), each times
max(1, |oracle value|).  `--fixtures DIR` replays the stored fixtures of
tools/gen_develop_fixtures.py instead of fresh cases (same comparisons).  One line per failure, then exactly `N passed, M failed`; exit status
1 if any failed.
"""

import argparse
import json
import math
import os
import random
import shlex
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import develop_law as dl  # noqa: E402
import develop_oracle as do  # noqa: E402
import gen_develop_fixtures as gf  # noqa: E402
import gen_scenes as gs  # noqa: E402

rnd = gs.rnd


# ============================================================================================
# fresh cases
# ============================================================================================

def forces_cases(seed, count):
    rng = random.Random("%s-live-develop-forces" % seed)
    sched = gf.two_body_schedule()
    st = gf.Stats()
    for k in range(count):
        if rng.random() < 0.8:
            pl, reg, kA, kB = sched[rng.randrange(len(sched))]
            sc, ev, kinds = gf.gen_two_body_case(rng, pl, reg, kA, kB, st)
            yield "%d:%s/%s:%s" % (k, pl, reg, "-".join(kinds)), sc
        else:
            n = rng.randint(3, 30)
            params = gs.random_params(rng)
            if params["cutoff"] == 0.0 and rng.random() < 0.7:
                params["cutoff"] = rnd(rng.uniform(0.05, 0.3))
            history = gf.random_history(rng, params["k_n"])
            pcs = gf.random_pair_coeff(rng, history)
            bodies = gf.gen_packing(rng, n, st, params, history,
                                    spacing=rng.uniform(0.95, 1.3), pair_coeff=pcs)
            yield "%d:many-body-%d" % (k, n), gf.scene_of(params, bodies, pcs, history)


def sequence_cases(seed, count):
    rng = random.Random("%s-live-develop-seq" % seed)
    st = gf.Stats()
    for k in range(count):
        name, builder = gf.SEQUENCES[k % len(gf.SEQUENCES)] if k < len(gf.SEQUENCES) else \
            gf.SEQUENCES[rng.randrange(len(gf.SEQUENCES))]
        nstates = rng.randint(200, 520)
        for _ in range(10):
            res = builder(rng, nstates)
            sscene = gf.seq_scene(res[0])
            labels, knife = gf.check_states(sscene, res[1], st, name)
            if not knife:
                break
        else:
            continue
        yield "seq%d:%s-%d" % (k, name, nstates), {"scene": sscene, "states": res[1],
                                                   "setup_first": True}


def small_run_scene(rng, st, steps=1000):
    n = rng.randint(6, 20)
    params = {"c_n": rnd(rng.uniform(0.3, 1.5)), "c_t": rnd(rng.uniform(0.1, 0.6)),
              "mu": rnd(rng.uniform(0.1, 0.6)), "delta_ua": rnd(rng.uniform(0.1, 0.6)),
              "cutoff": rnd(rng.uniform(0.03, 0.15)), "k_n": rnd(rng.uniform(500, 1500)),
              "k_na": rnd(rng.uniform(0.0, 8.0))}
    history = {} if rng.random() < 0.5 else {"k_t": rnd(params["k_n"] * rng.uniform(0.2, 0.4))}
    cols = int(math.ceil(math.sqrt(n)))
    spacing = 1.15
    rows = int(math.ceil(n / float(cols)))
    base = [gf.floor_body(hw=0.5 * cols * spacing + 1.5, hh=0.3, x=0.0,
                          y=rnd(-0.5 * rows * spacing - rng.uniform(0.5, 0.8)))]
    bodies = gf.gen_packing(rng, n, st, params, history, spacing=spacing, base=base,
                            rr_range=(0.1, 0.2), size_range=(0.3, 0.42), jitter=0.06,
                            velocity_scale=0.3, omega_scale=1.0, min_rel_R=-0.2, cols=cols)
    pcs = gf.random_pair_coeff(rng, history)
    return gf.scene_of(params, bodies, pcs, history, gravity=[0.0, -rnd(rng.uniform(0.5, 2.0))],
                       steps=steps, dt=1e-3, snapshot_every=100)


def run_cases(seed, count):
    rng = random.Random("%s-live-develop-run" % seed)
    st = gf.Stats()
    k = 0
    while k < count:
        sc = small_run_scene(rng, st)
        dense = do.run(dict(sc, snapshot_every=1))
        clean = True
        for snap in dense["snapshots"]:
            state = [{"center": b["center"], "theta": b["theta"], "velocity": b["velocity"],
                      "omega": b["omega"]} for b in snap["bodies"]]
            ev = dl.evaluate(gf.state_scene(sc, state))
            if ev.knife or ev.touch:
                clean = False
                break
        if not clean:
            continue
        yield "run%d:%d-bodies" % (k, len(sc["bodies"])), sc
        k += 1


# ============================================================================================
# comparison
# ============================================================================================

def _w(d, setup=False):
    """(w_ja, w_diss) of an oracle ("w") or rapier-dem ("w_ja", "w_diss") answer.

    `rapier-dem forces` prints exactly {"pe", "bodies"} (the scene-format contract): one setup
    evaluation does no work, so with `setup` absent keys count as (0, 0), which the oracle's
    "w" must then equal."""
    if "w" in d:
        return d["w"][0], d["w"][1]
    if setup and "w_ja" not in d and "w_diss" not in d:
        return 0.0, 0.0
    return d["w_ja"], d["w_diss"]


def _finite(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def compare_frames(ours, ref, tol, what="frame"):
    """Compare lists of force frames ({"pe", "bodies", w}); scale per quantity over all."""
    errs = []
    if len(ours) != len(ref):
        return ["%d %ss, oracle %d" % (len(ours), what, len(ref))]
    fs = max([1.0] + [abs(b[k]) for f in ref for b in f["bodies"] for k in ("fx", "fy")])
    ts = max([1.0] + [abs(b["tz"]) for f in ref for b in f["bodies"]])
    ps = max([1.0] + [abs(f["pe"]) for f in ref])
    ws = [max([1.0] + [abs(_w(f)[q]) for f in ref]) for q in (0, 1)]

    def chk(label, a, b, scale):
        d = abs(a - b) if _finite(a) else math.inf
        if not d <= tol * scale:
            errs.append("%s: ours %r, oracle %r, diff %.3e (tol %.3e)" % (
                label, a, b, d, tol * scale))

    for k, (fo, fr) in enumerate(zip(ours, ref)):
        pre = "%s %d " % (what, k) if len(ref) > 1 else ""
        try:
            if len(fo["bodies"]) != len(fr["bodies"]):
                errs.append("%s%d bodies, oracle %d" % (pre, len(fo["bodies"]), len(fr["bodies"])))
                continue
            for i, (a, b) in enumerate(zip(fo["bodies"], fr["bodies"])):
                chk("%sbody %d fx" % (pre, i), a["fx"], b["fx"], fs)
                chk("%sbody %d fy" % (pre, i), a["fy"], b["fy"], fs)
                chk("%sbody %d tz" % (pre, i), a["tz"], b["tz"], ts)
            chk("%spe" % pre, fo["pe"], fr["pe"], ps)
            wo, wr = _w(fo, setup=(what == "forces")), _w(fr)
            chk("%sw_ja" % pre, wo[0], wr[0], ws[0])
            chk("%sw_diss" % pre, wo[1], wr[1], ws[1])
        except (KeyError, TypeError, IndexError) as e:
            errs.append("%sbad output: %s %s" % (pre, type(e).__name__, e))
    return errs


def compare_run(ours, ref, pos_tol, vel_tol, max_step=1000):
    errs = []
    try:
        so = [s for s in ours["snapshots"] if s["step"] <= max_step]
    except (KeyError, TypeError) as e:
        return ["bad output: %s %s" % (type(e).__name__, e)]
    sr = [s for s in ref["snapshots"] if s["step"] <= max_step]
    if [s["step"] for s in so] != [s["step"] for s in sr]:
        return ["snapshot steps %s, oracle %s" % ([s["step"] for s in so][:8],
                                                 [s["step"] for s in sr][:8])]

    def chk(label, a, b, tol):
        d = abs(a - b) if _finite(a) else math.inf
        if not d <= tol * max(1.0, abs(b)):
            errs.append("%s: ours %r, oracle %r, diff %.3e" % (label, a, b, d))

    for s_o, s_r in zip(so, sr):
        st = s_r["step"]
        try:
            chk("step %d time" % st, s_o["time"], s_r["time"], pos_tol)
            chk("step %d pe" % st, s_o["pe"], s_r["pe"], vel_tol)
            chk("step %d ke" % st, s_o["ke"], s_r["ke"], vel_tol)
            wo, wr = _w(s_o), _w(s_r)
            chk("step %d w_ja" % st, wo[0], wr[0], vel_tol)
            chk("step %d w_diss" % st, wo[1], wr[1], vel_tol)
            if len(s_o["bodies"]) != len(s_r["bodies"]):
                errs.append("step %d: %d bodies, oracle %d" % (st, len(s_o["bodies"]),
                                                              len(s_r["bodies"])))
                break
            for i, (a, b) in enumerate(zip(s_o["bodies"], s_r["bodies"])):
                for c in (0, 1):
                    chk("step %d body %d center[%d]" % (st, i, c), a["center"][c],
                        b["center"][c], pos_tol)
                    chk("step %d body %d velocity[%d]" % (st, i, c), a["velocity"][c],
                        b["velocity"][c], vel_tol)
                chk("step %d body %d theta" % (st, i), a["theta"], b["theta"], pos_tol)
                chk("step %d body %d omega" % (st, i), a["omega"], b["omega"], vel_tol)
        except (KeyError, TypeError, IndexError) as e:
            errs.append("step %d: bad output: %s %s" % (st, type(e).__name__, e))
        if errs:
            break
    return errs


# ============================================================================================
# self-test of the comparison code
# ============================================================================================

def self_test():
    """The comparison functions against perturbed oracle answers: within the tolerance passes,
    beyond it fails, missing keys, NaN, wrong counts fail."""
    rng = random.Random(1)
    sc = next(forces_cases(3, 1))[1]
    ref = do.forces(sc)
    cli = do.to_cli(ref)
    seq = next(sequence_cases(3, 1))[1]
    seq = dict(seq, states=seq["states"][:60])
    sref = do.sequence(seq)
    scli = do.to_cli(sref)
    rsc = dict(next(run_cases(3, 1))[1], steps=300)
    rref = do.run(rsc)
    rcli = do.to_cli(rref)
    results = []

    def expect(name, errs, fail):
        ok = bool(errs) == fail
        results.append(ok)
        print("%s %s: %s" % ("ok  " if ok else "FAIL", name,
                             errs[0] if errs else "no difference reported"))

    def cp(x):
        return json.loads(json.dumps(x))

    expect("forces: oracle vs itself", compare_frames([cli], [ref], 1e-10), False)
    fs = max([1.0] + [abs(b[k]) for b in ref["bodies"] for k in ("fx", "fy")])
    for fac, fail in ((0.5, False), (2.0, True)):
        o = cp(cli)
        o["bodies"][1]["fy"] += fac * 1e-10 * fs
        expect("forces: fy off by %.1f tol" % fac, compare_frames([o], [ref], 1e-10), fail)
    o = cp(cli)
    o["bodies"][0]["tz"] = float("nan")
    expect("forces: NaN torque", compare_frames([o], [ref], 1e-10), True)
    o = cp(cli)
    del o["w_diss"]
    expect("forces: missing w_diss", compare_frames([o], [ref], 1e-10), True)
    o = cp(cli)
    o["bodies"].pop()
    expect("forces: a body missing", compare_frames([o], [ref], 1e-10), True)
    o = cp(cli)
    o["pe"] += 3e-10 * max(1.0, abs(ref["pe"]))
    expect("forces: pe off by 3 tol", compare_frames([o], [ref], 1e-10), True)
    expect("sequence: oracle vs itself", compare_frames(scli["frames"], sref["frames"], 1e-10,
                                                        "frame"), False)
    o = cp(scli)
    k = rng.randrange(1, len(o["frames"]))
    ws = max([1.0] + [abs(f["w"][1]) for f in sref["frames"]])
    o["frames"][k]["w_diss"] += 2e-10 * ws
    expect("sequence: w_diss of frame %d off by 2 tol" % k,
           compare_frames(o["frames"], sref["frames"], 1e-10, "frame"), True)
    o = cp(scli)
    o["frames"].pop()
    expect("sequence: a frame missing", compare_frames(o["frames"], sref["frames"], 1e-10,
                                                       "frame"), True)
    expect("run: oracle vs itself", compare_run(rcli, rref, 1e-9, 1e-8), False)
    for key, idx, tol, fac, fail in (("center", 0, 1e-9, 0.5, False), ("center", 1, 1e-9, 2.0, True),
                                     ("theta", None, 1e-9, 2.0, True),
                                     ("omega", None, 1e-8, 2.0, True),
                                     ("velocity", 0, 1e-8, 0.5, False)):
        o = cp(rcli)
        b = o["snapshots"][-1]["bodies"][-1]
        ref_b = rref["snapshots"][-1]["bodies"][-1]
        val = ref_b[key][idx] if idx is not None else ref_b[key]
        delta = fac * tol * max(1.0, abs(val))
        if idx is None:
            b[key] += delta
        else:
            b[key][idx] += delta
        expect("run: %s%s of the last snapshot off by %.1f tol" % (
            key, "" if idx is None else "[%d]" % idx, fac), compare_run(o, rref, 1e-9, 1e-8),
            fail)
    o = cp(rcli)
    o["snapshots"][1]["w_ja"] = 1.0
    expect("run: w_ja wrong", compare_run(o, rref, 1e-9, 1e-8), True)
    o = cp(rcli)
    o["snapshots"].pop()
    expect("run: a snapshot missing", compare_run(o, rref, 1e-9, 1e-8), True)
    o = cp(rcli)
    o["snapshots"][-1]["bodies"][0]["center"][0] += 1.0
    expect("run: difference after --max-step ignored",
           compare_run(o, rref, 1e-9, 1e-8, max_step=rref["snapshots"][-2]["step"]), False)
    npass = sum(results)
    print("%d passed, %d failed" % (npass, len(results) - npass))
    return 0 if all(results) else 1


def fixture_cases(d):
    """(mode, name, case, expected) of the stored fixtures in directory d."""
    for fn in ("two_body.json", "many_body.json"):
        p = os.path.join(d, fn)
        if os.path.exists(p):
            with open(p) as fh:
                for c in json.load(fh):
                    yield "forces", "%s:%s" % (fn, c["name"]), c["scene"], c["expected"]
    for sub, mode, key in (("sequences", "sequence", "sequence"), ("trajectories", "run", "scene")):
        p = os.path.join(d, sub)
        if os.path.isdir(p):
            for fn in sorted(os.listdir(p)):
                if fn.endswith(".json"):
                    with open(os.path.join(p, fn)) as fh:
                        c = json.load(fh)
                    yield mode, "%s/%s" % (sub, fn), c[key], c["expected"]


# ============================================================================================

def call_bin(cmd, args, timeout):
    p = subprocess.run(cmd + args, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError("exit %d: %s" % (p.returncode, p.stderr.strip()[-300:]))
    return json.loads(p.stdout)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", default="random", help="integer, or 'random'")
    ap.add_argument("--count", type=int, default=50, help="forces cases")
    ap.add_argument("--sequences", type=int, default=0, help="history sequences")
    ap.add_argument("--trajectories", type=int, default=0, help="run trajectories")
    ap.add_argument("--bin", help="the rapier-dem binary (or a command line)")
    ap.add_argument("--engines", default="kernel,rapier", help="engines for `run`")
    ap.add_argument("--oracle-dir", help="directory of the built oracle "
                    "(default $ORACLE_BIN_DIR, else target/oracle-develop)")
    ap.add_argument("--tol", type=float, default=1e-10)
    ap.add_argument("--pos-tol", type=float, default=1e-9)
    ap.add_argument("--vel-tol", type=float, default=1e-8)
    ap.add_argument("--max-step", type=int, default=1000)
    ap.add_argument("--keep", help="directory to save the failing cases with the oracle answer")
    ap.add_argument("--timeout", type=float, default=600.0)
    ap.add_argument("--fixtures", help="replay the fixtures in this directory instead")
    ap.add_argument("--self-test", action="store_true",
                    help="test the comparison code against perturbed oracle answers")
    a = ap.parse_args(argv)
    if a.oracle_dir:
        do.set_bin_dir(a.oracle_dir)
    if a.self_test:
        return self_test()
    if not a.bin:
        ap.error("--bin is required")
    if a.fixtures:
        seed = 0
    elif a.seed == "random":
        seed = random.SystemRandom().randrange(1, 2 ** 31)
        print("seed %d" % seed, flush=True)
    else:
        seed = int(a.seed)
    cmd = shlex.split(a.bin)
    engines = [e for e in a.engines.split(",") if e]
    tmp = tempfile.mkdtemp(prefix="rdem_live_develop_")
    passed = failed = 0

    def report(name, errs, case, ref):
        nonlocal passed, failed
        if errs:
            failed += 1
            print("FAIL seed %d %s: %s%s" % (seed, name, errs[0], " (+%d more)" % (
                len(errs) - 1) if len(errs) > 1 else ""), flush=True)
            if a.keep:
                os.makedirs(a.keep, exist_ok=True)
                fn = os.path.join(a.keep, "seed%d_%s.json" % (
                    seed, name.split(":")[0].replace(" ", "_")))
                with open(fn, "w") as fh:
                    json.dump({"name": name, "case": case, "oracle": ref}, fh)
        else:
            passed += 1

    try:
        path = os.path.join(tmp, "case.json")
        if a.fixtures:
            items = fixture_cases(a.fixtures)
        else:
            items = ((mode, name, case, None) for mode, gen in (
                ("forces", forces_cases(seed, a.count)),
                ("sequence", sequence_cases(seed, a.sequences)),
                ("run", run_cases(seed, a.trajectories))) for name, case in gen)
        for mode, name, case, ref in items:
            with open(path, "w") as fh:
                json.dump(case, fh)
            if ref is None:
                st, ref, err = do.call(mode, case)
                if st != 0:
                    print("SKIP %s: the oracle failed (%d): %s" % (name, st, err.strip()),
                          flush=True)
                    continue
            if mode == "run":
                for eng in engines:
                    try:
                        ours = call_bin(cmd, ["run", path, "--engine", eng], a.timeout)
                        errs = compare_run(ours, ref, a.pos_tol, a.vel_tol, a.max_step)
                    except Exception as e:  # crash, timeout, bad JSON
                        errs = ["%s: %s" % (type(e).__name__, e)]
                    report("%s --engine %s" % (name, eng), errs, case, ref)
                continue
            try:
                ours = call_bin(cmd, [mode, path], a.timeout)
                if mode == "forces":
                    errs = compare_frames([ours], [ref], a.tol, "forces")
                else:
                    errs = compare_frames(ours.get("frames", []), ref["frames"], a.tol)
            except Exception as e:
                errs = ["%s: %s" % (type(e).__name__, e)]
            report(name, errs, case, ref)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("%d passed, %d failed" % (passed, failed), flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
