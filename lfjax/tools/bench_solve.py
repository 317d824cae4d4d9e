"""What `scripts/bench_solve.py` runs; the script parses the flags and calls these. The script's own text:

Time-to-solve per seed, as a user sees it: each seed trained alone by `scripts/run.py` in a fresh process,
one after another. Its time to solve is that process's wall clock (start-up, compile, training, the export);
its greedy evaluation on Hard and fresh geometries (the evaluation key) is timed apart. JAX's persistent
compile cache starts empty (`--cache fresh`): the first seed compiles, the others load the program, as a
user's second run does. Prints a table and writes JSON.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def _median(xs: list[float]) -> float | None:
    return round(float(np.median(xs)), 1) if xs else None


def _cache_env(mode: str) -> tuple[dict, callable]:
    """The runs' environment for JAX's persistent compile cache (`lfjax.cli.compile_cache`) and a function that
    says, before a run, whether the cache already holds programs ("warm") or not ("cold", "off")."""
    env = {k: v for k, v in os.environ.items() if k != "JAX_COMPILATION_CACHE_DIR"}
    if mode == "off":
        return env | {"LFJAX_COMPILE_CACHE": "off"}, lambda: "off"
    folder = Path(tempfile.mkdtemp(prefix="bench_solve_cache_")) if mode == "fresh" else Path(mode)
    env["LFJAX_COMPILE_CACHE"] = str(folder)
    return env, lambda: "warm" if folder.is_dir() and any(folder.iterdir()) else "cold"


def _evaluate(seed_dir: Path, episodes: int) -> dict:
    """Greedy success on Hard and fresh geometries with the evaluation key (in this process)."""
    import jax

    import lfjax
    from lfjax.evaluation.evaluator import EVAL_KEY

    policy, key = lfjax.load_policy(seed_dir), jax.random.PRNGKey(EVAL_KEY)
    return {g: lfjax.evaluate(policy, g, num_episodes=episodes, key=key) for g in ("hard", "generalization")}
