#!/usr/bin/env python3
"""Benchmark scenes (scene-format JSON) from a seed, into benches/scenes/.

    python3 tools/gen_bench_scenes.py [--seed 1] [--out benches/scenes] [--big]

- squares_N (N = 32, 512, 8192): LAMMPS examples/body/in.squares -- rounded squares of side 4,
  rounded radius 0.25, two per 12x12 cell (at (0,0) and (5,1)), replicated sqrt(N/2) times
  per axis; Gaussian velocities at T = 0.5 with zero total momentum; c_n 0.1, c_t 0.1,
  mu 0.1, delta_ua 0.5, cutoff 0.5, k_n 100, k_na 2; dt 0.001. (The LAMMPS example is
  periodic; these scenes are an open box, LAMMPS side `boundary f f p`.)
- lattice_N (N = 1024, 10000, 100000): the dense cohesive anchor -- rounded unit squares
  (rounded radius 0.1) 1.25 apart (surface gap 0.05), cutoff 0.1, k_n 100, k_na 2.
- pile_N (N = 1000, 10000, 100000): a dense pile of mixed rounded polygons (triangles to
  hexagons, rods, disks) on a jittered grid with small overlaps, cohesive, damped.
- hopper_N (N = 2000, 20000 grains): the pile's shapes packed on a grid inside a V funnel
  of fixed rods (60 degrees, outlet 3 wide, open), gravity (0, -1): the hopper discharge.
  N counts the grains; the walls add a few hundred fixed rods.
Scenes above 20,000 bodies are only written with --big (they are not checked in).
"""

import argparse
import json
import math
import os
import random

HERE = os.path.dirname(os.path.abspath(__file__))


def body(center, verts, rr, mass=1.0, theta=0.0, v=(0.0, 0.0), omega=0.0, izz=None):
    b = {"center": list(center), "theta": theta, "vertices": verts, "rounded_radius": rr,
         "mass": mass, "velocity": list(v), "omega": omega}
    if izz is not None:
        b["izz"] = izz
    return b


def squares(n, rng):
    reps = int(round(math.sqrt(n / 2)))
    assert 2 * reps * reps == n, n
    sq = [[-2.0, -2.0], [-2.0, 2.0], [2.0, 2.0], [2.0, -2.0]]
    out = []
    for j in range(reps):
        for i in range(reps):
            for (x, y) in ((0.0, 0.0), (5.0, 1.0)):
                out.append(body((x + 12.0 * i, y + 12.0 * j), sq, 0.25, izz=2.67))
    # Gaussian velocities at T (kT = m v^2 per 2D dof -> sigma = sqrt(T)), zero momentum.
    vs = [(rng.gauss(0, math.sqrt(0.5)), rng.gauss(0, math.sqrt(0.5))) for _ in out]
    mx = sum(v[0] for v in vs) / len(vs)
    my = sum(v[1] for v in vs) / len(vs)
    for b, v in zip(out, vs):
        b["velocity"] = [v[0] - mx, v[1] - my]
    return {"model": "lammps-2025",
            "params": {"c_n": 0.1, "c_t": 0.1, "mu": 0.1, "delta_ua": 0.5, "cutoff": 0.5,
                       "k_n": 100.0, "k_na": 2.0},
            "bodies": out, "steps": 1000, "dt": 0.001, "snapshot_every": 1000}


def lattice(n, rng):
    side = int(round(math.sqrt(n)))
    sq = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
    out = [body((1.25 * i, 1.25 * j), sq, 0.1,
                v=(rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05)))
           for j in range(side) for i in range(side)][:n]
    return {"model": "lammps-2025",
            "params": {"c_n": 0.1, "c_t": 0.1, "mu": 0.0, "delta_ua": 0.5, "cutoff": 0.1,
                       "k_n": 100.0, "k_na": 2.0},
            "bodies": out, "steps": 1000, "dt": 0.001, "snapshot_every": 1000}


def mixed_shape(rng, disk, rod, poly):
    """One of the mixed grains: a disk of radius `disk`, a rod of half length `rod` or a
    regular 3- to 6-gon of circumradius `poly` (rounded radius 0.05 but for the disk).
    Returns (vertices, rounded radius)."""
    kind = rng.randrange(6)
    if kind == 0:
        return [[0.0, 0.0]], disk
    if kind == 1:
        return [[-rod, 0.0], [rod, 0.0]], 0.05
    m = kind + 1  # 3..6
    verts = [[poly * math.cos(2 * math.pi * q / m), poly * math.sin(2 * math.pi * q / m)]
             for q in range(m)]
    return [[round(x, 12), round(y, 12)] for x, y in verts], 0.05


