#!/usr/bin/env python3
"""Run the LAMMPS-develop oracle and print its answer in the format of the rapier-dem CLI.

    develop_oracle.py forces   SCENE.json              -> {"pe", "bodies": [{"fx","fy","tz"}], "w_ja", "w_diss"}
    develop_oracle.py sequence SEQ.json                -> {"frames": [{"pe", "bodies", "w_ja", "w_diss"}, ...]}
    develop_oracle.py run      SCENE.json [--engine E] -> {"snapshots": [{..., "w_ja", "w_diss"}, ...]}
    develop_oracle.py --version

The oracle (shared/oracles/lammps-develop, GPL LAMMPS material) is never copied into this
repository: it is built from the shared folder into a writable directory and run from there.
It is found in `$ORACLE_BIN_DIR` (or `--oracle-dir DIR` before the verb), else in
`<repo>/target/oracle-develop`, which is built on first use with the shared `build.sh`
(`$ORACLE_SRC_DIR`, else `../shared/oracles/lammps-develop` beside the repository or beside
its main work tree).  The only conversion: the oracle's `"w": [w_ja, w_diss]` becomes the two
keys `"w_ja"`, `"w_diss"`; everything else (numbers included) is passed through unchanged.
`--engine` is accepted and ignored, so that this script can stand in for `rapier-dem` in
`tools/live_develop.py --bin "python3 tools/develop_oracle.py"`.  Exit status as the oracle's
(0 ok, 2 bad scene, 3 an error raised by the LAMMPS source).

Importable: `forces(scene)`, `sequence(seq)`, `run(scene)` return the oracle's own JSON
(with `"w"`); `call(mode, obj)` returns (status, parsed-or-None, stderr); `version()`,
`source_sha256()`, `to_cli(out)`.
"""

import hashlib
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
SOURCE_REL = os.path.join("lammps-src", "develop", "pair_body_rounded_polygon.cpp")

_bin_dir = None


class OracleError(RuntimeError):
    def __init__(self, status, stderr):
        RuntimeError.__init__(self, "oracle exit %d: %s" % (status, stderr.strip()[-400:]))
        self.status = status
        self.stderr = stderr


def _git_common_root():
    """The main work tree of this repository (for a linked git worktree), or None."""
    try:
        p = subprocess.run(["git", "-C", REPO, "rev-parse", "--git-common-dir"],
                           capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    if p.returncode != 0:
        return None
    d = p.stdout.strip()
    if not os.path.isabs(d):
        d = os.path.join(REPO, d)
    return os.path.dirname(os.path.abspath(d))


def source_dir():
    """The shared oracle folder (with build.sh and the develop source)."""
    cands = []
    if os.environ.get("ORACLE_SRC_DIR"):
        cands.append(os.environ["ORACLE_SRC_DIR"])
    roots = [REPO]
    main = _git_common_root()
    if main and main != REPO:
        roots.append(main)
    for r in roots:
        cands.append(os.path.join(os.path.dirname(r), "shared", "oracles", "lammps-develop"))
    for c in cands:
        if os.path.exists(os.path.join(c, "build.sh")):
            return os.path.abspath(c)
    raise RuntimeError("oracle sources not found (tried %s); set ORACLE_SRC_DIR" % ", ".join(cands))


def set_bin_dir(path):
    global _bin_dir
    _bin_dir = os.path.abspath(path)


def bin_dir():
    """Directory holding the built `oracle` binary; builds it into target/ if needed."""
    global _bin_dir
    if _bin_dir is None:
        if os.environ.get("ORACLE_BIN_DIR"):
            _bin_dir = os.path.abspath(os.environ["ORACLE_BIN_DIR"])
        else:
            _bin_dir = os.path.join(REPO, "target", "oracle-develop")
    if not os.access(os.path.join(_bin_dir, "oracle"), os.X_OK):
        build(_bin_dir)
    return _bin_dir


def build(outdir):
    src = source_dir()
    print("develop_oracle: building the oracle into %s (%s/build.sh)" % (outdir, src),
          file=sys.stderr, flush=True)
    p = subprocess.run(["sh", os.path.join(src, "build.sh"), outdir], capture_output=True,
                       text=True)
    if p.returncode != 0 or not os.access(os.path.join(outdir, "oracle"), os.X_OK):
        raise RuntimeError("oracle build failed:\n" + p.stdout[-2000:] + p.stderr[-2000:])


def binary():
    return os.path.join(bin_dir(), "oracle")


def call(mode, obj, timeout=3600):
    """Run `oracle MODE` on the JSON object obj: (status, parsed stdout or None, stderr)."""
    fd, path = tempfile.mkstemp(prefix="rdem_oracle_", suffix=".json")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(obj, fh)
        p = subprocess.run([binary(), mode, path], capture_output=True, text=True,
                           timeout=timeout)
    finally:
        os.remove(path)
    out = json.loads(p.stdout) if p.returncode == 0 else None
    return p.returncode, out, p.stderr


def _checked(mode, obj):
    st, out, err = call(mode, obj)
    if st != 0:
        raise OracleError(st, err)
    return out


def forces(scene):
    return _checked("forces", scene)


def sequence(seq):
    return _checked("sequence", seq)


def run(scene):
    return _checked("run", scene)


def version():
    p = subprocess.run([binary(), "--version"], capture_output=True, text=True, check=True)
    return p.stdout.strip()


def source_sha256():
    with open(os.path.join(source_dir(), SOURCE_REL), "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


def _split_w(d):
    out = {}
    for k, v in d.items():
        if k == "w":
            out["w_ja"], out["w_diss"] = v[0], v[1]
        else:
            out[k] = v
    return out


def to_cli(out):
    """Oracle output -> rapier-dem output ("w": [a, b] -> "w_ja": a, "w_diss": b)."""
    if "frames" in out:
        return {"frames": [_split_w(f) for f in out["frames"]]}
    if "snapshots" in out:
        return {"snapshots": [_split_w(s) for s in out["snapshots"]]}
    return _split_w(out)


def main(argv):
    args = list(argv)
    if args[:1] == ["--oracle-dir"] and len(args) >= 2:
        set_bin_dir(args[1])
        args = args[2:]
    if args == ["--version"]:
        print(version())
        return 0
    if len(args) < 2 or args[0] not in ("forces", "sequence", "run"):
        print("usage: develop_oracle.py [--oracle-dir DIR] forces|sequence|run FILE "
              "[--engine E]", file=sys.stderr)
        return 2
    mode, path, rest = args[0], args[1], args[2:]
    if rest and not (mode == "run" and len(rest) == 2 and rest[0] == "--engine"):
        print("develop_oracle.py: unexpected arguments %s" % rest, file=sys.stderr)
        return 2
    p = subprocess.run([binary(), mode, path], capture_output=True, text=True)
    if p.returncode != 0:
        sys.stderr.write(p.stderr)
        return p.returncode
    sys.stdout.write(json.dumps(to_cli(json.loads(p.stdout))) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
