"""The DQN update: (Double-)Q targets, Huber loss weighted by importance weights, Adam with global-norm
clipping, soft (Polyak) or hard target updates, and the ε / β schedules."""

from __future__ import annotations

from collections.abc import Callable

import jax
import jax.numpy as jnp
import optax
from flax import struct

from lfjax.agent.replay import Batch


@struct.dataclass
class TrainState:
    params: dict
    target_params: dict
    opt_state: optax.OptState
    updates: jax.Array  # [] int32, gradient updates so far


def make_optimizer(lr: float, max_grad_norm: float) -> optax.GradientTransformation:
    return optax.chain(optax.clip_by_global_norm(max_grad_norm), optax.adam(lr))


def td_targets(q_next_online: jax.Array, q_next_target: jax.Array, reward: jax.Array, discount: jax.Array,
               gamma: float, double_q: bool) -> jax.Array:
    """y = r + γ·d·Q_target(s', a*) with a* = argmax Q_online(s') (Double-Q) or argmax Q_target(s') → [B]."""
    a_star = jnp.argmax(q_next_online if double_q else q_next_target, axis=-1)  # [B]
    q_star = jnp.take_along_axis(q_next_target, a_star[:, None], axis=-1)[:, 0]
    return reward + gamma * discount * q_star


def dqn_loss(params: dict, target_params: dict, batch: Batch, weights: jax.Array, apply_fn: Callable,
             gamma: float, double_q: bool, huber_delta: float, one_online_pass: bool = False) -> tuple[jax.Array, dict]:
    """Importance-weighted Huber loss on the TD error → (loss, aux with td [B] and Q statistics).

    `one_online_pass` runs the online network once over [s; s′] (2B rows) instead of twice over B
    (Double-Q only): the same values up to float summation order, measured in `scripts/bench_train.py`."""
    if double_q and one_online_pass:
        b = batch.obs.shape[0]
        both = apply_fn(params, jnp.concatenate([batch.obs, batch.next_obs], 0))  # [2B, A]
        q, q_next_online = both[:b], both[b:]
        q_next_target = apply_fn(target_params, batch.next_obs)  # [B, A]
    else:
        q = apply_fn(params, batch.obs)  # [B, A]
        q_next_target = apply_fn(target_params, batch.next_obs)  # [B, A]
        q_next_online = apply_fn(params, batch.next_obs) if double_q else q_next_target
    y = jax.lax.stop_gradient(td_targets(q_next_online, q_next_target, batch.reward, batch.discount, gamma, double_q))
    q_taken = jnp.take_along_axis(q, batch.action[:, None], axis=-1)[:, 0]  # [B]
    td = y - q_taken
    loss = jnp.mean(weights * optax.huber_loss(td, delta=huber_delta))
    return loss, {"td": td, "q_mean": jnp.mean(q_taken), "q_abs_max": jnp.max(jnp.abs(q))}


def update_target(ts: TrainState, mode: str, tau: float, hard_every: int) -> TrainState:
    """Soft: θ' ← τθ + (1−τ)θ' every update. Hard: θ' ← θ every `hard_every` updates."""
    if mode == "soft":
        target = optax.incremental_update(ts.params, ts.target_params, tau)
    else:
        copy = (ts.updates % hard_every) == 0
        target = jax.tree_util.tree_map(lambda p, t: jnp.where(copy, p, t), ts.params, ts.target_params)
    return ts.replace(target_params=target)


def linear_schedule(start: float, end: float, duration: float, t: jax.Array) -> jax.Array:
    """start → end linearly over `duration` (counted in whatever t counts), then end."""
    frac = jnp.clip(jnp.asarray(t, jnp.float32) / max(duration, 1e-9), 0.0, 1.0)
    return start + (end - start) * frac


def epsilon_greedy(key: jax.Array, q: jax.Array, epsilon: jax.Array) -> jax.Array:
    """Greedy on q [B, A] with probability 1 − ε, uniform otherwise → [B] int32."""
    k_explore, k_action = jax.random.split(key)
    greedy = jnp.argmax(q, axis=-1).astype(jnp.int32)
    random = jax.random.randint(k_action, greedy.shape, 0, q.shape[-1], jnp.int32)
    return jnp.where(jax.random.uniform(k_explore, greedy.shape) < epsilon, random, greedy)
