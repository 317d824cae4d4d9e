"""Uniformly random actions: the floor every learner must beat."""

from __future__ import annotations

import jax
import jax.numpy as jnp


class RandomPolicy:
    """`act_with_state(obs, env_state, params, key) -> [B]` uniform action indices."""

    privileged = True  # it needs the key the evaluator hands to privileged controllers

    def __init__(self, num_actions: int = 40, frame_stack: int = 1):
        self.num_actions = num_actions
        self.frame_stack = frame_stack
        self.actions = None

    def act_with_state(self, obs: jax.Array, env_state, params, key: jax.Array) -> jax.Array:
        del env_state, params
        return jax.random.randint(key, obs.shape[:1], 0, self.num_actions, jnp.int32)
