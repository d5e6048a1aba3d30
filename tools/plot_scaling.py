#!/usr/bin/env python3
"""Draws docs/bench/scaling.png from docs/bench/results.json (tools/bench_scaling.py).
Needs matplotlib (`pip install matplotlib`).

    python3 tools/plot_scaling.py [--data docs/bench/results.json] [--out docs/bench/scaling.png]
"""

import argparse
import json
import os

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default=os.path.join(REPO, "docs", "bench", "results.json"))
    ap.add_argument("--out", default=os.path.join(REPO, "docs", "bench", "scaling.png"))
    a = ap.parse_args()
    data = json.load(open(a.data))
    rows = data["rows"]
    families = [f for f in ("squares", "pile", "lattice", "hopper") if any(r["family"] == f for r in rows)]
    fig, axes = plt.subplots(1, len(families), figsize=(3.6 * len(families), 3.6), sharey=False)
    if len(families) == 1:
        axes = [axes]
    series = [("lammps", "LAMMPS 2025, 1 core", "k", "s"), ("k1", "kernel, 1 thread", "C0", "o"),
              ("k2", "kernel, 2 threads", "C1", "o"), ("rapier", "Rapier engine, 1 thread", "C2", "^"),
              ("rapier_rot", "Rapier engine, Rapier's rotation", "C3", "v")]
    for ax, fam in zip(axes, families):
        rs = sorted((r for r in rows if r["family"] == fam), key=lambda r: r["bodies"])
        for key, label, color, marker in series:
            # Under 2,048 bodies the force field never uses its pool: "2 threads" is one.
            pts = [(r["bodies"], 1e-6 * r[key]["rate"]) for r in rs
                   if key in r and not (key == "k2" and r["bodies"] < 2048)]
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker=marker, color=color, label=label)
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_ylim(bottom=0)
        ax.set_title(fam)
        ax.set_xlabel("bodies")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("M body-steps / s")
    handles, labels = [], []
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8)
    fig.suptitle("rapier-dem vs LAMMPS 22 Jul 2025, same machine, same run (%s)"
                 % data["meta"].get("machine", ""), fontsize=9)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(a.out, dpi=90)
    print("wrote", a.out)


if __name__ == "__main__":
    main()
