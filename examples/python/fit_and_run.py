"""Fit a skill to a demonstration, roll it out, run the biomimetic law on it, and plot.

Then the experiment's law offline on a trial's log with `compliant.Law.run`. A notebook-style
walk through the `compliant` Python package (each `# %%` block is a cell; run
it as a script, or open it in an editor that knows cells). Everything is computed by the Rust
code the `compliant` command line runs.

    python examples/python/fit_and_run.py [--out DIR]

writes DIR/fit_and_run.png (default: examples/python/out/) and prints what it measured. The
Python tests run it (crates/compliant-py/tests/test_examples.py).
"""

# %% Set-up
import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt
import numpy as np

import compliant

ROOT = Path(__file__).resolve().parents[2]
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "out")
args = parser.parse_args()
args.out.mkdir(parents=True, exist_ok=True)

# %% 1. A demonstration: a 10 cm x 5 cm line in 1 s, pressing 2 N on a surface (t, x, y, z,
# fx, fy, fz; see examples/demos/line_xyz.csv). From a CSV file, or from NumPy arrays.
demo = compliant.Demonstration.from_csv(ROOT / "examples" / "demos" / "line_xyz.csv")
print(demo)

# %% 2. Phase 1: fit the motion (DMP, eqs 24-30) and the desired force (eqs 31-33). The config
# is `compliant fit --config`'s skill TOML, here as a dict.
skill = compliant.fit(demo, config={"basis": {"type": "gaussian", "n": 15}})
print(skill)
print("fit RMSE per DOF [mm]:", np.round(skill.fit_rmse * 1e3, 3))
print("desired-force RMSE per DOF [N]:", np.round(skill.force_rmse, 3))

# %% 3. Roll it out: as demonstrated, and to a new goal (spatial scaling) more slowly
# (temporal scaling): the same rollout the controller steps every tick.
dt = 0.001
same = skill.rollout(dt=dt)
moved = skill.rollout(goal=skill.goal + [0.0, 0.05, 0.0], duration=1.5 * skill.duration, dt=dt)
err = same["x"] - np.array([np.interp(same["t"], demo.t, demo.position[:, j]) for j in range(3)]).T
print(f"rollout vs demonstration: max |error| {np.abs(err).max() * 1e3:.2f} mm")
print(f"moved rollout ends at {np.round(moved['x'][-1], 4)} (goal {np.round(skill.goal + [0, 0.05, 0], 4)})")

# %% 4. Phase 2: reproduce with online adaptation of stiffness, damping and feedforward force.
# quick_pointmass.toml learns this skill from the same demonstration and reproduces it on a
# simulated 2 kg point mass pressing on a stiff surface: A the biomimetic law, B fixed
# impedance, C the law with the surface 2 mm higher than demonstrated. `compliant.run` is
# `compliant run` (temporary run directory, no database): summary and per-tick series back.
results = compliant.run(ROOT / "examples" / "experiments" / "quick_pointmass.toml")
print(results)
for t in results:
    s = t.summary
    print(
        f"  {t.condition}: tool RMSE {np.round(np.array(s['tool_rmse']) * 1e3, 2)} mm, "
        f"force RMSE {np.round(s['force_rmse'], 2)} N, {t.ticks} ticks"
    )
a, b, c = (results.trial(n) for n in "ABC")
print(
    f"stiffness K_S,z: law from {a['k_s_z'][0]:.0f} to {a['k_s_z'][-1]:.0f} N/m, "
    f"fixed {b['k_s_z'][0]:.0f} N/m throughout"
)

# %% 5. The law offline on the log: `compliant.Law` builds the experiment's [law] by name and
# `Law.run` steps it over the whole recorded trial A (its measured x, xd, f_ext, the desired
# force and phase it logged, and the encoder's reference: row 0 the start at rest, row k the
# rollout's row k - 1). It gives back what the law did inside the control loop.
law_toml = (ROOT / "examples" / "experiments" / "quick_pointmass.toml").read_text()
law = compliant.Law(law_toml.split("[law]", 1)[1].split("[metrics]", 1)[0], skill=skill)
col = lambda trial, p: np.stack([trial[f"{p}_{c}"] for c in "xyz"], axis=1)  # noqa: E731
ro = skill.rollout(dt=dt, t_end=a.ticks * dt)
x_r = np.vstack([skill.start, ro["x"][: a.ticks - 1]])
xd_r = np.vstack([np.zeros(3), ro["xd"][: a.ticks - 1]])
offline = law.run(col(a, "x"), col(a, "xd"), x_r, xd_r, col(a, "f_d"), col(a, "f_ext"), a["phase"], dt, t=a["t"])
print(
    f"Law.run on trial A's log: max |K_S offline - K_S online| = "
    f"{np.abs(offline['k_s'] - col(a, 'k_s')).max():.3g} N/m over {a.ticks} ticks"
)
# ... and what the law would have done on the fixed-impedance trial B's log (its own errors).
on_b = law.run(col(b, "x"), col(b, "xd"), x_r, xd_r, col(b, "f_d"), col(b, "f_ext"), b["phase"], dt, t=b["t"])

# %% 6. Plot: the demonstration and the rollouts, the adapted stiffness, the contact force.
fig, ax = plt.subplots(2, 2, figsize=(11, 7), constrained_layout=True)
ax[0, 0].plot(demo.position[:, 0], demo.position[:, 1], "k", lw=3, alpha=0.4, label="demonstration")
ax[0, 0].plot(same["x"][:, 0], same["x"][:, 1], label="rollout")
ax[0, 0].plot(moved["x"][:, 0], moved["x"][:, 1], "--", label="new goal, 1.5x slower")
ax[0, 0].plot(a["tool_x"], a["tool_y"], ":", label="reproduction A (law)")
ax[0, 0].set(xlabel="x [m]", ylabel="y [m]", title="path")
ax[0, 0].legend(fontsize=8)
ax[0, 1].plot(demo.t, demo.force[:, 2], "k", lw=3, alpha=0.4, label="demonstrated f_z")
ax[0, 1].plot(same["t"], same["force"][:, 2], label="desired force F_d,z")
ax[0, 1].set(xlabel="t [s]", ylabel="N", title="desired force")
ax[0, 1].legend(fontsize=8)
for t in (a, b, c):
    ax[1, 0].plot(t["t"], t["k_s_z"], label=f"{t.condition}")
ax[1, 0].plot(a["t"], offline["k_s"][:, 2], "k:", label="A offline (Law.run)")
ax[1, 0].plot(b["t"], on_b["k_s"][:, 2], "--", label="law on B's log (Law.run)")
for t in (a, b, c):
    ax[1, 1].plot(t["t"], t["f_ext_z"], label=f"{t.condition}")
ax[1, 0].set(xlabel="t [s]", ylabel="N/m", title="stiffness K_S,z")
ax[1, 0].legend(fontsize=8)
ax[1, 1].set(xlabel="t [s]", ylabel="N", title="sensed force f_ext,z")
ax[1, 1].legend(fontsize=8)
png = args.out / "fit_and_run.png"
fig.savefig(png, dpi=80)
print(f"wrote {png}")
