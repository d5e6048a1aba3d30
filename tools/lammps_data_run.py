#!/usr/bin/env python3
"""Runs a LAMMPS input script of a rounded-polygon data file in LAMMPS 22 Jul 2025 and prints
the JSON that ``rapier-dem forces|run DATA --in IN`` prints for the same files:

    lammps_data_run.py forces IN                    ->  {"pe": E, "bodies": [{"fx","fy","tz"}]}
    lammps_data_run.py run IN --steps N --every K   ->  {"snapshots": [...]}

The script is executed command by command up to (not including) its first ``run``, in the
directory of IN (so that a relative ``read_data`` path works), with the log and the screen
output off.  The script itself must say how LAMMPS is to run for a comparison with rapier-dem:
``boundary f f p`` (open space), ``atom_modify map array sort 0 0.0`` (no spatial sorting: pairs
in file order), ``neighbor SKIN nsq`` with a skin that covers the motion, ``comm_modify vel
yes``.  rapier-dem ignores those commands, so the same file serves both programs.

``forces``: the script's ``fix ... gravity`` commands are removed (``rapier-dem forces`` holds no
gravity), then ``run 0``: f and torque of every atom and ``pe``.
``run``: ``run 0``, then ``run K pre no post no`` up to N steps (one continuous run), a snapshot
after each chunk: x, the synchronised velocity, omega = lz / izz and theta = the rotation since
step 0 (from the quaternions), ``pe`` and ``ke`` = sum of 1/2 m v^2 + 1/2 izz omega^2 over the
atoms (the test files give non-integrated atoms zero velocity).  izz is what LAMMPS itself
stores: read back from its own ``write_data`` at step 0.

Atoms are listed by increasing atom ID, as ``rapier-dem`` imports them.  Run it with the
python of the LAMMPS venv and ``LD_LIBRARY_PATH=<venv>/lib``.  Nothing of LAMMPS is used but
its documented Python interface.
"""

import argparse
import json
import math
import os
import re
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lammps_oracle import rotation_angle  # noqa: E402  (standard library only)


def logical_lines(text):
    """The commands of a script: `&` continuations joined, comments and blank lines kept."""
    out, acc = [], ""
    for raw in text.splitlines():
        acc += raw
        if acc.rstrip().endswith("&"):
            acc = acc.rstrip()[:-1] + " "
            continue
        out.append(acc)
        acc = ""
    if acc:
        out.append(acc)
    return out


def first_word(line):
    words = line.split("#", 1)[0].split()
    return words[0] if words else ""


def izz_from_write_data(path):
    """atom ID -> izz of LAMMPS's own write_data file (Bodies: id nint ndouble ints doubles)."""
    with open(path) as fh:
        lines = fh.read().splitlines()
    start = next(k for k, l in enumerate(lines) if l.strip() == "Bodies")
    tokens = []
    for l in lines[start + 1:]:
        if l.strip() and l.strip()[0].isalpha():
            break
        tokens += l.split("#", 1)[0].split()
    out, k = {}, 0
    while k < len(tokens):
        aid, nint, ndbl = int(tokens[k]), int(tokens[k + 1]), int(tokens[k + 2])
        k += 3 + nint
        out[aid] = float(tokens[k + 2])  # ixx iyy izz ...
        k += ndbl
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mode", choices=["forces", "run"])
    ap.add_argument("input")
    ap.add_argument("--steps", type=int, default=0)
    ap.add_argument("--every", type=int, default=1)
    a = ap.parse_args()

    import lammps
    from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY

    path = os.path.abspath(a.input)
    with open(path) as fh:
        cmds = logical_lines(fh.read())
    before_run = []
    for c in cmds:
        if first_word(c) == "run":
            break
        before_run.append(c)
    gravity = []
    for c in before_run:
        m = re.match(r"\s*fix\s+(\S+)\s+\S+\s+gravity\b", c.split("#", 1)[0])
        if m:
            gravity.append(m.group(1))

    tmp = tempfile.mkdtemp(prefix="rdem_data_run_")
    os.chdir(os.path.dirname(path))
    lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        for c in before_run:
            if first_word(c):
                lmp.command(c)
        if a.mode == "forces":
            for f in gravity:
                if lmp.has_id("fix", f):
                    lmp.command("unfix %s" % f)
        lmp.command("compute rdem_q all property/atom quatw quati quatj quatk")
        lmp.command("thermo_style custom step pe")
        lmp.command("thermo_modify norm no")
        lmp.command("thermo 0")
        lmp.command("run 0")
        nlocal = lmp.extract_global("nlocal")
        ids = lmp.extract_atom("id")
        order = sorted(range(nlocal), key=lambda k: int(ids[k]))

        if a.mode == "forces":
            f = lmp.extract_atom("f")
            t = lmp.extract_atom("torque")
            out = {"pe": lmp.get_thermo("pe"),
                   "bodies": [{"fx": f[k][0], "fy": f[k][1], "tz": t[k][2]} for k in order]}
            print(json.dumps(out))
            return

        wd = os.path.join(tmp, "izz.data")
        lmp.command('write_data "%s"' % wd)
        izz_by_id = izz_from_write_data(wd)

        def state():
            ids = lmp.extract_atom("id")
            order = sorted(range(lmp.extract_global("nlocal")), key=lambda k: int(ids[k]))
            x = lmp.extract_atom("x")
            v = lmp.extract_atom("v")
            am = lmp.extract_atom("angmom")
            m = lmp.extract_atom("rmass")
            q = lmp.extract_compute("rdem_q", LMP_STYLE_ATOM, LMP_TYPE_ARRAY)
            return [(int(ids[k]), (x[k][0], x[k][1]), (v[k][0], v[k][1]), am[k][2],
                     (q[k][0], q[k][1], q[k][2], q[k][3]), m[k]) for k in order]

        raw = [(0, lmp.get_thermo("pe"), state())]
        done = 0
        while done < a.steps:
            k = min(a.every, a.steps - done)
            lmp.command("run %d pre no post no" % k)
            done += k
            raw.append((done, lmp.get_thermo("pe"), state()))

        q0 = {s[0]: s[4] for s in raw[0][2]}
        prev = {s[0]: 0.0 for s in raw[0][2]}
        dt = lmp.extract_global("dt")
        snaps = []
        for step, pe, st in raw:
            bodies, ke = [], 0.0
            for aid, (x, y), (vx, vy), lz, q, mass in st:
                izz = izz_by_id[aid]
                w = lz / izz
                phi = 0.0
                if step:
                    phi = rotation_angle(q, q0[aid])
                    phi += 2.0 * math.pi * round((prev[aid] - phi) / (2.0 * math.pi))
                prev[aid] = phi
                ke += 0.5 * mass * (vx * vx + vy * vy) + 0.5 * izz * w * w
                bodies.append({"center": [x, y], "theta": phi, "velocity": [vx, vy],
                               "omega": w})
            snaps.append({"step": step, "time": step * dt, "pe": pe, "ke": ke,
                          "bodies": bodies})
        print(json.dumps({"snapshots": snaps}))
    finally:
        lmp.close()
        for name in os.listdir(tmp):
            os.remove(os.path.join(tmp, name))
        os.rmdir(tmp)


if __name__ == "__main__":
    main()
