"""A recipe search read from its runs: each candidate is one run of several development seeds, vmapped, trained
with validation inside training and `run.stop_when_solved` (`lfjax.validator`). Per candidate: how many seeds
validated as solved, the env steps each took, and, with the recipe's single-seed training throughput measured
on this machine (`throughput`), the training seconds those env steps cost a seed trained alone.

These are development numbers (the validation key chose them); a winner is confirmed on seeds and keys used for
nothing else (`scripts/bench_solve.py`).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from lfjax.config import TrainConfig, from_record


def candidate_row(run_dir: Path) -> dict:
    """One candidate run → its config changes (the run's `--set`s), seeds, solved count and env steps to solved."""
    meta = json.loads((run_dir / "run.json").read_text())
    seeds, steps, best = meta["seeds"], {}, {}
    for s in seeds:
        summary = json.loads((run_dir / f"seed{s}" / "summary.json").read_text())
        v = summary["validation"]
        steps[s] = v["solved"]["env_steps"] if v["solved"] else None
        best[s] = min(v["best"]["success"].values())
    solved = [x for x in steps.values() if x is not None]
    command = meta.get("command") or ""
    sets = [a.split("=", 1) for a in command.split() if "=" in a and not a.startswith("--")]
    return {"name": run_dir.name, "changes": {k: v for k, v in sets if not k.startswith("run.")},
            "command": command, "seeds": seeds, "solved": len(solved), "env_steps_to_solved": steps,
            "env_steps_to_solved_median": float(np.median(solved)) if solved else None,
            "env_steps_to_solved_max": max(solved) if len(solved) == len(seeds) else None,
            "best_validation_min": best, "config": meta["config"]}


def throughput(config: TrainConfig, repeats: int = 5) -> float:
    """Env steps per second of one seed's PQN training iteration (the unbatched compiled program, no
    validation), the best of `repeats` after a warm-up."""
    import jax

    from lfjax.learners.pqn import PQNLearner

    learner = PQNLearner(config)
    iteration = jax.jit(learner.iteration)
    c = jax.jit(learner.init)(jax.random.PRNGKey(0))
    for _ in range(3):
        c, m = iteration(c)
    jax.block_until_ready(c)
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        c, m = iteration(c)
        jax.block_until_ready(c)
        best = min(best, time.perf_counter() - t)
    return learner.rollout_size / best


def with_seconds(row: dict, steps_per_s: float) -> dict:
    """`row` with its throughput and the training seconds of its env steps to solved (a seed alone)."""
    secs = {s: (None if x is None else round(x / steps_per_s, 1)) for s, x in row["env_steps_to_solved"].items()}
    solved = [x for x in secs.values() if x is not None]
    return {**row, "env_steps_per_s": round(steps_per_s), "train_s_to_solved": secs,
            "train_s_to_solved_median": round(float(np.median(solved)), 1) if solved else None,
            "train_s_to_solved_max": max(solved) if len(solved) == len(secs) else None}


def recipe_key(row: dict) -> str:
    """What decides a recipe's throughput: its config less the budget and the run section."""
    c = {k: v for k, v in row["config"].items() if k != "run"}
    c["pqn"] = {k: v for k, v in c.get("pqn", {}).items() if k != "total_env_steps"}
    return json.dumps(c, sort_keys=True)


def config_of(row: dict) -> TrainConfig:
    """The candidate's training config, as its run recorded it."""
    return from_record(row["config"])


def solve_row(path: Path) -> dict:
    """A `scripts/bench_solve.py` file as a point beside the candidates: each seed trained alone, its training
    loop's measured seconds (validation included) where its validation passed."""
    data = json.loads(path.read_text())
    rows = data["per_seed"].values()
    passed = [r["training_loop_wall_s"] for r in rows if (r.get("validation") or {}).get("solved")]
    return {"name": f"{Path(data['config']).stem} (seeds alone, measured)", "seeds": list(data["per_seed"]),
            "solved": len(passed), "train_s_to_solved_median": round(float(np.median(passed)), 1) if passed else None,
            "measured": True}


def figure(rows: list[dict], path: Path) -> Path:
    """The share of seeds solved against the median training seconds to solved, one point per candidate."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.8, 3.8))
    for r in rows:
        x = r.get("train_s_to_solved_median")
        if x is None:
            continue
        y = r["solved"] / len(r["seeds"])
        colour = "tab:orange" if r.get("measured") else ("tab:blue" if y == 1 else "tab:gray")
        ax.scatter(x, y, color=colour)
        ax.annotate(r["name"], (x, y), textcoords="offset points", xytext=(4, 3), fontsize=7)
    ax.set_xlabel("median training s to solved (blue, grey: from env steps; orange: measured)")
    ax.set_ylabel("share of seeds validated solved")
    ax.set_ylim(-0.05, 1.1)
    lo, hi = ax.get_xlim()
    ax.set_xlim(lo, hi + 0.25 * (hi - lo))  # room for the labels on the right
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


__all__ = ["candidate_row", "config_of", "figure", "recipe_key", "solve_row", "throughput", "with_seconds"]
