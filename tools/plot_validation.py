#!/usr/bin/env python3
"""Plots docs/validation/validation.json (from `cargo run --release --example validation`)
into docs/validation/*.png. Needs matplotlib (`pip install matplotlib`)."""

import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(os.path.dirname(HERE), "docs", "validation")
data = json.load(open(os.path.join(OUT, "validation.json")))


def save(fig, name):
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, name), dpi=90)
    print("wrote", os.path.join(OUT, name))


# Restitution and contact time against the damped oscillator.
fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
for key, label, marker in [("disk_impacts", "disk–disk", "o"), ("square_impacts", "square face-on", "s")]:
    rows = data[key]
    c = [r["c_n"] for r in rows]
    a.plot(c, [r["restitution"] for r in rows], marker, label=label + " (simulated)")
    a.plot(c, [r["restitution_closed_form"] for r in rows], "-", lw=1, label=label + " closed form")
    b.plot(c, [r["contact_time"] for r in rows], marker, label=label + " (simulated)")
    b.plot(c, [r["contact_time_closed_form"] for r in rows], "-", lw=1, label=label + " closed form")
a.set(xlabel="c_n", ylabel="restitution e", title="e = exp(-πη/√(1-η²))")
b.set(xlabel="c_n", ylabel="contact time", title="t_c = π/(ω₀√(1-η²))")
a.legend(fontsize=7)
b.legend(fontsize=7)
save(fig, "restitution.png")

# Incline: block holding / sliding / creeping, disk rolling.
inc = data["incline"]
g = inc["g"]
fig, ax = plt.subplots(figsize=(7, 4.5))
for key, label in [("hold", "block, history, tan θ = 0.8 μ"), ("slide", "block, history, tan θ = 1.6 μ"),
                   ("creep", "block, no history, tan θ = 0.8 μ"), ("roll", "disk, history (rolling)")]:
    r = inc[key]
    t = [s[0] for s in r["series"]]
    ax.plot(t, [s[2] for s in r["series"]], label=label)
th = inc["slide"]["theta"]
mu = inc["slide"]["mu"]
t = [s[0] for s in inc["slide"]["series"]]
ax.plot(t, [g * (math.sin(th) - mu * math.cos(th)) * x for x in t], "k--", lw=1, label="g(sin θ − μ cos θ)·t")
th = inc["roll"]["theta"]
ax.plot(t, [2 / 3 * g * math.sin(th) * x for x in t], "k:", lw=1, label="⅔ g sin θ·t")
ax.set(xlabel="time", ylabel="down-slope speed", title="incline")
ax.legend(fontsize=7)
save(fig, "incline.png")

# Energy audit.
fig, ax = plt.subplots(figsize=(7, 4.5))
for r in data["energy_audit"]:
    e0 = r["series"][0][4]
    ax.plot([s[0] for s in r["series"]], [s[4] - e0 for s in r["series"]], lw=0.8, label="dt = %g" % r["dt"])
ax.set(xlabel="time", ylabel="KE + PE − w_ja − w_diss (shifted)", title="energy audit, no damping")
ax.legend()
save(fig, "energy.png")

# Cohesive rest overlap.
r = data["cohesive_rest"]
fig, ax = plt.subplots(figsize=(7, 4))
ax.plot([s[0] for s in r["series"]], [s[1] for s in r["series"]], label="separation R")
ax.axhline(r["separation_closed_form"], color="k", ls="--", lw=1, label="−k_na r_c/(k_n − k_na)")
ax.set(xlabel="time", ylabel="R", title="cohesive pair at rest")
ax.legend()
save(fig, "cohesion.png")
sys.exit(0)
