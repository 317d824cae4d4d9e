"""Platoons (world.md §16): N followers, topologies, the channel, start poses, collisions, platoon success,
the observation layout. The N = 1 env is checked bit for bit against golden trajectories of the env before
followers became a chain (tests/data/golden_env_n1.npz, scripts/record_golden_env.py)."""

from __future__ import annotations

import dataclasses
import functools
import math
import pathlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfjax.env import geometry as geo
from lfjax.env import follower as fol
from lfjax.env.env import OUTCOMES, EnvConfig, LeaderFollowerEnv, ObsLayout, start_chain
from lfjax.env.lidar import clearance

GOLDEN = pathlib.Path(__file__).parent / "data" / "golden_env_n1.npz"
CODE = {name: i for i, name in enumerate(OUTCOMES)}
KEY = jax.random.PRNGKey(0)


@functools.lru_cache(maxsize=None)
def _jitted(cfg: EnvConfig):
    env = LeaderFollowerEnv(cfg)
    return env, jax.jit(env.reset), jax.jit(env.step)


def _golden_episode(data, e: int) -> tuple[geo.EnvParams, np.ndarray, dict[str, np.ndarray]]:
    prefix = f"ep{e}/"
    params = geo.EnvParams(**{k[len(prefix) + 7:]: data[k] for k in data if k.startswith(prefix + "params/")})
    leaves = {k[len(prefix):]: data[k] for k in data if k.startswith(prefix) and "/params/" not in k
              and not k.endswith("/actions")}
    return params, data[prefix + "actions"], leaves


# ---------------------------------------------------------------- N = 1 is today's env, bit for bit
def test_n1_matches_golden():
    data = np.load(GOLDEN)
    episodes = sorted({int(k.split("/")[0][2:]) for k in data})
    _, reset, step = _jitted(EnvConfig(num_followers=1))
    for e in episodes:
        params, actions, golden = _golden_episode(data, e)
        s = reset(KEY, params)
        states = [s]
        for t, a in enumerate(actions):
            s = step(jax.random.fold_in(KEY, 1000 + t), s, jnp.int32(a), params)  # any key: the channel is fixed
            states.append(s)
        flat = [dict((("/".join(str(getattr(p, "name", getattr(p, "key", p))) for p in path)), np.asarray(x))
                     for path, x in jax.tree_util.tree_flatten_with_path(st)[0]) for st in jax.device_get(states)]
        for name, want in golden.items():
            got = np.stack([f[name] for f in flat])
            got = got.reshape(want.shape)  # follower [T, 1, 3] → [T, 3], delay_buffer [T, 1, L, 3] → [T, L, 3]
            assert got.dtype == want.dtype, name
            assert np.array_equal(got, want), f"episode {e}: {name} differs (max |Δ| "\
                f"{np.max(np.abs(got.astype(np.float64) - want.astype(np.float64)))})"
