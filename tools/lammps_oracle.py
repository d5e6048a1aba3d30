#!/usr/bin/env python3
"""LAMMPS oracle for rapier-dem scenes (model "lammps-2025").

Runs LAMMPS 22 Jul 2025 (PyPI ``lammps==2025.7.22.4.0``) with
``pair_style body/rounded/polygon`` on a JSON scene (docs: shared design note
``scene-format.md``) and prints the same JSON the Rust CLI prints:

    lammps_oracle.py forces SCENE.json   ->  {"pe": E, "bodies": [{"fx","fy","tz"}, ...]}
    lammps_oracle.py run SCENE.json      ->  {"snapshots": [...]}

A scene with a periodic ``"box"`` (``{"lo": [x, y], "hi": [x, y], "periodic": [bx, by]}``)
runs in ``boundary p p p`` / ``p f p`` (a non-periodic axis stays unbounded: padded ``f``),
re-neighbouring on every step; ``run`` snapshots then carry ``"image": [ix, iy]`` and the
centre as LAMMPS reports x (wrapped).  See docs/periodic-lammps-notes.md.

Importable: ``oracle_forces(scene) / oracle_run(scene)`` return those dicts, or
``None`` when LAMMPS crashed or refused the scene (the reason is in
``last_error()``).  Every LAMMPS evaluation happens in a child worker process
(LAMMPS segfaults on 5+ contacts in a pair); a crash kills only the worker,
which is restarted for the next call.

The worker is started with the python of the LAMMPS venv: ``$LAMMPS_VENV``
(default ``<repo>/.venv-lammps``), with ``LD_LIBRARY_PATH=<venv>/lib`` (MPICH).
The parent needs only the standard library.

Everything here is written from the LAMMPS documentation and black-box tests;
no LAMMPS code is used.
"""

import json
import math
import os
import select
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
_WORKER_FLAG = "_worker"
_REEXEC_GUARD = "RAPIER_DEM_ORACLE_REEXEC"


# --------------------------------------------------------------------------------------------
# venv discovery
# --------------------------------------------------------------------------------------------

def venv_dir():
    return os.environ.get("LAMMPS_VENV") or os.path.join(REPO, ".venv-lammps")


def venv_python():
    return os.path.join(venv_dir(), "bin", "python")


def venv_env():
    env = dict(os.environ)
    lib = os.path.join(venv_dir(), "lib")
    old = env.get("LD_LIBRARY_PATH", "")
    if lib not in old.split(":"):
        env["LD_LIBRARY_PATH"] = lib + (":" + old if old else "")
    return env


def _can_import_lammps_here():
    try:
        import lammps  # noqa: F401
        return True
    except Exception:
        return False


def lammps_version():
    """LAMMPS version string of the venv (e.g. '20250722 / 2025.7.22.4.0')."""
    code = ("import lammps, importlib.metadata as m;"
            "l=lammps.lammps(cmdargs=['-log','none','-screen','none','-nocite']);"
            "print(l.version(), m.version('lammps')); l.close()")
    out = subprocess.run([_worker_python(), "-c", code], env=venv_env(),
                         capture_output=True, text=True, check=True).stdout.split()
    return "%s (PyPI lammps==%s)" % (out[0], out[1])


def _worker_python():
    p = venv_python()
    if os.path.exists(p):
        return p
    return sys.executable


# --------------------------------------------------------------------------------------------
# scene helpers (pure python, shared with the generator)
# --------------------------------------------------------------------------------------------

