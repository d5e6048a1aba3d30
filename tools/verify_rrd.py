#!/usr/bin/env python3
"""Verify a rapier-dem Rerun recording against a `rapier-dem run` JSON of the same scene.

Uses Rerun's own reader, Python package `rerun-sdk==0.36.3` (same version as the Rust SDK):

    pip install rerun-sdk==0.36.3
    rapier-dem run SCENE.json --engine kernel > run.json
    rapier-dem record SCENE.json --engine kernel --out rec.rrd
    python3 tools/verify_rrd.py rec.rrd run.json [--bodies N] [--allow-subset]

or self-contained (what CI runs): for each scene (default: a built-in scene with squares, a disk,
a rod and a fixed floor) and each engine (default kernel, rapier, rapier-f32), run `BIN run`
and `BIN record` (default --every = snapshot_every) and verify the recording against the run:

    python3 tools/verify_rrd.py --bin target/release/rapier-dem [--scene S.json ...] [--engines kernel,rapier]

Checks, exit status 0 when all pass, 1 otherwise (2 on bad usage or unreadable input):
1. `rerun rrd verify FILE` succeeds (the file decodes, every chunk is well formed).
2. The file holds one recording store and a blueprint store.
3. `bodies/centers` (Points2D) has exactly one instance per body at every logged step, and step 0
   is logged.
4. At every step present in both the recording and the run JSON (all of them when `--every`
   equals the scene's `snapshot_every`, the default), the centres equal the run's within f32
   precision (the recording stores f32: |rec - f32(run)| <= eps_f32 * max(1, |run|)), and the
   energies equal the run's: `energy/pair` = pe, `energy/kinetic_translational` +
   `energy/kinetic_rotational` = ke, `energy/total` = ke + pe (relative 1e-12), and
   `sim_time` = time (to the nanosecond Rerun stores).
5. Every snapshot of the run is in the recording (unless --allow-subset).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

try:
    import rerun
    import rerun.experimental as rrx
except ImportError:  # pragma: no cover
    print("verify_rrd: needs the Python package rerun-sdk==0.36.3 (pip install rerun-sdk==0.36.3)", file=sys.stderr)
    sys.exit(2)

CENTERS = "/bodies/centers"
SERIES = {
    "kt": "/energy/kinetic_translational",
    "kr": "/energy/kinetic_rotational",
    "pe": "/energy/pair",
    "total": "/energy/total",
}
EPS32 = float(np.finfo(np.float32).eps)
REL = 1e-12


def rerun_cli() -> list[str]:
    exe = Path(sys.executable).parent / "rerun"
    if exe.exists():
        return [str(exe)]
    found = shutil.which("rerun")
    if found:
        return [found]
    return [sys.executable, "-m", "rerun"]


def rrd_verify(path: str) -> tuple[bool, str]:
    env = dict(os.environ)
    # The CLI writes analytics settings on its first run: keep them out of the user's config.
    env.setdefault("XDG_CONFIG_HOME", tempfile.mkdtemp(prefix="rerun-config-"))
    p = subprocess.run(rerun_cli() + ["rrd", "verify", path], capture_output=True, text=True, env=env)
    lines = (p.stdout + p.stderr).strip().splitlines()
    return p.returncode == 0, lines[-1] if lines else ""


def read_recording(path: str):
    """Returns (centres: step -> (N, 2) float32, scalars: entity -> step -> float, time: step -> ns, stores)."""
    reader = rrx.RrdReader(path)
    stores = (len(reader.recordings()), len(reader.blueprints()))
    centers: dict[int, np.ndarray] = {}
    scalars: dict[str, dict[int, float]] = {e: {} for e in SERIES.values()}
    times: dict[int, int] = {}
    for chunk in reader.stream():
        if chunk.is_static:
            continue
        entity = str(chunk.entity_path)
        if entity != CENTERS and entity not in scalars:
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if "step" not in names:
            continue
        steps = batch.column("step").to_pylist()
        if "sim_time" in names:
            for s, t in zip(steps, batch.column("sim_time").cast("int64").to_pylist()):
                if s is not None and t is not None:
                    times[s] = t
        if entity == CENTERS and "Points2D:positions" in names:
            for s, pos in zip(steps, batch.column("Points2D:positions").to_pylist()):
                if pos is not None:
                    centers[s] = np.asarray(pos, dtype=np.float32).reshape(-1, 2)
        elif "Scalars:scalars" in names:
            for s, v in zip(steps, batch.column("Scalars:scalars").to_pylist()):
                if v:
                    scalars[entity][s] = float(v[0])
    return centers, scalars, times, stores


def close(a: float, b: float) -> bool:
    return abs(a - b) <= REL * max(1.0, abs(b))


def verify(rrd: str, run_json: str, n_bodies: int | None = None, allow_subset: bool = False) -> list[str]:
    """All failed checks of one recording against one run JSON (empty = pass)."""
    failures: list[str] = []
    try:
        snapshots = json.loads(Path(run_json).read_text())["snapshots"]
    except (OSError, ValueError, KeyError) as e:
        return [f"{run_json}: cannot read the run JSON: {e}"]
    if n_bodies is None:
        n_bodies = len(snapshots[0]["bodies"]) if snapshots else 0

    ok, msg = rrd_verify(rrd)
    if not ok:
        failures.append(f"`rerun rrd verify` failed: {msg}")
    try:
        centers, scalars, times, (n_rec, n_bp) = read_recording(rrd)
    except Exception as e:  # noqa: BLE001 - any reader error is a failed verification
        return failures + [f"{rrd}: cannot read the recording: {e}"]
    if n_rec != 1:
        failures.append(f"expected one recording store, found {n_rec}")
    if n_bp < 1:
        failures.append("no blueprint store")
    if 0 not in centers:
        failures.append("step 0 is not logged")
    for step, c in centers.items():
        if c.shape[0] != n_bodies:
            failures.append(f"step {step}: {c.shape[0]} centres, expected one per body ({n_bodies})")

    compared = 0
    worst = 0.0
    for snap in snapshots:
        step = int(snap["step"])
        if step not in centers:
            if not allow_subset:
                failures.append(f"step {step} of the run is not in the recording")
            continue
        compared += 1
        run_c = np.array([b["center"] for b in snap["bodies"]], dtype=np.float64).reshape(-1, 2)
        rec_c = centers[step].astype(np.float64)
        if rec_c.shape != run_c.shape:
            failures.append(f"step {step}: centre array shape {rec_c.shape} vs run {run_c.shape}")
            continue
        ref32 = run_c.astype(np.float32).astype(np.float64)
        err = np.abs(rec_c - ref32)
        tol = EPS32 * np.maximum(1.0, np.abs(ref32))
        worst = max(worst, float(np.max(err / tol)) if err.size else 0.0)
        if np.any(err > tol):
            k = int(np.argmax(np.max(err - tol, axis=1)))
            failures.append(f"step {step}: body {k} centre {rec_c[k].tolist()} vs run {run_c[k].tolist()}")
        got = {key: scalars[e].get(step) for key, e in SERIES.items()}
        missing = [SERIES[k] for k, v in got.items() if v is None]
        if missing:
            failures.append(f"step {step}: no value for {', '.join(missing)}")
            continue
        pe, ke = float(snap["pe"]), float(snap["ke"])
        if not close(got["pe"], pe):
            failures.append(f"step {step}: energy/pair {got['pe']!r} vs pe {pe!r}")
        if not close(got["kt"] + got["kr"], ke):
            failures.append(f"step {step}: kinetic {got['kt'] + got['kr']!r} vs ke {ke!r}")
        if not close(got["total"], ke + pe):
            failures.append(f"step {step}: energy/total {got['total']!r} vs ke + pe {ke + pe!r}")
        t_ns = times.get(step)
        if t_ns is None or abs(t_ns - round(float(snap["time"]) * 1e9)) > 1:
            failures.append(f"step {step}: sim_time {t_ns} ns vs time {snap['time']}")
    if compared == 0:
        failures.append("no step in common between the recording and the run")
    print(
        f"verify_rrd: {rrd}: {len(centers)} frames, {compared} compared with {run_json}, "
        f"{n_bodies} bodies, worst centre error {worst:.2f} × eps_f32·max(1, |x|)"
    )
    return failures


# A small scene with every shape kind (squares, a disk, a rod, a fixed floor), cohesive, with a
# last step that is not a multiple of snapshot_every: used by --bin when no --scene is given.
BUILTIN_SCENE = {
    "params": {"c_n": 0.5, "c_t": 0.2, "mu": 0.3, "delta_ua": 0.5, "cutoff": 0.1, "k_n": 500.0, "k_na": 5.0},
    "gravity": [0.0, -2.0],
    "bodies": [
        {"center": [-1.5, 0.75], "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
         "rounded_radius": 0.1, "mass": 1.0, "velocity": [0.3, -0.5], "omega": 0.7},
        {"center": [0.0, 0.8], "theta": 0.3, "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
         "rounded_radius": 0.1, "mass": 1.0},
        {"center": [1.5, 2.0], "theta": -0.4, "vertices": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
         "rounded_radius": 0.1, "mass": 1.0},
        {"center": [-1.2, 2.3], "vertices": [[0.0, 0.0]], "rounded_radius": 0.4, "mass": 0.8, "type": 2},
        {"center": [1.4, 0.7], "theta": 0.2, "vertices": [[-0.6, 0.0], [0.6, 0.0]], "rounded_radius": 0.15,
         "mass": 0.5, "type": 2},
        {"center": [0.0, -0.3], "vertices": [[-4.0, -0.2], [4.0, -0.2], [4.0, 0.2], [-4.0, 0.2]],
         "rounded_radius": 0.1, "mass": 1.0, "fixed": True},
    ],
    "steps": 1003, "dt": 0.001, "snapshot_every": 100,
}


def self_contained(binary: str, scenes: list[str], engines: list[str]) -> list[str]:
    """Runs `BIN run` and `BIN record` on each scene and engine, and verifies each recording."""
    failures: list[str] = []
    work = Path(tempfile.mkdtemp(prefix="verify-rrd-"))
    if not scenes:
        builtin = work / "builtin_scene.json"
        builtin.write_text(json.dumps(BUILTIN_SCENE))
        scenes = [str(builtin)]
    for scene in scenes:
        for engine in engines:
            tag = f"{Path(scene).stem}-{engine}"
            run_json, rrd = work / f"{tag}.json", work / f"{tag}.rrd"
            with open(run_json, "w") as out:
                p = subprocess.run([binary, "run", scene, "--engine", engine], stdout=out, stderr=subprocess.PIPE, text=True)
            if p.returncode != 0:
                failures.append(f"{tag}: `run` failed ({p.returncode}): {p.stderr.strip()}")
                continue
            p = subprocess.run([binary, "record", scene, "--engine", engine, "--out", str(rrd)],
                               capture_output=True, text=True)
            if p.returncode != 0:
                failures.append(f"{tag}: `record` failed ({p.returncode}): {p.stderr.strip()}")
                continue
            failures += [f"{tag}: {f}" for f in verify(str(rrd), str(run_json))]
    shutil.rmtree(work, ignore_errors=True)
    return failures


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rrd", nargs="?", help="recording written by `rapier-dem record`")
    ap.add_argument("run_json", nargs="?", help="output of `rapier-dem run` on the same scene and engine")
    ap.add_argument("--bodies", type=int, default=None, help="expected number of bodies (default: from the run JSON)")
    ap.add_argument("--allow-subset", action="store_true", help="do not require every run snapshot in the recording")
    ap.add_argument("--bin", help="self-contained mode: run and record with this rapier-dem binary, then verify")
    ap.add_argument("--scene", action="append", default=[], help="scene for --bin (repeatable; default: a built-in scene)")
    ap.add_argument("--engines", default="kernel,rapier,rapier-f32", help="engines for --bin (comma-separated)")
    args = ap.parse_args()

    print(f"verify_rrd: rerun-sdk {rerun.__version__}")
    if args.bin:
        if args.rrd or args.run_json:
            ap.error("give either RRD RUN_JSON or --bin, not both")
        failures = self_contained(args.bin, args.scene, [e for e in args.engines.split(",") if e])
    elif args.rrd and args.run_json:
        failures = verify(args.rrd, args.run_json, args.bodies, args.allow_subset)
    else:
        ap.error("give RRD RUN_JSON, or --bin BIN")
    for f in failures[:50]:
        print(f"FAIL: {f}")
    if len(failures) > 50:
        print(f"FAIL: ... {len(failures) - 50} more")
    print("verify_rrd: OK" if not failures else f"verify_rrd: {len(failures)} failures")
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
