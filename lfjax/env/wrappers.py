"""Small composable wrappers over the functional env (brax `envs/wrappers` in spirit).

- `AutoReset`: on termination or truncation, draws a new geometry from a `GeometryDistribution` and resets
  in the same step; the finished episode's last observation is kept in `info["final_obs"]` so learners can
  bootstrap time-outs correctly, and `info["outcome"]` keeps its outcome label.
- `FrameStack`: the N most recent frames, newest first, flattened → [N · obs_dim]; at reset every slot holds
  the first frame. N = 1 is allowed. Over `AutoReset` it restacks at episode boundaries and stacks
  `final_obs` too.
- `VmapEnv`: a batch of B independent envs, one key each.
- `EpisodeStats`: over a batch (PureJaxRL's `LogWrapper`, brax's `EpisodeWrapper` in spirit): each env's
  running return and length, the global count of finished episodes (which drives the curriculum), a ring of
  the last W outcomes and returns, and per step the sums every learner logs (`EPISODE_METRICS`, and
  `spacing_sq`: Σ over envs of each follower's squared spacing error, which `formation_log` turns into a
  chunk's formation metrics).

Every wrapper exposes `reset(key, params)` / `step(key, state, action, params)`; `params` is passed through
to the wrapped env (an `EnvParams` for the bare env, a `GeometryDistribution` for `AutoReset`).
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
from flax import struct

from lfjax.env.env import EnvState, LeaderFollowerEnv
from lfjax.env.geometry import EnvParams, GeometryDistribution
from lfjax.env.outcome import COLLISION_FOLLOWER, COLLISION_LEADER, COLLISION_ROBOTS, SUCCESS, TIMEOUT


class Wrapper:
    """Forwards everything it does not override to the wrapped env."""

    def __init__(self, env: Any):
        self.env = env

    def __getattr__(self, name: str) -> Any:
        return getattr(self.env, name)


@struct.dataclass
class AutoResetState:
    env_state: EnvState
    params: EnvParams  # this episode's geometry
    obs: jax.Array
    reward: jax.Array
    terminated: jax.Array
    truncated: jax.Array
    info: dict  # the env's info + "final_obs" [obs_dim]


class AutoReset(Wrapper):
    """Auto-reset with a new geometry drawn from the `GeometryDistribution` passed to reset/step."""

    def reset(self, key: jax.Array, dist: GeometryDistribution) -> AutoResetState:
        params = dist.sample(key)
        s = self.env.reset(key, params)
        return AutoResetState(s, params, s.obs, s.reward, s.terminated, s.truncated, {**s.info, "final_obs": s.obs})

    def step(self, key: jax.Array, state: AutoResetState, action: jax.Array, dist: GeometryDistribution) -> AutoResetState:
        stepped = self.env.step(key, state.env_state, action, state.params)
        done = stepped.terminated | stepped.truncated
        new_params = dist.sample(key)
        fresh = self.env.reset(key, new_params)
        pick = lambda a, b: jax.tree_util.tree_map(lambda x, y: jnp.where(done, x, y), a, b)  # noqa: E731
        env_state = pick(fresh, stepped)
        params = pick(new_params, state.params)
        info = {**stepped.info, "final_obs": stepped.obs}
        return AutoResetState(env_state, params, env_state.obs, stepped.reward, stepped.terminated,
                              stepped.truncated, info)


@struct.dataclass
class FrameStackState:
    inner: Any
    frames: jax.Array  # [N, obs_dim], newest first
    obs: jax.Array  # [N · obs_dim]
    reward: jax.Array
    terminated: jax.Array
    truncated: jax.Array
    info: dict


class FrameStack(Wrapper):
    """Stack the `num_frames` most recent frames, newest first."""

    def __init__(self, env: Any, num_frames: int):
        if not (isinstance(num_frames, int) and num_frames >= 1):
            raise ValueError(f"frame_stack must be an int in [1, inf), got {num_frames!r}")
        super().__init__(env)
        self.num_frames = num_frames

    @property
    def obs_dim(self) -> int:
        return self.env.obs_dim * self.num_frames

    def reset(self, key: jax.Array, params: Any) -> FrameStackState:
        s = self.env.reset(key, params)
        frames = jnp.tile(s.obs[None], (self.num_frames, 1))
        info = dict(s.info)
        if "final_obs" in info:
            info["final_obs"] = frames.reshape(-1)
        return FrameStackState(s, frames, frames.reshape(-1), s.reward, s.terminated, s.truncated, info)

    def step(self, key: jax.Array, state: FrameStackState, action: jax.Array, params: Any) -> FrameStackState:
        s = self.env.step(key, state.inner, action, params)
        older = state.frames[:-1]  # [N-1, obs_dim]
        shifted = jnp.concatenate([s.obs[None], older], 0)
        info = dict(s.info)
        if "final_obs" in info:  # over AutoReset: s.obs already belongs to the next episode when done
            done = s.terminated | s.truncated
            info["final_obs"] = jnp.concatenate([info["final_obs"][None], older], 0).reshape(-1)
            frames = jnp.where(done, jnp.tile(s.obs[None], (self.num_frames, 1)), shifted)
        else:
            frames = shifted
        return FrameStackState(s, frames, frames.reshape(-1), s.reward, s.terminated, s.truncated, info)


class VmapEnv(Wrapper):
    """B independent copies; `params` is shared by all (`batched_params=False`) or given per env."""

    def __init__(self, env: Any, batch_size: int, batched_params: bool = False):
        if not (isinstance(batch_size, int) and batch_size >= 1):
            raise ValueError(f"num_envs must be an int in [1, inf), got {batch_size!r}")
        super().__init__(env)
        self.batch_size = batch_size
        self._p_axis = 0 if batched_params else None

    def reset(self, key: jax.Array, params: Any) -> Any:
        keys = jax.random.split(key, self.batch_size)
        return jax.vmap(self.env.reset, in_axes=(0, self._p_axis))(keys, params)

    def step(self, key: jax.Array, state: Any, action: jax.Array, params: Any) -> Any:
        keys = jax.random.split(key, self.batch_size)
        return jax.vmap(self.env.step, in_axes=(0, 0, 0, self._p_axis))(keys, state, action, params)


# The per-step episode sums `EpisodeStats` reports in info["episode"] (declared once; every learner logs them
# summed over a chunk).
EPISODE_METRICS = ("episodes_done", "successes", "collision_leader", "collision_follower", "collision_robots",
                   "timeouts", "return_sum", "length_sum")


@struct.dataclass
class EpisodeStatsState:
    inner: Any  # the wrapped batch's state
    episodes: jax.Array  # [] int32 episodes finished over all envs (drives the curriculum)
    ep_return: jax.Array  # [E] running return of each env's current episode
    ep_length: jax.Array  # [E] int32
    recent_success: jax.Array  # [W] last W episode outcomes (1 = success), a ring
    recent_return: jax.Array  # [W]
    step_sums: dict  # {EPISODE_METRICS name: []} and spacing_sq [N] of the last step

    obs = property(lambda self: self.inner.obs)
    reward = property(lambda self: self.inner.reward)
    terminated = property(lambda self: self.inner.terminated)
    truncated = property(lambda self: self.inner.truncated)
    info = property(lambda self: self.inner.info)


class EpisodeStats(Wrapper):
    """Episode bookkeeping over a batch of `num_envs` auto-resetting envs; the state's `step_sums` holds the
    last step's `EPISODE_METRICS` sums."""

    def __init__(self, env: Any, num_envs: int, window: int):
        super().__init__(env)
        self.num_envs, self.window = num_envs, window

    def reset(self, key: jax.Array, params: Any) -> EpisodeStatsState:
        e, w = self.num_envs, self.window
        sums = {k: jnp.zeros((), jnp.float32 if k == "return_sum" else jnp.int32) for k in EPISODE_METRICS}
        sums["spacing_sq"] = jnp.zeros((self.env.config.num_followers,), jnp.float32)
        return EpisodeStatsState(self.env.reset(key, params), jnp.zeros((), jnp.int32),
                                 jnp.zeros((e,), jnp.float32), jnp.zeros((e,), jnp.int32),
                                 jnp.zeros((w,), jnp.float32), jnp.zeros((w,), jnp.float32), sums)

    def step(self, key: jax.Array, state: EpisodeStatsState, action: jax.Array, params: Any) -> EpisodeStatsState:
        inner = self.env.step(key, state.inner, action, params)
        done = inner.terminated | inner.truncated  # [E]
        ep_return = state.ep_return + inner.reward
        ep_length = state.ep_length + 1
        outcome = inner.info["outcome"]
        w = self.window
        slot = jnp.where(done, (state.episodes + jnp.cumsum(done) - 1) % w, w)  # w = dropped
        n_done = jnp.sum(done).astype(jnp.int32)
        fin = lambda x: jnp.sum(jnp.where(done, x, 0))  # noqa: E731
        sums = {"episodes_done": n_done, "successes": fin(outcome == SUCCESS),
                "collision_leader": fin(outcome == COLLISION_LEADER),
                "collision_follower": fin(outcome == COLLISION_FOLLOWER),
                "collision_robots": fin(outcome == COLLISION_ROBOTS), "timeouts": fin(outcome == TIMEOUT),
                "return_sum": fin(ep_return), "length_sum": fin(ep_length),
                "spacing_sq": jnp.sum(jnp.square(inner.info["spacing_error"]), 0)}  # [N]
        return EpisodeStatsState(
            inner, state.episodes + n_done,
            jnp.where(done, 0.0, ep_return), jnp.where(done, 0, ep_length),
            state.recent_success.at[slot].set((outcome == SUCCESS).astype(jnp.float32), mode="drop"),
            state.recent_return.at[slot].set(ep_return, mode="drop"), sums,
        )

    def window_metrics(self, state: EpisodeStatsState) -> dict:
        """Mean success and return over the last min(W, episodes) episodes → {success_window, return_window}."""
        seen = jnp.maximum(jnp.minimum(state.episodes, self.window), 1)
        return {"success_window": jnp.sum(state.recent_success) / seen,
                "return_window": jnp.sum(state.recent_return) / seen}


