"""Start poses of a MuJoCo episode: the JAX world's own (world.md §2, §17), so both worlds start alike."""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp
import numpy as np

from lfjax.env.chain import start_chain
from lfjax.env.config import EnvConfig
from lfjax.env.kinematics import wrap_angle
from lfjax.env.params import EnvParams, as_arrays


def start_poses(params: EnvParams, num_followers: int = 1) -> np.ndarray:
    """The leader's start pose from `params` and the followers' start chain behind it → [N + 1, 3] float64
    (computed by lfjax in float32, as the JAX world's reset computes them)."""
    p = as_arrays(params)
    leader = jnp.stack([p.start_x, p.start_y, wrap_angle(p.start_theta)])  # [3]
    cfg = dataclasses.replace(EnvConfig(), num_followers=num_followers)
    chain = start_chain(cfg, leader)  # [N, 3]
    return np.concatenate([np.asarray(leader, np.float64)[None], np.asarray(chain, np.float64)])
