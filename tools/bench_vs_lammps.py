#!/usr/bin/env python3
"""Runs LAMMPS 22 Jul 2025 and rapier-dem on the same scene, in the same run, and prints the
body-steps per second of each and their ratio.

    python3 tools/bench_vs_lammps.py SCENE.json [--steps S] [--bin target/release/rapier-dem]
                                     [--engine kernel|rapier] [--threads N] [--keep DIR]

LAMMPS side: the scene exported as a data file + input by `BIN export-lammps` (through
`export_lammps`; the verb also serves on its own to run a scene on a cluster with MPI LAMMPS),
`fix nve/body` + `fix enforce2d`, one MPI rank, `neighbor SKIN bin` with
SKIN = max(rr_i + rr_j) + cutoff + 0.1 (LAMMPS's neighbour cutoff leaves out the rounded radii
and the cutoff, so a smaller skin silently drops pairs), `boundary f f p`. The time is
LAMMPS's own "Loop time". rapier-dem side: `rapier-dem bench SCENE --engine E --steps S
[--threads N]`, which prints body-steps/s.
"""

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import lammps_oracle as lo  # noqa: E402


DEFAULT_BIN = os.path.join(os.path.dirname(HERE), "target", "release", "rapier-dem")


def export_lammps(scene, out_dir, steps, binary=None):
    """Writes data.scene and in.scene (run `steps` steps) into out_dir; returns the input path.

    `scene` is a scene file path or a scene dict; the files are written by
    `BINARY export-lammps SCENE out_dir --steps steps` (default binary: DEFAULT_BIN).
    """
    binary = binary or DEFAULT_BIN
    tmp = None
    if isinstance(scene, dict):
        fd, tmp = tempfile.mkstemp(prefix="bench-scene-", suffix=".json")
        with os.fdopen(fd, "w") as f:
            json.dump(scene, f)
        path = tmp
    else:
        path = scene
    try:
        r = subprocess.run([binary, "export-lammps", path, out_dir, "--steps", str(steps)],
                           capture_output=True, text=True)
    finally:
        if tmp:
            os.remove(tmp)
    if r.returncode != 0:
        raise RuntimeError("%s export-lammps failed (exit %d): %s"
                           % (binary, r.returncode, r.stderr.strip()))
    return os.path.join(out_dir, "in.scene")


def run_lammps(inp):
    lmp = os.path.join(lo.venv_dir(), "bin", "lmp")
    out = subprocess.run([lmp, "-in", inp, "-log", "none", "-nocite"], env=lo.venv_env(),
                         capture_output=True, text=True, check=True).stdout
    m = re.search(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", out)
    if not m:
        raise RuntimeError("no loop time in LAMMPS output:\n" + out[-2000:])
    t, _, steps, atoms = float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))
    return atoms * steps / t, t


def run_ours(binary, path, engine, steps, threads, rotation="richardson"):
    cmd = [binary, "bench", path, "--engine", engine, "--steps", str(steps), "--rotation", rotation]
    if threads:
        cmd += ["--threads", str(threads)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    m = re.search(r"body-steps/s[^0-9]*([0-9.eE+-]+)", out)
    if not m:
        raise RuntimeError("no body-steps/s in rapier-dem output:\n" + out)
    return float(m.group(1)), out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--bin", default=DEFAULT_BIN)
    ap.add_argument("--engine", default="kernel")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--rotation", default="richardson", help="rotation rule of the Rapier engines")
    ap.add_argument("--keep", help="directory to keep the LAMMPS data file and input in")
    a = ap.parse_args()
    scene = json.load(open(a.scene))
    d = a.keep or tempfile.mkdtemp(prefix="bench-lammps-")
    inp = export_lammps(a.scene, d, a.steps, binary=a.bin)
    lammps_rate, lt = run_lammps(inp)
    ours_rate, _ = run_ours(a.bin, a.scene, a.engine, a.steps, a.threads, a.rotation)
    n = len(scene["bodies"])
    print("scene %s: %d bodies, %d steps" % (os.path.basename(a.scene), n, a.steps))
    print("LAMMPS 2025 (1 proc):  %.3e body-steps/s (loop %.2f s)" % (lammps_rate, lt))
    print("rapier-dem %-10s  %.3e body-steps/s%s" % (a.engine, ours_rate,
                                                     " (%d threads)" % a.threads if a.threads else ""))
    print("ratio rapier-dem / LAMMPS: %.2f" % (ours_rate / lammps_rate))


if __name__ == "__main__":
    main()