def default_izz(body):
    """Default moment of inertia about `center` (scene-format.md)."""
    m = float(body["mass"])
    v = body["vertices"]
    n = len(v)
    if n == 1:
        r = float(body["rounded_radius"])
        return 0.5 * m * r * r
    if n == 2:
        (x0, y0), (x1, y1) = v
        dx, dy = x1 - x0, y1 - y0
        mx, my = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        return m * ((dx * dx + dy * dy) / 12.0 + (mx * mx + my * my))
    a2 = 0.0   # twice the signed area
    s = 0.0    # sum of cross_k * (x_k^2 + x_k x_k1 + x_k1^2 + same for y)
    for k in range(n):
        x0, y0 = v[k]
        x1, y1 = v[(k + 1) % n]
        c = x0 * y1 - x1 * y0
        a2 += c
        s += c * (x0 * x0 + x0 * x1 + x1 * x1 + y0 * y0 + y0 * y1 + y1 * y1)
    # I = rho * s / 12 with rho = m / area, area = a2 / 2 (signs cancel)
    return abs(m * s / (6.0 * a2))


def body_izz(body):
    if body.get("izz") is not None:
        return float(body["izz"])
    return default_izz(body)


def space_vertices(body):
    """Space-frame displacements R(theta)*v_k, in exactly the data-file operation order."""
    th = float(body.get("theta", 0.0))
    c, s = math.cos(th), math.sin(th)
    return [(c * x - s * y, s * x + c * y) for (x, y) in body["vertices"]]


def body_radius(body):
    """LAMMPS atom radius: er + rr for N >= 2 (er over data-file coords), rr for a disk."""
    rr = float(body["rounded_radius"])
    if len(body["vertices"]) == 1:
        return rr
    return max(math.sqrt(x * x + y * y) for (x, y) in space_vertices(body)) + rr


def scene_box(scene):
    """The scene's periodic box as (lo, hi, periodic) with floats/bools, or None when the
    scene has no "box" key or no periodic axis (open space: today's `boundary f f p`).

    A non-periodic axis of a box is unbounded (its lo/hi are not used): LAMMPS gets a
    padded fixed (`f`) extent there, as in open space."""
    box = scene.get("box")
    if box is None:
        return None
    per = [bool(box["periodic"][0]), bool(box["periodic"][1])]
    if not (per[0] or per[1]):
        return None
    lo = [float(box["lo"][0]), float(box["lo"][1])]
    hi = [float(box["hi"][0]), float(box["hi"][1])]
    for a in (0, 1):
        if per[a] and not hi[a] > lo[a]:
            raise ValueError("box: hi[%d] must be > lo[%d]" % (a, a))
    return lo, hi, per


# --------------------------------------------------------------------------------------------
# data file and input script (built in the parent; only plain text crosses the pipe)
# --------------------------------------------------------------------------------------------

def _r(x):
    return repr(float(x))


