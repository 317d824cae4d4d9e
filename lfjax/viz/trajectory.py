"""One episode of a policy recorded state by state → a numpy `Trajectory`, on the evaluator's rollout
(`lfjax.evaluation.record_episode`): the same engine that scores policies draws them."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from lfjax.env.env import EnvState, LeaderFollowerEnv
from lfjax.env.outcome import OUTCOMES
from lfjax.env.params import EnvParams
from lfjax.evaluation.evaluator import record_episode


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


def action_sequence_policy(actions: Any) -> Callable[[EnvState, EnvParams, jax.Array, jax.Array], jax.Array]:
    """A policy that plays a fixed sequence of action indices (the last one repeats after the end)."""
    seq = jnp.asarray(actions, jnp.int32)
    return lambda s, p, t, k: seq[jnp.minimum(t, seq.shape[0] - 1)]


@dataclasses.dataclass(frozen=True, eq=False)
class StepPolicy:
    """A one-env policy function `(state, params, t, key) -> action` as the evaluator's privileged-policy
    interface (`act_with_state(obs, env_state, params, key) -> [B]`); t is the state's step count."""

    fn: Callable
    privileged = True
    frame_stack = 1

    def act_with_state(self, obs: jax.Array, state: Any, params: Any, key: jax.Array) -> jax.Array:
        keys = jax.random.split(key, obs.shape[0])
        return jax.vmap(lambda s, p, k: self.fn(s, p, s.step_count, k))(state, params, keys)


def make_rollout(env: LeaderFollowerEnv, policy: Any, num_steps: int | None = None) -> Callable[..., Trajectory]:
    """A single-episode rollout `fn(params, key=None) -> Trajectory` on the evaluator's recording rollout."""
    cfg = env.config
    n = cfg.max_steps if num_steps is None else int(num_steps)
    if not (hasattr(policy, "act_with_state") or hasattr(policy, "act")):
        policy = StepPolicy(policy)
    # What a Trajectory holds beyond the state's own leaves, computed over all steps in one jitted call.
    derived = jax.jit(lambda s: (jax.vmap(env.follower_targets)(s), s.obs[:, cfg.obs_layout.lidar] * cfg.max_range))

    def fn(params: Any, key: jax.Array | None = None) -> Trajectory:
        rec = record_episode(policy, params, key, env_config=cfg, num_steps=n)
        s, steps = rec["states"], int(rec["steps"])
        targets, ranges = derived(s)
        cut = lambda x: np.asarray(x)[: steps + 1]  # noqa: E731
        return Trajectory(
            leader=cut(s.leader), followers=cut(s.follower), targets=cut(targets),
            ranges=cut(ranges), lidar_min=cut(s.info["lidar_min"]),
            follower_clearance=cut(s.info["follower_clearance"]), actions=np.asarray(rec["actions"])[:steps],
            outcome=OUTCOMES[int(rec["outcome"])], steps=steps, dt=cfg.dt,
            final_goal_distance=float(rec["final_distance"]),
        )

    return fn


def rollout(env: LeaderFollowerEnv, policy: Any, params: EnvParams, key: jax.Array | None = None,
            num_steps: int | None = None) -> Trajectory:
    """One episode of `policy` on `params` (compiles each call; keep `make_rollout`'s function to reuse it)."""
    return make_rollout(env, policy, num_steps)(params, key)
