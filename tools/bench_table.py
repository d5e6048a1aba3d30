#!/usr/bin/env python3
"""The results table of BENCHMARKS.md from `tools/bench_scaling.py` output.

    python3 tools/bench_table.py docs/bench/results.json [OTHER_RUN.json ...]

The first file is the reference run: its body-steps/s are printed. Each ratio is the
reference run's, with in brackets its range over all the files given (runs of the same
binary at other times: this machine's speed drifts, so ratios are only compared within a
run). Standard library only.
"""

import json
import sys

LABELS = {"squares": "in.squares gas", "pile": "mixed pile", "lattice": "cohesive lattice",
          "hopper": "hopper discharge"}


def rate(row, key):
    return (row or {}).get(key, {}).get("rate")


def ratio_cell(values, bold=False):
    """values[0] is the reference run's ratio; the bracket gives the range over all runs."""
    vals = [v for v in values if v is not None]
    if values[0] is None:
        return "–"
    head = ("**%.2f**" if bold else "%.2f") % values[0]
    lo, hi = min(vals), max(vals)
    if len(vals) > 1:
        head += " (%.2f–%.2f)" % (lo, hi) if hi - lo >= 0.005 else " (%.2f)" % lo
    return head


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    print_table([json.load(open(p))["rows"] for p in sys.argv[1:]])


def print_table(all_rows):
    """Prints the Markdown table; all_rows[0] is the reference run's rows, the rest other runs."""
    runs = [{r["scene"]: r for r in rows} for rows in all_rows]
    ref = all_rows[0]
    print("| scene | bodies | LAMMPS | kernel, 1 thread | vs LAMMPS | kernel, 2 threads | 2 vs 1 "
          "| Rapier engine | vs LAMMPS | Rapier's rotation | vs LAMMPS | Rapier engine, 2 threads "
          "| vs LAMMPS | state B/body |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in ref:
        s = r["scene"]
        rows = [run.get(s) for run in runs]

        def vs(key, over="lammps"):
            out = []
            for row in rows:
                a, b = rate(row, key), rate(row, over)
                out.append(a / b if (a and b) else None)
            return out

        cells = ["%s `%s`" % (LABELS.get(r["family"], r["family"]), s),
                 "{:,}".format(r["bodies"]), "%.2e" % rate(r, "lammps"),
                 "%.2e" % rate(r, "k1"), ratio_cell(vs("k1"), bold=True)]
        if r["bodies"] >= 2048:
            cells += ["%.2e" % rate(r, "k2"), ratio_cell(vs("k2", "k1"))]
        else:
            cells += ["(one thread below 2,048 bodies)", "–"]
        for key in ("rapier", "rapier_rot", "rapier2"):
            v = rate(r, key)
            cells += ["%.2e" % v, ratio_cell(vs(key))] if v else ["–", "–"]
        cells.append(str(r["k1"].get("bytes_per_body", "–")))
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
