"""A notebook-style walk through the paper's study from Python.

Run from the repository root:  python python/examples/paper_thresholds.py [OUT]

1. check the paper's scenario and look at its pocket;
2. the critical curves of the closed form (Eq. 5) and of the exact rolling model over a grid
   of F/W, vectorised;
3. run the scenario (the DEM thresholds of Figs. 9–10) and compare the DEM with the exact
   model point by point;
4. impulse events of a synthetic force record, judged by the exact model;
5. a protocol of one's own on the DEM: the settled grain pushed by a half-sine pulse.
A figure is drawn when matplotlib is installed.
"""

import math
import os
import sys

import numpy as np

import entrain

here = os.path.dirname(os.path.abspath(__file__))
scenario = os.path.join(here, "..", "..", "scenarios", "paper.ron")
out = sys.argv[1] if len(sys.argv) > 1 else os.path.join("out", "python-paper")

# 1. The scenario and its pocket.
info = entrain.check(scenario)
print(f"{info['name']}: θ0 = {math.degrees(info['theta0']):.3f}°, static threshold F/W = "
      f"{info['static_threshold']:.4f}, t_ff = {1e3 * info['t_ff']:.3f} ms, DEM dt = {info['dt']:.3e} s")
pivot = entrain.Pivot.from_scenario(scenario)

# 2. Critical curves, normalised as in the paper's Fig. 9: T/t_ff against F/W.
f = np.geomspace(0.4, 25.0, 200)
curves = {}
for lam in (0.27, 1.0):
    curves[("closed", lam)] = pivot.closed_duration(f, lam) / pivot.t_ff
    curves[("exact", lam)] = pivot.critical_duration(f, lam) / pivot.t_ff
gap = np.max(np.abs(curves[("closed", 1.0)] / curves[("exact", 1.0)] - 1))
print(f"closed form against the exact model over F/W 0.4–25 at λ = 1: at most {100 * gap:.1f} % apart")

# 3. The scenario's DEM thresholds against the exact model on the same points.
results = entrain.run(scenario, out=out, force=True)
dem = results.where(engine="dem", target="lambda=0.27")
exact = pivot.critical_duration(dem["f_over_w"], 0.27)
rel = dem["t_s"] / exact - 1
print(f"{results.rows} rows in {results.wall_s:.1f} s; DEM against exact at λ = 0.27:")
# The DEM search starts from the exact model's answer and closes a bracket of ±tolerance/2
# (5e-4 here) around the threshold; a difference of ~1e-7 with 2 runs means the DEM's threshold
# is inside the first bracket it tried, i.e. within 5e-4 of the exact model's.
for fw, r, n in zip(dem["f_over_w"], rel, dem["runs"]):
    print(f"  F/W = {fw:5.2f}: {r:+.1e} relative, {n} DEM runs")

# 4. Impulse events of a seeded synthetic record (F/W), each judged by the exact model: an
# event entrains when its impulse exceeds the critical impulse at its mean force.
rng = np.random.default_rng(1)
t = np.arange(0.0, 2.0, 1e-4)
noise = np.convolve(rng.standard_normal(t.size), np.ones(200) / 200, mode="same")
force = pivot.weight * np.clip(0.35 + 8.0 * noise, 0.0, None)
events = entrain.impulse_events(t, force, 0.5 * pivot.weight)
mean_fw = events["mean_force"] / pivot.weight
t_needed = pivot.critical_duration(mean_fw, 1.0, errors="nan")
moves = events["duration"] > t_needed
print(f"{len(events['start'])} events above F/W = 0.5; {int(moves.sum())} long enough for the crest")

# 5. One's own protocol: the settled grain, a half-sine pulse, run until it leaves or rests.
engine = entrain.Engine.from_scenario(scenario)
engine.track_energy(True)
engine.add_pulse(0, pivot.downstream, 6.0 * pivot.weight, 0.5 * pivot.t_ff, shape="half_sine")
why = engine.run_until(20 * pivot.t_ff, displacement=0.004, rest_speed=1e-4, rest_spin=1e-2,
                       rest_duration=0.2 * pivot.t_ff)
print(f"half-sine F/W = 6 for 0.5 t_ff: {why} at t = {1e3 * engine.time:.2f} ms; energies (J): "
      + ", ".join(f"{k} {v:.3e}" for k, v in engine.energies().items()))

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("(matplotlib is not installed: no figure)")
else:
    fig, ax = plt.subplots(figsize=(5, 4))
    for (model, lam), y in curves.items():
        ax.loglog(f, y, "-" if model == "exact" else "--", label=f"{model}, λ = {lam}")
    ax.loglog(dem["f_over_w"], dem["t_s"] / pivot.t_ff, "o", label="DEM, λ = 0.27")
    ax.set_xlabel("F/W")
    ax.set_ylabel("T / t_ff")
    ax.legend()
    path = os.path.join(out, "python_fig9.png")
    fig.savefig(path, dpi=120)
    print(f"figure: {path}")