def _build_case(scene, mode, skin=None, box_pad=None, tags=None, probe=False):
    """Data file + commands for one LAMMPS evaluation.  `tags` (a permutation of 1..n, body
    k gets ID tags[k]; default k + 1) and `probe` (also return LAMMPS's neighbour list,
    ghosts and image flags) are for tools/check_periodic_rules.py only."""
    bodies = scene["bodies"]
    pbox = scene_box(scene)
    p = scene["params"]
    n = len(bodies)
    nverts = [len(b["vertices"]) for b in bodies]
    ntypes = max([int(b.get("type", 1)) for b in bodies] +
                 [int(t) for pc in scene.get("pair_coeff", []) for t in pc["types"]] + [1])
    cutoff = float(p["cutoff"])
    max_rr = max(float(b["rounded_radius"]) for b in bodies)
    radii = [body_radius(b) for b in bodies]
    izz = [body_izz(b) for b in bodies]
    fixed = [bool(b.get("fixed", False)) for b in bodies]

    travel = 0.0
    if mode == "run":
        steps = int(scene["steps"])
        dt = float(scene["dt"])
        T = steps * dt
        vmax = max([math.hypot(*b.get("velocity", [0.0, 0.0])) for b in bodies] + [0.0])
        g = scene.get("gravity", [0.0, 0.0])
        travel = vmax * T + 0.5 * math.hypot(g[0], g[1]) * T * T
    if skin is None:
        # LAMMPS's neighbour cutoff is maxerad_I + maxerad_J (no rounded radii, no cutoff):
        # the skin has to cover 2*rr + cutoff plus the relative drift between rebuilds.
        # Periodic boxes rebuild every step (pbc wrap every step): no drift term.
        skin = max(2.0 * max_rr + cutoff, 1.0) + 1.0 + (0.0 if pbox else 2.0 * travel)
    xs = [float(b["center"][0]) for b in bodies]
    ys = [float(b["center"][1]) for b in bodies]
    rmax = max(radii)
    span = max(max(xs) - min(xs), max(ys) - min(ys)) + 2.0 * rmax
    if box_pad is None:
        box_pad = 10.0 * span + 10.0 + 20.0 * travel
    xlo, xhi = min(xs) - rmax - box_pad, max(xs) + rmax + box_pad
    ylo, yhi = min(ys) - rmax - box_pad, max(ys) + rmax + box_pad
    if pbox:
        # a periodic axis takes the scene's box; a non-periodic one stays padded (unbounded)
        if pbox[2][0]:
            xlo, xhi = pbox[0][0], pbox[1][0]
        if pbox[2][1]:
            ylo, yhi = pbox[0][1], pbox[1][1]
    if tags is None:
        tags = list(range(1, n + 1))

    lines = ["rapier-dem scene (generated by tools/lammps_oracle.py)", "",
             "%d atoms" % n, "%d bodies" % n, "%d atom types" % ntypes, "",
             "%s %s xlo xhi" % (_r(xlo), _r(xhi)), "%s %s ylo yhi" % (_r(ylo), _r(yhi)),
             "-0.5 0.5 zlo zhi", "", "Atoms # body", ""]
    for i, b in enumerate(bodies):
        lines.append("%d %d 1 %s %s %s 0" % (tags[i], int(b.get("type", 1)), _r(b["mass"]),
                                              _r(b["center"][0]), _r(b["center"][1])))
    lines += ["", "Bodies", ""]
    for i, b in enumerate(bodies):
        nv = nverts[i]
        lines.append("%d 1 %d" % (tags[i], 6 + 3 * nv + 1))
        lines.append("%d" % nv)
        lines.append("%s %s %s 0 0 0" % (_r(izz[i] / 2.0), _r(izz[i] / 2.0), _r(izz[i])))
        if nv == 1:
            lines.append("0 0 0")
        else:
            for (x, y) in space_vertices(b):
                lines.append("%s %s 0" % (_r(x), _r(y)))
        lines.append(_r(2.0 * float(b["rounded_radius"])))
    lines += ["", "Velocities", ""]
    for i, b in enumerate(bodies):
        if fixed[i]:
            lines.append("%d 0 0 0 0 0 0" % tags[i])
        else:
            v = b.get("velocity", [0.0, 0.0])
            w = float(b.get("omega", 0.0))
            lines.append("%d %s %s 0 0 0 %s" % (tags[i], _r(v[0]), _r(v[1]), _r(izz[i] * w)))
    data = "\n".join(lines) + "\n"

    cmds = [
        "units lj",
        "dimension 2",
        "boundary %s %s p" % ("p" if pbox and pbox[2][0] else "f",
                              "p" if pbox and pbox[2][1] else "f"),
        # Nmin = 2 segfaults LAMMPS as soon as a rod (N = 2) is present (measured); Nmin = 1
        # gives bitwise the same results for every other shape mix
        "atom_style body rounded/polygon %d %d" % (min(nverts) if min(nverts) != 2 else 1,
                                                   max(nverts)),
        "atom_modify map array sort 0 0.0",
        "read_data DATAFILE",
        "neighbor %s nsq" % _r(skin),
        # periodic: rebuild (and so domain->pbc() wrap) on every step, see
        # docs/periodic-lammps-notes.md; open space: never rebuild (skin covers the drift)
        "neigh_modify delay 0 every 1 check %s" % ("no" if pbox else "yes"),
        "comm_modify vel yes",
        "pair_style body/rounded/polygon %s %s %s %s %s" % (
            _r(p["c_n"]), _r(p["c_t"]), _r(p["mu"]), _r(p["delta_ua"]), _r(p["cutoff"])),
        "pair_coeff * * %s %s" % (_r(p["k_n"]), _r(p["k_na"])),
    ]
    for pc in scene.get("pair_coeff", []):
        a, b2 = sorted(int(t) for t in pc["types"])
        cmds.append("pair_coeff %d %d %s %s" % (a, b2, _r(pc["k_n"]), _r(pc["k_na"])))
    mobile = [tags[i] for i in range(n) if not fixed[i]]
    if mobile:
        cmds.append("group mobile id " + " ".join(str(i) for i in mobile))
        cmds.append("fix 1 mobile nve/body")
        if mode == "run":
            g = scene.get("gravity", [0.0, 0.0])
            # LAMMPS normalises the vector with sqrt(gx^2 + gy^2) and multiplies by MAG: with MAG
            # computed the same way the acceleration is MAG*(g/MAG), exactly g when axis-aligned
            gx, gy = float(g[0]), float(g[1])
            gm = math.sqrt(gx * gx + gy * gy)
            if gm > 0.0:
                cmds.append("fix 2 mobile gravity %s vector %s %s 0" % (_r(gm), _r(g[0]), _r(g[1])))
    cmds.append("fix 3 all enforce2d")
    if mode == "run":
        cmds.append("timestep %s" % _r(scene["dt"]))
    cmds += [
        "compute q all property/atom quatw quati quatj quatk",
    ]
    if pbox:
        cmds.append("compute img all property/atom ix iy")
    cmds += [
        "thermo_style custom step pe",
        "thermo_modify norm no",
        "thermo 0",
    ]
    case = {"mode": mode, "data": data, "cmds": cmds, "n": n, "izz": izz, "fixed": fixed,
            "skin": skin, "travel": travel, "centers": list(zip(xs, ys)),
            "thetas": [float(b.get("theta", 0.0)) for b in bodies],
            "masses": [float(b["mass"]) for b in bodies]}
    if pbox:
        case["periodic"] = True
    if probe:
        case["probe"] = True
    if mode == "run":
        case["steps"] = int(scene["steps"])
        case["dt"] = float(scene["dt"])
        case["every"] = int(scene["snapshot_every"])
    return case


