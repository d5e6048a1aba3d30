#!/usr/bin/env python3
"""Plots docs/validation/validation.json (from `cargo run --release --example validation`)
into docs/validation/*.png. Needs matplotlib (`pip install matplotlib`, e.g. in a venv
`.venv-plot`, which git ignores)."""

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


# Restitution and contact time against the damped oscillator (disks: k_n, c_n; face-on
# squares: two contacts, 2 k_n, 2 c_n), without a cutoff; the damping-zone cases (r_c > 0)
# as separate markers against their closed form.
fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
for case, label, marker in [("disk-disk", "disk–disk (k_n, c_n)", "o"),
                            ("squares face-on", "squares face-on (2k_n, 2c_n)", "s")]:
    rows = [r for r in data["impacts"] if r["case"] == case and r["cutoff"] == 0]
    c = [r["c_n"] for r in rows]
    a.plot(c, [r["restitution"] for r in rows], marker, label=label)
    a.plot(c, [r["restitution_closed_form"] for r in rows], "-", lw=1, color=a.lines[-1].get_color())
    b.plot(c, [r["contact_time"] for r in rows], marker, label=label)
    b.plot(c, [r["contact_time_closed_form"] for r in rows], "-", lw=1, color=b.lines[-1].get_color())
    for r in data["impacts"]:
        if r["case"] == case and r["cutoff"] > 0:
            a.plot([r["c_n"]], [r["restitution"]], marker, mfc="none", ms=10, color=a.lines[-1].get_color(),
                   label=label.split(" (")[0] + ", r_c %g: damping from R = EPS·rmin" % r["cutoff"])
            a.plot([r["c_n"]], [r["restitution_closed_form"]], "k+", ms=10)
a.set(xlabel="c_n", ylabel="restitution e", title="e = exp(−πη/√(1−η²)) (lines; + with the damping zone)")
b.set(xlabel="c_n", ylabel="contact time (R < 0)", title="t_c = π/(ω₀√(1−η²))")
a.legend(fontsize=7)
b.legend(fontsize=7)
save(fig, "restitution.png")

# Incline: block holding / sliding / creeping, disk rolling, with their closed forms.
inc = data["incline"]
g = inc["g"]
fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.5))
for key, label in [("slide", "block, history, tan θ = 1.6 μ, c_t = 1"),
                   ("roll", "disk, history (rolling)"),
                   ("creep", "block, no history, tan θ = 0.8 μ, c_t = 50"),
                   ("hold", "block, history, tan θ = 0.8 μ, c_t = 50")]:
    r = inc[key]
    ax.plot([s[0] for s in r["series"]], [s[2] for s in r["series"]], label=label)
r = inc["slide"]
th, mu, n_c, c_t = r["theta"], r["mu"], r["contacts"], r["c_t"]
a0 = g * (math.sin(th) - mu * math.cos(th))
tau = 1.0 / (n_c * c_t)
t = [s[0] for s in r["series"]]
# From the state after the first quarter: v = v_T + (v_s − v_T)·exp(−(t − t_s)/τ).
t_s, v_s = next((s[0], s[2]) for s in r["series"] if s[0] >= r["settle_steps"] * r["dt"])
ts = [x for x in t if x >= t_s]
ax.plot(ts, [a0 * tau + (v_s - a0 * tau) * math.exp(-(x - t_s) / tau) for x in ts], "k--", lw=1,
        label="dv/dt = g(sin θ − μ cos θ) − n_c c_t v/m")
r = inc["roll"]
lever = inc["roll_lever"]
a_roll = g * math.sin(r["theta"]) / (1 + 0.5 * 0.25 / lever ** 2)
ax.plot(t, [a_roll * x for x in t], "k:", lw=1, label="g sin θ/(1 + izz/(m r_c²))·t")
r = inc["creep"]
v_creep = g * math.sin(r["theta"]) / ((r["contacts"] + 1) * r["c_t"])
ax.axhline(v_creep, color="k", ls="-.", lw=1, label="m g sin θ/((n_c + 1) c_t)")
ax.set(xlabel="time", ylabel="down-slope speed", title="incline (fraige, k_n 1e5, μ 0.5)")
ax.legend(fontsize=7)
r = inc["hold"]
settle = r["settle_steps"] * r["dt"]
s0 = [s for s in r["series"] if s[0] >= settle]
bx.plot([s[0] for s in s0], [s[1] - s0[0][1] for s in s0])
bx.set(xlabel="time", ylabel="down-slope displacement since settling",
       title="block holding with history (tan θ = 0.8 μ): |Δx| ≤ %.1e" % r["creep"])
save(fig, "incline.png")

# Energy audits: the two cases, each at dt and dt/2 (the wander falls as dt²).
cases = []
for r in data["energy_audit"]:
    if r["case"] not in cases:
        cases.append(r["case"])
fig, axes = plt.subplots(1, len(cases), figsize=(5.5 * len(cases), 4.2))
for ax, case in zip(axes, cases):
    for r in data["energy_audit"]:
        if r["case"] != case:
            continue
        e0 = r["series"][0][4]
        ax.plot([s[0] for s in r["series"]], [s[4] - e0 for s in r["series"]], lw=0.8,
                label="dt = %g: relative drift %.1e, amplitude %.1e" % (r["dt"], r["drift"], r["amplitude"]))
    ax.set(xlabel="time", ylabel="KE + PE − w_ja − w_diss − E(0)", title=case)
    ax.legend(fontsize=7)
save(fig, "energy.png")

# Cohesive rest overlap.
fig, ax = plt.subplots(figsize=(7, 4))
for r in data["cohesive_rest"]:
    ax.plot([s[0] for s in r["series"]], [s[1] for s in r["series"]], label="%s (j_a %g)" % (r["case"], r["j_a"]))
    ax.axhline(r["separation_closed_form"], color=ax.lines[-1].get_color(), ls="--", lw=1)
ax.set(xlabel="time", ylabel="separation R", title="cohesive pair at rest: R = −j_a k_na r_c/(k_n − j_a k_na) (dashed)")
ax.set_ylim(-0.03, 0.06)
ax.legend()
save(fig, "cohesion.png")

# The pile audit: E − E(0) against the sum of the jumps the rules predict, and their
# difference (the smooth part).
p = data["pile"]
s = p["series"]
t = [x[0] for x in s]
fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.5))
ax.plot(t, [x[6] for x in s], label="E − E(0), E = KE + PE + gravity PE − w_ja − w_diss")
ax.plot(t, [x[7] for x in s], "--", label="sum of the predicted jumps (rules of the contact model)")
ax.set(xlabel="time", ylabel="energy", title="pile audit: %d grains, %d steps" % (p["config"]["grains"], p["steps"]))
ax.legend(fontsize=7)
bx.plot(t, [x[6] - x[7] for x in s])
bx.set(xlabel="time", ylabel="E − E(0) − predicted jumps",
       title="what the rules leave: the smooth part (largest KE %.0f)" % p["scale"])
save(fig, "pile.png")
sys.exit(0)
