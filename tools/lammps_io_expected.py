#!/usr/bin/env python3
"""What LAMMPS 22 Jul 2025 makes of tests/data/lammps/{data,in}.mixed, for tests/lammps_io.rs.

    python3 tools/lammps_io_expected.py [--out tests/data/lammps/expected.mixed.json]

Runs ``in.mixed`` (``-var steps 0``: ``run 0``) in a temporary directory through the LAMMPS
Python module of the venv (``$LAMMPS_VENV``, default ``<repo>/.venv-lammps``; re-executes
itself with that venv's python and ``LD_LIBRARY_PATH=<venv>/lib`` when ``lammps`` is not
importable) and writes, per atom in LAMMPS's local order: position, image flags, velocity,
angular momentum, mass, radius, quaternion, force (gravity only: the script's bodies do not
touch, checked), the space-frame vertex positions of ``compute body/local``, the izz that
``write_data`` writes back, and the angular velocity measured two ways:

* ``omega_temp``: from ``compute temp/body dof rotate`` of a one-atom group (extra dof 0), which
  is 2·KE_rot = omega·L for a rotation about z, so omega = T / lz;
* ``omega_rotation``: the angle swept by vertex 0 over 1000 steps of dt = 1e-5 of fix nve/body,
  divided by the time (not for the disk, whose vertex is its centre).

Deterministic; the numbers are written with Python's repr (round trip). Standard library only
in the parent; no LAMMPS source is used.
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
DATA_DIR = os.path.join(REPO, "tests", "data", "lammps")
GUARD = "RAPIER_DEM_LAMMPS_IO_REEXEC"


def venv_dir():
    return os.environ.get("LAMMPS_VENV") or os.path.join(REPO, ".venv-lammps")


def ensure_lammps():
    try:
        import lammps  # noqa: F401
        return
    except Exception:
        pass
    if os.environ.get(GUARD):
        sys.exit("cannot import lammps, even with the venv python")
    venv = venv_dir()
    python = os.path.join(venv, "bin", "python")
    if not os.path.exists(python):
        sys.exit(f"no LAMMPS venv at {venv} (set LAMMPS_VENV)")
    env = dict(os.environ)
    lib = os.path.join(venv, "lib")
    env["LD_LIBRARY_PATH"] = lib + (":" + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
    env[GUARD] = "1"
    sys.exit(subprocess.call([python, os.path.abspath(__file__)] + sys.argv[1:], env=env))


def written_izz(path):
    """izz of each body in a write_data file (atom-ID -> izz)."""
    lines = open(path).read().splitlines()
    k = next(i for i, l in enumerate(lines) if l.strip() == "Bodies") + 2
    out = {}
    while k < len(lines) and lines[k].strip():
        aid, _nint, ndbl = (int(w) for w in lines[k].split())
        inertia = [float(w) for w in lines[k + 2].split()]
        out[aid] = inertia[2]
        nvert = (ndbl - 7) // 3
        k += 3 + nvert + 1
    return out


def measure(workdir):
    from lammps import lammps, LMP_STYLE_GLOBAL, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY, LMP_TYPE_SCALAR

    os.chdir(workdir)
    lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite", "-var", "steps", "0"])
    lmp.file("in.mixed")
    n = lmp.get_natoms()
    tag = lmp.extract_atom("id")
    ids = [int(tag[i]) for i in range(n)]

    lmp.command("compute bl all body/local id 1 2 3")
    lmp.command("compute q all property/atom quatw quati quatj quatk")
    lmp.command("compute pe all pe")
    for aid in ids:
        lmp.command(f"group g{aid} id {aid}")
        lmp.command(f"compute t{aid} g{aid} temp/body dof rotate")
        lmp.command(f"compute_modify t{aid} extra/dof 0")
    lmp.command("run 0 post no")
    lmp.command("write_data written.data")
    izz = written_izz("written.data")

    def vertices():
        arr = lmp.extract_compute("bl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        rows = lmp.extract_compute("bl", LMP_STYLE_LOCAL, 4)
        out = {}
        for r in range(rows):
            out.setdefault(int(arr[r][0]), []).append([arr[r][1], arr[r][2], arr[r][3]])
        return out

    def positions():
        x = lmp.extract_atom("x")
        t = lmp.extract_atom("id")
        return {int(t[i]): (x[i][0], x[i][1]) for i in range(n)}

    pe = lmp.extract_compute("pe", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)
    if pe != 0.0:
        sys.exit(f"the bodies of in.mixed touch (pe = {pe}): forces are not gravity only")

    tag = lmp.extract_atom("id")  # run 0 sorts the atoms: read the IDs again
    ids = [int(tag[i]) for i in range(n)]
    x = lmp.extract_atom("x")
    v = lmp.extract_atom("v")
    am = lmp.extract_atom("angmom")
    f = lmp.extract_atom("f")
    img = lmp.extract_atom("image")
    rad = lmp.extract_atom("radius")
    mass = lmp.extract_atom("rmass")
    typ = lmp.extract_atom("type")
    q = lmp.extract_compute("q", 1, LMP_TYPE_ARRAY)
    verts0 = vertices()
    atoms = []
    for i, aid in enumerate(ids):
        im = int(img[i])
        image = [(im & 1023) - 512, ((im >> 10) & 1023) - 512, (im >> 20) - 512]
        temp = lmp.extract_compute(f"t{aid}", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)
        lz = am[i][2]
        atoms.append({
            "id": aid,
            "type": int(typ[i]),
            "x": [x[i][0], x[i][1], x[i][2]],
            "image": image,
            "v": [v[i][0], v[i][1], v[i][2]],
            "angmom": [am[i][0], am[i][1], am[i][2]],
            "mass": mass[i],
            "radius": rad[i],
            "quat": [q[i][k] for k in range(4)],
            "f": [f[i][0], f[i][1], f[i][2]],
            "vertices": verts0[aid],
            "izz_written": izz[aid],
            "omega_temp": temp / lz if lz != 0.0 else 0.0,
        })

    # Free rotation: no gravity, a tiny step, and the bodies still far apart.
    steps, dt = 1000, 1e-5
    lmp.command("unfix 3")
    lmp.command(f"timestep {dt}")
    c0 = positions()
    lmp.command(f"run {steps} post no")
    c1 = positions()
    verts1 = vertices()
    for a in atoms:
        aid = a["id"]
        if len(a["vertices"]) == 1:
            continue
        p0, p1 = verts0[aid][0], verts1[aid][0]
        t0 = math.atan2(p0[1] - c0[aid][1], p0[0] - c0[aid][0])
        t1 = math.atan2(p1[1] - c1[aid][1], p1[0] - c1[aid][0])
        d = (t1 - t0 + math.pi) % (2 * math.pi) - math.pi
        a["omega_rotation"] = d / (steps * dt)

    return {
        "lammps": lmp.version(),
        "note": "written by tools/lammps_io_expected.py; do not edit",
        "atoms": atoms,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(DATA_DIR, "expected.mixed.json"))
    args = ap.parse_args()
    ensure_lammps()
    out = os.path.abspath(args.out)
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("data.mixed", "in.mixed"):
            shutil.copy(os.path.join(DATA_DIR, name), tmp)
        cwd = os.getcwd()
        try:
            result = measure(tmp)
        finally:
            os.chdir(cwd)
    # one atom per line
    atoms = ",\n  ".join(json.dumps(a) for a in result.pop("atoms"))
    head = json.dumps(result)[:-1]
    with open(out, "w") as fh:
        fh.write(f'{head}, "atoms": [\n  {atoms}\n]}}\n')
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