# --------------------------------------------------------------------------------------------
# worker side (runs inside the LAMMPS venv)
# --------------------------------------------------------------------------------------------

def _worker_eval(case):
    import lammps
    from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY

    tmpdir = tempfile.mkdtemp(prefix="rdem_oracle_")
    datafile = os.path.join(tmpdir, "scene.data")
    with open(datafile, "w") as fh:
        fh.write(case["data"])
    lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        for c in case["cmds"]:
            lmp.command(c.replace("DATAFILE", datafile))
        n = case["n"]

        def index_by_id():
            nlocal = lmp.extract_global("nlocal")
            ids = lmp.extract_atom("id")
            if nlocal != n:
                raise RuntimeError("nlocal %d != %d bodies" % (nlocal, n))
            order = [0] * n
            for k in range(nlocal):
                order[int(ids[k]) - 1] = k
            return order

        periodic = case.get("periodic", False)

        def read_state():
            order = index_by_id()
            x = lmp.extract_atom("x")
            v = lmp.extract_atom("v")
            am = lmp.extract_atom("angmom")
            q = lmp.extract_compute("q", LMP_STYLE_ATOM, LMP_TYPE_ARRAY)
            img = lmp.extract_compute("img", LMP_STYLE_ATOM, LMP_TYPE_ARRAY) if periodic else None
            out = []
            for i in range(n):
                k = order[i]
                st = ((x[k][0], x[k][1]), (v[k][0], v[k][1]), am[k][2],
                      (q[k][0], q[k][1], q[k][2], q[k][3]))
                if periodic:
                    st += ((int(img[k][0]), int(img[k][1])),)
                out.append(st)
            return out

        lmp.command("run 0")
        pe0 = lmp.get_thermo("pe")
        if case.get("probe"):
            return _probe(lmp, case, pe0, index_by_id)
        if case["mode"] == "forces":
            order = index_by_id()
            f = lmp.extract_atom("f")
            t = lmp.extract_atom("torque")
            bodies = []
            for i in range(n):
                k = order[i]
                bodies.append({"fx": f[k][0], "fy": f[k][1], "tz": t[k][2]})
            return {"pe": pe0, "bodies": bodies}

        # ---- run
        steps, dt, every = case["steps"], case["dt"], case["every"]
        raw = [(0, pe0, read_state())]
        done = 0
        while done < steps:
            k = min(every, steps - done)
            # pre no: no re-setup between chunks, so the forces of the last step (computed
            # with the half-step velocities) carry over exactly as in one long run
            lmp.command("run %d pre no post no" % k)
            done += k
            raw.append((done, lmp.get_thermo("pe"), read_state()))
        return {"raw": raw}
    finally:
        lmp.close()
        try:
            os.remove(datafile)
            os.rmdir(tmpdir)
        except OSError:
            pass


