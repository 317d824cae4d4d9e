"""The episodes of the proving ground: geometries from the project's own samplers under a key of their own.

`SIM2SIM_KEY` is used for nothing else: not a training seed (runs use PRNGKey(seed) for small seeds), not the
evaluation, validation or clean-test keys of `lfjax.evaluate`. Episode i of a set with seed K is drawn from
fold_in(fold_in(PRNGKey(SIM2SIM_KEY), K), i), so it does not depend on how many episodes are drawn.
"""

from __future__ import annotations

import jax
import numpy as np

from lfjax.env import geometry as geo
from lfjax.env.params import EnvParams

SIM2SIM_KEY = 90_210
GEOMETRIES = geo.SOLVED_GEOMETRIES  # the settings the proving ground draws


def draw_geometries(name: str, num_episodes: int, seed: int = 0) -> list[EnvParams]:
    """`num_episodes` geometries of an evaluation setting (world.md §12): `hard` is the one fixed Hard
    geometry with the evaluator's start jitter (strength 0), `generalization` a fresh full-strength randomised
    geometry per episode (strength 1) → a list of unbatched `EnvParams` (float32 leaves)."""
    if name not in GEOMETRIES:
        raise ValueError(f"geometry must be one of {list(GEOMETRIES)}, got {name!r}")
    dist = geo.as_distribution(name)
    base = jax.random.fold_in(jax.random.PRNGKey(SIM2SIM_KEY), seed)
    keys = jax.vmap(lambda i: jax.random.fold_in(base, i))(np.arange(num_episodes))
    batch = jax.device_get(jax.jit(jax.vmap(dist.sample))(keys))
    return [jax.tree_util.tree_map(lambda x, i=i: x[i], batch) for i in range(num_episodes)]
