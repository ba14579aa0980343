"""A heavy box held by friction, three ways to settle its internal force (issue 14).

The UR5 and the Panda press flat pads (μ = 0.5, four corner contacts each) on opposite faces of
a 6 kg box (``scenarios/heavy_box_pads.toml``). Friction must carry the weight, so the pads need
a squeeze of about m g / μ ≈ 118 N. Three controllers carry the box along the same path:

- **Example 2, fixed squeeze**: equal load shares plus the default 20 N squeeze;
- **non-squeezing**: the non-squeezing distribution (eq. 28–31) with ε_d = 0, no squeeze at all;
- **optimal**: ε_d chosen at every control step by the optimal load distribution (least
  weighted torque under the URDF torque limits, every corner force in its friction cone, μ
  planned at 80 %).

The truth keeps rigid grasps; each run reports every corner's friction margin μ f_n − ‖f_t‖
(most favourable split of the true wrench; negative: the pad would slip) and the torque
ratio |τ_j| / limit_j. Prints a table and saves ``optimal_distribution.png`` (smallest margin
and worst torque ratio against time).

    python examples/optimal_distribution.py [--duration S] [--out DIR]
"""

import re
import time

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

import closedchain as cc  # noqa: E402
from _common import REPO, arguments  # noqa: E402

duration, out = arguments(__doc__.split("\n\n")[0])
path = REPO / "scenarios" / "heavy_box_pads.toml"
optimal = path.read_text(encoding="utf-8")
table = re.compile(r"(?ms)^\[internal_force\]\n.*?(?=^\[trajectory\])")
squeeze = table.sub("[internal_force]\nsqueeze = 20.0\n\n", optimal)
non_squeezing = table.sub("[internal_force]\n\n", optimal).replace(
    '[distribution]\nkind = "example2"\nshares = [0.5, 0.5]', '[distribution]\nkind = "non_squeezing"'
)
assert squeeze != optimal and "non_squeezing" in non_squeezing

runs = {}
for label, text in [
    ("Example 2, 20 N squeeze", squeeze),
    ("non-squeezing", non_squeezing),
    ("optimal", optimal),
]:
    sc = cc.load_scenario_string(text, base_dir=path.parent)
    start = time.perf_counter()
    runs[label] = cc.simulate(sc, duration=duration)
    runs[label].summary["wall"] = time.perf_counter() - start

print(f"{runs['optimal'].scenario.name}; {runs['optimal'].samples} samples per run")
head = f"{'strategy':<24} {'UR5 peak':>14} {'Panda peak':>14} {'steps > limit':>13} {'min margin':>11}  verdict"
print(head)
print("-" * len(head))
for label, r in runs.items():
    s = r.summary
    (p1, r1), (p2, r2) = s["torque_peaks"]
    m = s["friction_margin_min"]
    verdict = "would slip" if m < 0 else "holds"
    if s["steps_over_limit"]:
        verdict += ", over a torque limit"
    print(
        f"{label:<24} {p1:7.1f} N·m {100 * r1:3.0f}% {p2:7.1f} N·m {100 * r2:3.0f}% "
        f"{s['steps_over_limit']:13d} {m:9.2f} N  {verdict}"
    )
s = runs["optimal"].summary
print(
    f"optimal: {s['optimal_infeasible_steps']} infeasible steps, control step mean "
    f"{s['control_step_ns_mean'] / 1e3:.0f} µs (the solve inside it), run {s['wall']:.2f} s wall"
)
assert runs["Example 2, 20 N squeeze"].summary["friction_margin_min"] < 0.0, "the 20 N squeeze should slip"
assert runs["non-squeezing"].summary["friction_margin_min"] < 0.0, "no squeeze should slip"
assert runs["optimal"].summary["friction_margin_min"] >= 0.0, "the optimal squeeze should hold"

fig = Figure(figsize=(9, 6), layout="constrained")
ax1, ax2 = fig.subplots(2, 1, sharex=True)
for label, r in runs.items():
    ax1.plot(r.t, np.min(r.friction_margins, axis=1), label=label)
    ax2.plot(r.t, 100 * r.torque_ratio, label=label)
ax1.axhline(0.0, color="k", lw=0.8)
ax1.set_ylabel("smallest friction margin, N")
ax1.set_title("6 kg box on μ = 0.5 pads: below 0 a pad would slip")
ax1.legend(loc="center right")
ax2.axhline(100.0, color="k", lw=0.8)
ax2.set_ylabel("worst |τ| / limit, %")
ax2.set_xlabel("t, s")
fig.savefig(out / "optimal_distribution.png", dpi=100)
print(f"wrote {out / 'optimal_distribution.png'}")