def formation_log(spacing_sq: jax.Array, env_steps: jax.Array) -> dict:
    """A chunk's formation metrics from its per-step `spacing_sq` sums [T, N] and its env steps (all envs):
    `spacing_rmse` [N] (follower i's RMS distance to its target over every env step of the chunk) and, with
    N > 1, `string_gain_max` [] = max_i rmse_i / rmse_{i−1} (the evaluator's string gain, over a chunk's steps
    instead of an evaluation's; > 1 ⇒ errors grow down the chain)."""
    rmse = jnp.sqrt(jnp.sum(spacing_sq, 0) / jnp.maximum(env_steps, 1))  # [N]
    out = {"spacing_rmse": rmse}
    if rmse.shape[0] > 1:
        out["string_gain_max"] = jnp.max(rmse[1:] / jnp.maximum(rmse[:-1], 1e-9))
    return out


def make_training_env(config: Any, frame_stack: int, num_envs: int, window: int = 100) -> EpisodeStats:
    """The env stack a learner scans over: EpisodeStats(VmapEnv(FrameStack(AutoReset(LeaderFollowerEnv))))."""
    return EpisodeStats(VmapEnv(FrameStack(AutoReset(LeaderFollowerEnv(config)), frame_stack), num_envs),
                        num_envs, window)
