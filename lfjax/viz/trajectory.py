"""One episode of a policy in the bare env, recorded state by state (a jitted scan) → a numpy `Trajectory`.

This is a second rollout engine beside `lfjax.evaluate`'s (which keeps per-episode summaries only): it is the
one module to shrink to a call of the evaluator once the evaluator can record per-step states.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from lfjax.env import geometry as geo
from lfjax.env.env import EnvState, LeaderFollowerEnv
from lfjax.env.outcome import OUTCOMES


@dataclasses.dataclass
class Trajectory:
    """One episode as numpy arrays over T + 1 states (the reset state first, the final state last)."""

    leader: np.ndarray  # [T+1, 3] (x, y, θ)
    followers: np.ndarray  # [T+1, N, 3]
    targets: np.ndarray  # [T+1, N, 2] each follower's virtual target on the step into this state (world.md §17)
    ranges: np.ndarray  # [T+1, num_beams] LiDAR ranges in metres
    lidar_min: np.ndarray  # [T+1]
    follower_clearance: np.ndarray  # [T+1] follower centre to the nearest wall
    actions: np.ndarray  # [T] action indices taken
    outcome: str  # one of OUTCOMES ("running" if the step budget ran out before the episode ended)
    steps: int  # T
    dt: float
    final_goal_distance: float

    @property
    def time(self) -> float:
        return self.steps * self.dt

    @property
    def follower(self) -> np.ndarray:
        """Follower 1's poses [T+1, 3]."""
        return self.followers[:, 0]

    @property
    def target(self) -> np.ndarray:
        """Follower 1's virtual target [T+1, 2]."""
        return self.targets[:, 0]


def virtual_target(state: EnvState, d_des: float) -> jax.Array:
    """The point [2] follower 1 chases on its next step under the default fixed channel (delay tau_delay,
    no loss; predecessor topology): `d_des` behind the leader pose of `tau_delay` steps ago (the oldest entry
    of its link's delay ring buffer). For any channel and topology use `LeaderFollowerEnv.follower_targets`."""
    length = state.delay_buffer.shape[-2]
    delayed = state.delay_buffer[0, (state.delay_head + 1) % length]
    return delayed[:2] - d_des * jnp.stack([jnp.cos(delayed[2]), jnp.sin(delayed[2])])


def controller_policy(controller: Any) -> Callable[[EnvState, geo.EnvParams, jax.Array, jax.Array], jax.Array]:
    """Wrap a privileged batch controller (`act_with_state(obs, env_state, params, key) -> [B]`) or a
    single-frame learned policy (`act(obs) -> [B]`) as a one-env policy `(state, params, t, key) -> []`."""
    add = lambda tree: jax.tree_util.tree_map(lambda x: jnp.asarray(x)[None], tree)  # noqa: E731
    if hasattr(controller, "act_with_state"):
        return lambda s, p, t, k: controller.act_with_state(s.obs[None], add(s), add(p), k)[0]
    if int(getattr(controller, "frame_stack", 1)) != 1:
        raise ValueError("viz rollouts feed single frames: use a controller with frame_stack == 1")
    return lambda s, p, t, k: controller.act(s.obs[None])[0]


def action_sequence_policy(actions: Any) -> Callable[[EnvState, geo.EnvParams, jax.Array, jax.Array], jax.Array]:
    """A policy that plays a fixed sequence of action indices (the last one repeats after the end)."""
    seq = jnp.asarray(actions, jnp.int32)
    return lambda s, p, t, k: seq[jnp.minimum(t, seq.shape[0] - 1)]


def make_rollout(env: LeaderFollowerEnv, policy: Any, num_steps: int | None = None) -> Callable[..., Trajectory]:
    """A jitted single-episode rollout `fn(params, key=None) -> Trajectory`. `policy` is a controller (see
    `controller_policy`) or a function `(state, params, t, key) -> action`. The scan runs `num_steps`
    (default: the env's episode limit) steps and freezes the state once the episode has ended; the
    returned arrays are cut at the end of the episode. Compiled once, reused for every geometry."""
    cfg = env.config
    n = cfg.max_steps if num_steps is None else int(num_steps)
    act = policy if not (hasattr(policy, "act_with_state") or hasattr(policy, "act")) else controller_policy(policy)

    def record(s: EnvState) -> dict[str, jax.Array]:
        return {
            "leader": s.leader, "followers": s.follower, "targets": env.follower_targets(s),
            "ranges": s.obs[cfg.obs_layout.lidar] * cfg.max_range, "lidar_min": s.info["lidar_min"],
            "follower_clearance": s.info["follower_clearance"],
            "outcome": s.info["outcome"], "goal_distance": s.info["goal_distance"],
        }

    @jax.jit
    def run(params: geo.EnvParams, key: jax.Array) -> tuple[dict[str, jax.Array], dict[str, jax.Array]]:
        params = geo.as_arrays(params)
        s0 = env.reset(key, params)

        def body(carry, t):
            s, done, k = carry
            k, k_act, k_env = jax.random.split(k, 3)
            a = act(s, params, t, k_act)
            s1 = env.step(k_env, s, a, params)
            s1 = jax.tree_util.tree_map(lambda old, new: jnp.where(done, old, new), s, s1)
            done1 = done | s1.terminated | s1.truncated
            return (s1, done1, k), (record(s1) | {"action": a, "done": done1})

        _, out = jax.lax.scan(body, (s0, jnp.zeros((), bool), key), jnp.arange(n))
        return record(s0), out

    def fn(params: geo.EnvParams, key: jax.Array | None = None) -> Trajectory:
        key = jax.random.PRNGKey(0) if key is None else key
        first, out = jax.device_get(run(params, key))
        done = np.asarray(out["done"])
        steps = int(np.argmax(done)) + 1 if done.any() else n
        cat = lambda name: np.concatenate([np.asarray(first[name])[None], np.asarray(out[name])[:steps]])  # noqa: E731
        outcome = int(out["outcome"][steps - 1])
        return Trajectory(
            leader=cat("leader"), followers=cat("followers"), targets=cat("targets"), ranges=cat("ranges"),
            lidar_min=cat("lidar_min"), follower_clearance=cat("follower_clearance"),
            actions=np.asarray(out["action"][:steps]), outcome=OUTCOMES[outcome],
            steps=steps, dt=cfg.dt, final_goal_distance=float(out["goal_distance"][steps - 1]),
        )

    return fn


def rollout(env: LeaderFollowerEnv, policy: Any, params: geo.EnvParams, key: jax.Array | None = None,
            num_steps: int | None = None) -> Trajectory:
    """One episode of `policy` on `params` (compiles each call; keep `make_rollout`'s function to reuse it)."""
    return make_rollout(env, policy, num_steps)(params, key)
