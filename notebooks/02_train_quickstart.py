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
# # Train the leader in a notebook
#
# The README default: PQN (parallel Q(λ), `configs/pqn.yaml`) trains the leader on freshly randomised
# geometries for 3M env steps, about two to three minutes on two CPU cores, then its learning curve and a
# greedy evaluation on Hard and on fresh geometries. The whole training loop is one compiled
# `jax.lax.scan` per chunk; `lfjax train --seed 0..4` on the command line vmaps several seeds.
# `CONFIG` and `STEPS` below choose another shipped config or budget (`lfjax train --print-config` shows
# every field).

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
import os
import tempfile
from pathlib import Path

CONFIG = os.environ.get("LFJAX_QUICKSTART_CONFIG", "pqn")  # a shipped config name (configs/<name>.yaml)
STEPS = int(os.environ.get("LFJAX_QUICKSTART_STEPS", "0"))  # 0: the config's own budget
EVAL_EPISODES = int(os.environ.get("LFJAX_QUICKSTART_EVAL", "500"))

import jax
import matplotlib.pyplot as plt
import numpy as np

import lfjax
from lfjax.baselines import RandomPolicy
from lfjax.config import load_config
from lfjax.experiment import run_experiment
from lfjax.monitor import read_log

config = load_config(CONFIG, {"pqn": {"total_env_steps": STEPS}} if STEPS else None)
print(config.run.name, "| algorithm:", config.algorithm, "| env steps:", config.pqn.total_env_steps,
      "| envs:", config.num_envs, "| frame_stack:", config.frame_stack)

# %% [markdown]
# ## Train one seed

# %%
out = Path(tempfile.mkdtemp(prefix="lfjax_quickstart_"))
result = run_experiment(config, [0], out, progress=True)
print(result.status, "after", result.chunks, "chunks; outputs in", out)

# %% [markdown]
# ## Learning curve: training success over the last episodes, return, and Q

# %%
log = read_log(out / "seed0")
steps = np.array([r["env_steps"] for r in log]) / 1e6
fig, ax = plt.subplots(1, 3, figsize=(13, 3.2))
ax[0].plot(steps, [r["success_window"] for r in log])
ax[0].set(xlabel="env steps (millions)", ylabel="success (last episodes)", ylim=(-0.02, 1.02))
ax[1].plot(steps, [r["return_window"] for r in log])
ax[1].set(xlabel="env steps (millions)", ylabel="return (last episodes)")
ax[2].plot(steps, [r["q_abs_max"] for r in log], label="max |Q|")
ax[2].plot(steps, [r["epsilon"] * 100 for r in log], "--", label="ε × 100")
ax[2].set(xlabel="env steps (millions)")
ax[2].legend()
fig.tight_layout()

# %% [markdown]
# ## Greedy evaluation against a random policy (d_coll = 0.50, the fixed evaluation key)
# "Solved" in this project: Hard ≥ 99% and fresh geometries ≥ 99%, 500 episodes each.

# %%
from lfjax.evaluation.evaluator import EVAL_KEY

policy = lfjax.load_policy(out / "seed0")
key = jax.random.PRNGKey(EVAL_KEY)
for name, pol in (("trained", policy), ("random", RandomPolicy())):
    for g in ("hard", "generalization"):
        m = lfjax.evaluate(pol, g, num_episodes=EVAL_EPISODES, key=key)
        lo, hi = m["success_ci95"]
        print(f"{name:8s} {g:15s} success {100 * m['success_rate']:5.1f}% (95% CI {100 * lo:.1f}–{100 * hi:.1f}%), "
              f"collision {100 * m['collision_rate']:5.1f}%")