def pile(n, rng):
    side = int(math.ceil(math.sqrt(n)))
    out = []
    for k in range(n):
        i, j = k % side, k // side
        verts, rr = mixed_shape(rng, 0.45, 0.35, 0.4)
        out.append(body((0.95 * i + rng.uniform(-0.03, 0.03), 0.95 * j + rng.uniform(-0.03, 0.03)),
                        verts, rr,
                        theta=rng.uniform(-math.pi, math.pi),
                        v=(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1))))
    return {"model": "lammps-2025",
            "params": {"c_n": 0.5, "c_t": 0.2, "mu": 0.2, "delta_ua": 0.5, "cutoff": 0.05,
                       "k_n": 1000.0, "k_na": 10.0},
            "bodies": out, "steps": 500, "dt": 0.0005, "snapshot_every": 500}


def hopper(n, rng):
    """n grains (the pile's mixed shapes) packed inside a V funnel of fixed rods, gravity on:
    the outlet is open from the first step, so the run is a discharge.

    Walls: rods of length 0.9 (rounded radius 0.1) every 1.2 along the wall (surface gaps of
    0.1, beyond the cutoff, far below a grain), so that no wall body is long (a long body
    would inflate every Verlet cell). Walls at 60 degrees, outlet 3.0 wide. Grains 0.82 apart
    (circumscribed diameter 0.8 + gap 0.02, inside the cohesive cutoff).
    """
    rr_wall, seg, pitch, outlet, h = 0.1, 0.9, 1.2, 3.0, 0.82
    ang = math.radians(60.0)
    cot = math.cos(ang) / math.sin(ang)
    grains = []
    j = 0
    while len(grains) < n:
        y = 0.5 + h * j
        hw = 0.5 * outlet + y * cot - 0.6  # wall clearance: rod + grain radius + margin
        m = int(math.floor((2.0 * hw) / h))
        for i in range(m):
            if len(grains) == n:
                break
            verts, rr = mixed_shape(rng, 0.4, 0.3, 0.35)
            x = -0.5 * h * (m - 1) + h * i
            grains.append(body((x, y), verts, rr,
                               theta=rng.uniform(-math.pi, math.pi),
                               v=(rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05))))
        j += 1
    top = 0.5 + h * j + 2.0
    length = top / math.sin(ang)
    walls = []
    for sgn in (-1.0, 1.0):
        dx, dy = sgn * math.cos(ang), math.sin(ang)
        hx, hy = 0.5 * seg * dx, 0.5 * seg * dy
        for k in range(int(math.ceil(length / pitch))):
            c = (sgn * 0.5 * outlet + dx * pitch * (k + 0.5), dy * pitch * (k + 0.5))
            w = body(c, [[round(-hx, 12), round(-hy, 12)], [round(hx, 12), round(hy, 12)]], rr_wall)
            w["fixed"] = True
            walls.append(w)
    return {"model": "lammps-2025", "gravity": [0.0, -1.0],
            "params": {"c_n": 0.5, "c_t": 0.2, "mu": 0.2, "delta_ua": 0.5, "cutoff": 0.05,
                       "k_n": 1000.0, "k_na": 10.0},
            "bodies": walls + grains, "steps": 500, "dt": 0.0005, "snapshot_every": 500}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=os.path.join(os.path.dirname(HERE), "benches", "scenes"))
    ap.add_argument("--big", action="store_true", help="also the 100,000-body scenes")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    jobs = [("squares", squares, (32, 512, 8192)), ("lattice", lattice, (1024, 10000, 100000)),
            ("pile", pile, (1000, 10000, 100000)), ("hopper", hopper, (2000, 20000))]
    for name, fn, sizes in jobs:
        for n in sizes:
            if n > 20000 and not a.big:
                continue
            rng = random.Random("%s-%d-%d" % (name, n, a.seed))
            path = os.path.join(a.out, "%s_%d.json" % (name, n))
            with open(path, "w") as f:
                json.dump(fn(n, rng), f, separators=(",", ":"))
            print(path, os.path.getsize(path) // 1024, "KB")


if __name__ == "__main__":
    main()