def _probe(lmp, case, pe0, index_by_id):
    """State after `run 0` for tools/check_periodic_rules.py: the pair style's half neighbour
    list as LAMMPS built it (i local; j local or ghost, with tags and coordinates), the ghosts
    in LAMMPS's order, per-atom x / image / f / torque (by ID) and pe."""
    from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY
    order = index_by_id()
    nlocal = lmp.extract_global("nlocal")
    nghost = lmp.extract_global("nghost")
    ids = lmp.extract_atom("id")
    x = lmp.extract_atom("x")
    f = lmp.extract_atom("f")
    t = lmp.extract_atom("torque")
    img = (lmp.extract_compute("img", LMP_STYLE_ATOM, LMP_TYPE_ARRAY) if case.get("periodic")
           else None)
    idx = lmp.find_pair_neighlist("body/rounded/polygon")
    pairs = []
    for e in range(lmp.get_neighlist_size(idx)):
        i, nn, neigh = lmp.get_neighlist_element_neighbors(idx, e)
        for m in range(nn):
            j = neigh[m] & 0x1FFFFFFF   # NEIGHMASK (special-bond bits are never set here)
            pairs.append({"i": i, "j": j, "itag": int(ids[i]), "jtag": int(ids[j]),
                          "ghost": j >= nlocal, "ix": [x[i][0], x[i][1]],
                          "jx": [x[j][0], x[j][1]]})
    ghosts = [{"tag": int(ids[k]), "x": [x[k][0], x[k][1]]}
              for k in range(nlocal, nlocal + nghost)]
    atoms = []
    for tg in range(1, case["n"] + 1):
        k = order[tg - 1]
        atoms.append({"tag": tg, "local": k, "x": [x[k][0], x[k][1]],
                      "image": [int(img[k][0]), int(img[k][1])] if img else [0, 0],
                      "f": [f[k][0], f[k][1]], "tz": t[k][2]})
    box = lmp.extract_box()
    return {"pe": pe0, "pairs": pairs, "ghosts": ghosts, "atoms": atoms, "nlocal": nlocal,
            "nghost": nghost, "boxlo": list(box[0]), "boxhi": list(box[1])}


def _worker_main():
    # keep a private copy of stdout for replies; anything LAMMPS prints goes to stderr
    reply = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    for line in sys.stdin:
        line = line.strip()
        if not line:
            continue
        case = json.loads(line)
        try:
            res = {"ok": True, "result": _worker_eval(case)}
        except Exception as e:  # LAMMPS errors come back as exceptions
            res = {"ok": False, "error": "%s: %s" % (type(e).__name__, e)}
        reply.write(json.dumps(res) + "\n")
        reply.flush()


# --------------------------------------------------------------------------------------------
# parent side
# --------------------------------------------------------------------------------------------

