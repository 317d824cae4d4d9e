# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.7
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Table 2 and Fig. 3 from the committed results
#
# Everything here is read from files in `results/` (no training): the reproduction table written by
# `python scripts/make_figures.py` (`results/table2.json`, once the trained runs are committed), the
# controller evaluations (`results/eval_*_all.json`), and one committed policy, re-evaluated live to show
# that a number in the table can be regenerated from its policy file. `N_EPISODES` sets the size of the
# live re-evaluation (the table itself uses 500).

# %%
# On Colab: clone the repository and install it (elsewhere: run from a clone after `pip install -e .`).
import os
import subprocess
import sys

LFJAX_REPO = os.environ.get("LFJAX_REPO", "https://github.com/lfjax/lfjax")  # the one place to change the URL
if "google.colab" in sys.modules:
    if not os.path.isdir("lfjax"):
        subprocess.run(["git", "clone", "--depth", "1", LFJAX_REPO, "lfjax"], check=True)
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "-e", "lfjax"], check=True)
    sys.path.insert(0, os.path.abspath("lfjax"))  # this kernel started before the install

# %%
# ruff: noqa: E402
import json
import os

import jax
import matplotlib.pyplot as plt
import numpy as np

import lfjax
from lfjax.resources import results_path

N_EPISODES = int(os.environ.get("LFJAX_TABLE2_EPISODES", "100"))
RESULTS = results_path()  # the clone's committed results/, wherever this notebook runs from
GEOMETRIES = ("easy", "medium", "hard", "generalization")

# %% [markdown]
# ## The table (trained variants, when committed) and the controllers

# %%
rows = {}
table_path = RESULTS / "table2.json"
if table_path.is_file():
    table = json.loads(table_path.read_text())
    for v, d in table["variants"].items():
        rows[v] = {g: d["aggregate"][g]["success_rate"] for g in GEOMETRIES}
    print("table2.json:", table["command"], "at", table["git_commit"][:10])
else:
    print("results/table2.json is not committed yet: showing the controller evaluations only")
for path in sorted(RESULTS.glob("eval_*_all.json")):
    data = json.loads(path.read_text())
    for name, per_geometry in data["results"].items():
        rows.setdefault(name, {g: per_geometry[g]["success_rate"] for g in GEOMETRIES})
quick = RESULTS / "quick" / "eval_all.json"
if quick.is_file():
    rows["quick (the DQN's small run)"] = {g: json.loads(quick.read_text())["results"]["seed0"][g]["success_rate"]
                                      for g in GEOMETRIES}
print(f"{'policy':<28}" + "".join(f"{g:>16}" for g in GEOMETRIES))
for name, r in rows.items():
    print(f"{name:<28}" + "".join(f"{100 * r[g]:>15.1f}%" for g in GEOMETRIES))

# %% [markdown]
# ## The paper's Table 2 (Hard) beside ours
# The paper's numbers are printed as the paper gives them (`table2.json` → `paper`); ours are the mean over
# seeds with the 95% bootstrap interval across seeds.

# %%
if table_path.is_file():
    print(f"{'variant':<20}{'seeds':>6}{'ours: Hard success':>28}{'paper: Hard success':>22}")
    for v, d in table["variants"].items():
        hard = d["aggregate"]["hard"]
        ci = hard["success_rate_ci95_seeds"] or [hard["success_rate"]] * 2
        paper = table["paper"].get(v, {}).get("success")
        print(f"{v:<20}{hard['seeds']:>6}{100 * hard['success_rate']:>12.1f}% [{100 * ci[0]:5.1f}, {100 * ci[1]:5.1f}]"
              f"{'–' if paper is None else f'{paper:.1f}%':>22}")

# %% [markdown]
# ## Fig. 3: success per evaluation configuration

# %%
fig, ax = plt.subplots(figsize=(8, 1.2 + 0.32 * len(rows)))
height = 0.8 / len(GEOMETRIES)
for j, g in enumerate(GEOMETRIES):
    ax.barh(np.arange(len(rows)) + (j - 1.5) * height, [100 * r[g] for r in rows.values()], height, label=g)
ax.set_yticks(np.arange(len(rows)), list(rows), fontsize=8)
ax.invert_yaxis()
ax.set(xlabel="success %", xlim=(0, 105))
ax.legend(ncol=4, fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
fig.tight_layout()

# %% [markdown]
# ## Re-evaluate one committed policy live

# %%
policy_dir = next((p for p in sorted((RESULTS / "runs").glob("*/seed0")) if (p / "policy.msgpack").is_file()),
                  RESULTS / "quick")
policy = lfjax.load_policy(policy_dir)
print("policy:", policy_dir.relative_to(RESULTS.parent), "| frame_stack", policy.frame_stack, "|", policy.action_table)
for g in ("easy", "hard"):
    m = lfjax.evaluate(policy, g, num_episodes=N_EPISODES, key=jax.random.PRNGKey(0))
    lo, hi = m["success_ci95"]
    print(f"{g:6s} success {100 * m['success_rate']:5.1f}% (95% CI {100 * lo:.0f}–{100 * hi:.0f}%, "
          f"{m['num_episodes']} episodes)")
