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
# A small training run of the full architecture (Dueling Double DQN + PER + 3-frame stacking + golden-ratio
# actions) on the phase-1 geometry, then its learning curve and a greedy evaluation. This is
# `configs/quick.yaml` with a smaller budget: `EPISODES` below (600 is enough to see success rise; the
# DQN's small run uses 3,000). The whole training loop is one compiled `jax.lax.scan` per chunk.

# %%
# On Colab only: install the package (elsewhere it is expected to be installed already, e.g. `pip install -e .`).
import os
import subprocess
import sys

# The repository to install from on Colab: set LFJAX_PIP (e.g. `%env LFJAX_PIP=git+https://github.com/you/lfjax`).
LFJAX_PIP = os.environ.get("LFJAX_PIP", "git+https://github.com/<org>/lfjax")
if "google.colab" in sys.modules:
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", LFJAX_PIP], check=True)

# %%
# ruff: noqa: E402
import json
import os
import tempfile
from pathlib import Path

EPISODES = int(os.environ.get("LFJAX_QUICKSTART_EPISODES", "600"))
EVAL_EPISODES = int(os.environ.get("LFJAX_QUICKSTART_EVAL", "100"))

import jax
import matplotlib.pyplot as plt
import numpy as np

import lfjax
from lfjax.baselines import RandomPolicy
from lfjax.config import load_config
from lfjax.experiment import run_experiment

_here = Path.cwd()
ROOT = next((p for p in (_here, _here.parent) if (p / "configs" / "quick.yaml").exists()), _here)
config = load_config(ROOT / "configs" / "quick.yaml",
                     {"episodes": EPISODES, "chunk_steps": 250,
                      "exploration": {"eps_decay_episodes": max(EPISODES // 2, 1)}})
print(config.name, "episodes:", config.episodes, "| frame_stack:", config.frame_stack,
      "| PER:", config.replay.prioritized, "| dueling:", config.agent.dueling)

# %% [markdown]
# ## Train (one seed; `--seed 0..4` on the command line vmaps several)

# %%
out = Path(tempfile.mkdtemp(prefix="lfjax_quickstart_"))
result = run_experiment(config, [0], out, progress=False)
print(result.status, "after", result.chunks, "chunks; outputs in", out)

# %% [markdown]
# ## Learning curve: success over the last 100 episodes, mean return, and Q

# %%
log = [json.loads(line) for line in (out / "seed0" / "log.jsonl").read_text().splitlines()]
episodes = np.array([r["episodes"] for r in log])
fig, ax = plt.subplots(1, 3, figsize=(13, 3.2))
ax[0].plot(episodes, [r["success_window"] for r in log])
ax[0].set(xlabel="episodes", ylabel="success (last 100)", ylim=(-0.02, 1.02))
ax[1].plot(episodes, [r["return_window"] for r in log])
ax[1].set(xlabel="episodes", ylabel="return (last 100)")
ax[2].plot(episodes, [r["q_mean"] for r in log], label="mean Q (replayed)")
ax[2].plot(episodes, [r["epsilon"] * 100 for r in log], "--", label="ε × 100")
ax[2].set(xlabel="episodes")
ax[2].legend()
fig.tight_layout()

# %% [markdown]
# ## Greedy evaluation against a random policy (d_coll = 0.50, fixed evaluation key)

# %%
policy = lfjax.load_policy(out / "seed0")
key = jax.random.PRNGKey(0)
for name, pol in (("trained", policy), ("random", RandomPolicy())):
    m = lfjax.evaluate(pol, "easy", num_episodes=EVAL_EPISODES, key=key)
    lo, hi = m["success_ci95"]
    print(f"{name:8s} easy: success {100 * m['success_rate']:5.1f}% (95% CI {100 * lo:.0f}–{100 * hi:.0f}%), "
          f"collision {100 * m['collision_rate']:5.1f}%")