def _quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + bw * ax + ay * bz - az * by,
            aw * by + bw * ay + az * bx - ax * bz,
            aw * bz + bw * az + ax * by - ay * bx)


def rotation_angle(q, q0):
    """phi with q = r(phi) (x) q0, r(phi) = (cos phi/2, 0, 0, sin phi/2); in (-2pi, 2pi]."""
    r = _quat_mul(q, (q0[0], -q0[1], -q0[2], -q0[3]))
    return 2.0 * math.atan2(r[3], r[0])


def _assemble_run(case, raw):
    n = case["n"]
    izz, fixed, m = case["izz"], case["fixed"], case["masses"]
    dt = case["dt"]
    periodic = case.get("periodic", False)
    q0 = [st[3] for st in raw[0][2]]
    prev_phi = [0.0] * n
    snaps = []
    maxdisp = 0.0
    for (step, pe, state) in raw:
        bodies = []
        ke = 0.0
        for i in range(n):
            (x, y), (vx, vy), lz, q = state[i][:4]
            if periodic:
                # a periodic box: the centre as LAMMPS reports x (wrapped into the box) and
                # its image flags, for every body (fixed ones are wrapped at setup too)
                img = list(state[i][4])
            if fixed[i]:
                cx, cy = (x, y) if periodic else case["centers"][i]
                bodies.append({"center": [cx, cy], "theta": case["thetas"][i],
                               "velocity": [0.0, 0.0], "omega": 0.0})
                if periodic:
                    bodies[-1]["image"] = img
                continue
            w = lz / izz[i]
            if step == 0:
                phi = 0.0
            else:
                phi = rotation_angle(q, q0[i])
                # unwrap: the branch of phi + 4*pi*k (quaternion angle) and 2*pi*k closest to
                # the previous value
                k = round((prev_phi[i] - phi) / (2.0 * math.pi))
                phi += 2.0 * math.pi * k
            prev_phi[i] = phi
            theta = case["thetas"][i] + phi if step else case["thetas"][i]
            ke += 0.5 * m[i] * (vx * vx + vy * vy) + 0.5 * izz[i] * w * w
            cx0, cy0 = case["centers"][i]
            maxdisp = max(maxdisp, math.hypot(x - cx0, y - cy0))
            bodies.append({"center": [x, y], "theta": theta, "velocity": [vx, vy], "omega": w})
            if periodic:
                bodies[-1]["image"] = img
        snaps.append({"step": step, "time": step * dt, "pe": pe, "ke": ke, "bodies": bodies})
    return {"snapshots": snaps}, maxdisp


