#!/usr/bin/env python3
"""The benchmark table and scaling data of BENCHMARKS.md: every bench scene with LAMMPS and
rapier-dem in the same run (kernel on 1 and 2 threads, the Rapier engine on 1 thread with either rotation rule, and on
2 threads from 2,048 bodies).

    python3 tools/bench_scaling.py [--bin target/release/rapier-dem] [--out docs/bench/results.json]
                                   [--scale 1.0] [--only NAME ...] [--no-lammps]

Needs the bench scenes (`python3 tools/gen_bench_scenes.py --big`) and the LAMMPS venv
(`.venv-lammps`, see tools/README.md). Steps per scene are chosen so that a kernel run lasts
0.3-0.5 s (`--scale` multiplies them). Each measurement is the best of `--repeat` runs
(default 5), LAMMPS and rapier-dem interleaved: this machine's speed drifts, and its quiet
spells are short, so many short runs measure better than a few long ones.
Writes the JSON results and prints the Markdown table of `tools/bench_table.py`; `tools/plot_scaling.py` draws the plot.
"""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import bench_table  # noqa: E402
import bench_vs_lammps as bvl  # noqa: E402

# (scene, family, bodies label, steps at scale 1, rapier engine too)
SCENES = [
    ("squares_32", "squares", 32, 10000, False),
    ("squares_512", "squares", 512, 4000, False),
    ("squares_8192", "squares", 8192, 400, False),
    ("pile_1000", "pile", 1000, 3000, True),
    ("pile_10000", "pile", 10000, 300, True),
    ("pile_100000", "pile", 100000, 30, False),
    ("lattice_1024", "lattice", 1024, 800, True),
    ("lattice_10000", "lattice", 10000, 80, True),
    ("lattice_100000", "lattice", 100000, 12, False),
    ("hopper_2000", "hopper", 2000, 1500, True),
    ("hopper_20000", "hopper", 20000, 120, True),
]


def ours(binary, path, engine, steps, threads, rotation="richardson"):
    out = subprocess.run([binary, "bench", path, "--engine", engine, "--steps", str(steps),
                          "--threads", str(threads), "--rotation", rotation],
                         capture_output=True, text=True, check=True).stdout
    rate = float(re.search(r"body-steps/s: (\S+)", out).group(1))
    mem = re.search(r"state memory: (\S+) MB \((\d+) bytes/body", out)
    split = re.search(r"split: force stage (\S+) ms/step, Rapier step (\S+) ms/step, rotation update (\S+)", out)
    r = {"rate": rate}
    if mem:
        r["state_mb"], r["bytes_per_body"] = float(mem.group(1)), int(mem.group(2))
    if split:
        r["split_ms"] = [float(split.group(k)) for k in (1, 2, 3)]
    return r


def best(runs):
    return max(runs, key=lambda r: r["rate"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default=os.path.join(REPO, "target", "release", "rapier-dem"))
    ap.add_argument("--out", default=os.path.join(REPO, "docs", "bench", "results.json"))
    ap.add_argument("--scale", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--only", nargs="*")
    ap.add_argument("--no-lammps", action="store_true")
    a = ap.parse_args()
    rows = []
    for name, family, n, steps, rapier in SCENES:
        if a.only and name not in a.only:
            continue
        path = os.path.join(REPO, "benches", "scenes", name + ".json")
        if not os.path.exists(path):
            print("skipping %s (run tools/gen_bench_scenes.py --big)" % name, file=sys.stderr)
            continue
        steps = max(1, int(steps * a.scale))
        bodies = len(json.load(open(path))["bodies"])
        runs = {"lammps": [], "k1": [], "k2": [], "rapier": [], "rapier_rot": [], "rapier2": []}
        d = tempfile.mkdtemp(prefix="bench-scaling-")
        inp = None if a.no_lammps else bvl.export_lammps(path, d, steps, binary=a.bin)
        # Tiny scenes run for a fraction of a second: more repeats.
        for _ in range(a.repeat * (4 if bodies < 100 else 1)):
            if inp:
                rate, _t = bvl.run_lammps(inp)
                runs["lammps"].append({"rate": rate})
            runs["k1"].append(ours(a.bin, path, "kernel", steps, 1))
            runs["k2"].append(ours(a.bin, path, "kernel", steps, 2))
            if rapier:
                runs["rapier"].append(ours(a.bin, path, "rapier", steps, 1))
                runs["rapier_rot"].append(ours(a.bin, path, "rapier", steps, 1, "rapier"))
                if bodies >= 2048:
                    runs["rapier2"].append(ours(a.bin, path, "rapier", steps, 2))
        row = {"scene": name, "family": family, "bodies": bodies, "steps": steps}
        for k, v in runs.items():
            if v:
                row[k] = best(v)
        rows.append(row)
        print(json.dumps(row), file=sys.stderr)
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    meta = {"machine": machine(), "binary": a.bin, "repeat": a.repeat}
    with open(a.out, "w") as f:
        json.dump({"meta": meta, "rows": rows}, f, indent=1)
    bench_table.print_table([rows])


def machine():
    try:
        model = [line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")]
        return "%d x %s" % (len(model), model[0])
    except OSError:
        return "unknown"


if __name__ == "__main__":
    main()
