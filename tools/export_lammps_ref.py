#!/usr/bin/env python3
"""The former Python exporter of tools/bench_vs_lammps.py, kept only as the reference that
tests/export_lammps.rs compares `rapier-dem export-lammps` against (the benchmark tool now
calls the Rust verb).

    python3 tools/export_lammps_ref.py SCENE.json DIR STEPS

writes DIR/data.scene and DIR/in.scene exactly as `bench_vs_lammps.export_lammps` did: the
"run" case of `lammps_oracle._build_case` with skin = 2*max rr + cutoff + 0.1,
box_pad = 5 + T*(vmax + 0.5) + 0.5*|g|*T*T (T = steps*dt), `neighbor SKIN bin`, LAMMPS's default atom sorting and a
`step ke pe` thermo line at step 0 and the last step. Standard library only (no LAMMPS).
"""

import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import lammps_oracle as lo  # noqa: E402


def export_lammps(scene, out_dir, steps):
    """Writes data.scene and in.scene (run `steps` steps) into out_dir; returns the input path."""
    scene = dict(scene)
    scene["steps"] = steps
    scene.setdefault("dt", 0.001)
    scene.setdefault("snapshot_every", steps)
    bodies = scene["bodies"]
    max_rr = max(float(b["rounded_radius"]) for b in bodies)
    skin = 2.0 * max_rr + float(scene["params"]["cutoff"]) + 0.1
    t = steps * float(scene["dt"])
    vmax = 0.0
    for b in bodies:
        if b.get("fixed", False):
            continue  # a fixed body does not move, whatever velocity the file gives
        vx, vy = (float(c) for c in b.get("velocity", [0.0, 0.0]))
        vmax = max(vmax, math.sqrt(vx * vx + vy * vy))
    gx, gy = (float(c) for c in scene.get("gravity", [0.0, 0.0]))
    g = math.sqrt(gx * gx + gy * gy)
    box_pad = 5.0 + t * (vmax + 0.5) + 0.5 * g * t * t
    case = lo._build_case(scene, "run", skin=skin, box_pad=box_pad)
    os.makedirs(out_dir, exist_ok=True)
    data = os.path.join(out_dir, "data.scene")
    with open(data, "w") as f:
        f.write(case["data"])
    cmds = []
    for c in case["cmds"]:
        if c.startswith("read_data"):
            c = "read_data " + data
        elif c.startswith("neighbor"):
            c = "neighbor %r bin" % skin
        elif c.startswith("atom_modify"):
            c = "atom_modify map array"
        elif c.startswith("compute q") or c.startswith("thermo"):
            continue
        cmds.append(c)
    cmds += ["thermo_style custom step ke pe", "thermo_modify norm no", "thermo %d" % steps,
             "run %d" % steps]
    path = os.path.join(out_dir, "in.scene")
    with open(path, "w") as f:
        f.write("\n".join(cmds) + "\n")
    return path


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.stderr.write("usage: export_lammps_ref.py SCENE.json DIR STEPS\n")
        sys.exit(2)
    with open(sys.argv[1]) as fh:
        print(export_lammps(json.load(fh), sys.argv[2], int(sys.argv[3])))