class Oracle:
    """A persistent LAMMPS worker process; restarted after a crash."""

    def __init__(self, timeout=900.0):
        self.proc = None
        self.timeout = timeout
        self.last_error = None
        self.crashes = 0

    def _start(self):
        self.proc = subprocess.Popen(
            [_worker_python(), os.path.abspath(__file__), _WORKER_FLAG],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=(None if os.environ.get("ORACLE_DEBUG") else subprocess.DEVNULL),
            env=venv_env(), text=True, bufsize=1)

    def close(self):
        if self.proc is not None:
            try:
                self.proc.stdin.close()
                self.proc.wait(timeout=10)
            except Exception:
                self.proc.kill()
            self.proc = None

    def _call(self, case):
        if self.proc is None or self.proc.poll() is not None:
            self._start()
        try:
            self.proc.stdin.write(json.dumps(case) + "\n")
            self.proc.stdin.flush()
            r, _, _ = select.select([self.proc.stdout], [], [], self.timeout)
            line = self.proc.stdout.readline() if r else ""
        except (BrokenPipeError, OSError):
            line = ""
        if not line:
            if r:  # EOF: the worker died; reap it
                try:
                    rc = self.proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    self.proc.kill()
                    rc = self.proc.wait()
            else:
                self.proc.kill()
                self.proc.wait()
                rc = "timeout after %gs" % self.timeout
            self.proc = None
            self.crashes += 1
            self.last_error = "LAMMPS worker died (exit %s)" % rc
            return None
        res = json.loads(line)
        if not res["ok"]:
            self.last_error = res["error"]
            return None
        self.last_error = None
        return res["result"]

    def forces(self, scene, skin=None):
        if not scene["bodies"]:
            return {"pe": 0.0, "bodies": []}
        return self._call(_build_case(scene, "forces", skin=skin))

    def probe(self, scene, tags=None, skin=None):
        """LAMMPS's neighbour list, ghosts, x/image/f/torque after `run 0` (see _probe)."""
        return self._call(_build_case(scene, "forces", skin=skin, tags=tags, probe=True))

    def run(self, scene, skin=None):
        bodies = scene["bodies"]
        if not bodies:
            steps, every = int(scene["steps"]), int(scene["snapshot_every"])
            marks = sorted(set(list(range(0, steps + 1, every)) + [steps]))
            return {"snapshots": [{"step": s, "time": s * float(scene["dt"]), "pe": 0.0,
                                   "ke": 0.0, "bodies": []} for s in marks]}
        case = _build_case(scene, "run", skin=skin)
        for _attempt in range(4):
            res = self._call(case)
            if res is None:
                return None
            out, maxdisp = _assemble_run(case, res["raw"])
            if case.get("periodic"):
                return out   # the list is rebuilt on every step: no drift margin to check
            # LAMMPS finds a pair only within maxerad_I + maxerad_J + skin of the last list
            # build; make sure the drift never ate the margin of 2*rr + cutoff we gave it
            need = 2.0 * max(float(b["rounded_radius"]) for b in bodies) + float(
                scene["params"]["cutoff"])
            if skin is not None or 2.0 * maxdisp + need + 0.25 < case["skin"]:
                return out
            case = _build_case(scene, "run", skin=2.0 * (need + 2.0 * maxdisp + 1.0))
            case["travel"] = maxdisp
        return out


_DEFAULT = None


def _default():
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = Oracle()
    return _DEFAULT


def oracle_forces(scene, skin=None):
    """Forces output dict for the scene, or None if LAMMPS crashed/refused it."""
    return _default().forces(scene, skin=skin)


def oracle_run(scene, skin=None):
    """Run output dict for the scene, or None if LAMMPS crashed/refused it."""
    return _default().run(scene, skin=skin)


def last_error():
    return _default().last_error


def main(argv):
    if len(argv) >= 1 and argv[0] == _WORKER_FLAG:
        if not _can_import_lammps_here():
            if os.environ.get(_REEXEC_GUARD) != "1" and os.path.exists(venv_python()):
                env = venv_env()
                env[_REEXEC_GUARD] = "1"
                os.execve(venv_python(), [venv_python(), os.path.abspath(__file__)] + argv, env)
            sys.stderr.write("cannot import lammps (LAMMPS_VENV=%s)\n" % venv_dir())
            return 3
        _worker_main()
        return 0
    # accept (and ignore) "--engine kernel" so the oracle can stand in for the Rust CLI
    if len(argv) == 4 and argv[0] == "run" and argv[2] == "--engine" and argv[3] == "kernel":
        argv = argv[:2]
    if len(argv) != 2 or argv[0] not in ("forces", "run"):
        sys.stderr.write("usage: lammps_oracle.py forces|run SCENE.json [--engine kernel]\n")
        return 2
    if not os.path.exists(_worker_python()) or (_worker_python() == sys.executable
                                                and not _can_import_lammps_here()):
        sys.stderr.write("no LAMMPS venv at %s (set LAMMPS_VENV)\n" % venv_dir())
        return 3
    with open(argv[1]) as fh:
        scene = json.load(fh)
    res = oracle_forces(scene) if argv[0] == "forces" else oracle_run(scene)
    _default().close()
    if res is None:
        sys.stderr.write("%s: LAMMPS failed: %s\n" % (argv[1], last_error()))
        return 1
    sys.stdout.write(json.dumps(res) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
