"""The leader–follower world as a `brax.envs.base.Env`, so brax's wrappers and training loops can drive it.

    from brax.envs.wrappers import training
    env = training.wrap(BraxLeaderFollower(time_limit=False), episode_length=500)
    state = jax.jit(env.reset)(jax.random.split(jax.random.PRNGKey(0), 12))   # raw uint32 keys [B, 2]
    state = jax.jit(env.step)(state, actions)                                   # actions [B] int (see below)

- `reset(rng)` draws the episode's geometry from the adapter's `GeometryDistribution` with `rng` (default:
  Hard with the world.md §12 start jitter) and resets `FrameStack(LeaderFollowerEnv)`. Brax passes raw
  `jax.random.PRNGKey` keys (uint32 [2]); `EpisodeWrapper` needs them raw (it reads `rng.shape[:-1]`).
- `step(state, action)`: `action` is an action index (an int, or a float that is rounded to the nearest int;
  shape [] or [1]), or a score vector of shape [40] (e.g. logits or a one-hot from a continuous-action agent),
  of which the argmax is taken. The index is cast to int32 and clipped into [0, 39] by the env.
- `state.pipeline_state` is a `BraxPipelineState`: the wrapped env state (`FrameStackState`) and this
  episode's `EnvParams` and the channel's key stream. `state.obs` is the stacked observation
  [obs_dim · frame_stack], newest frame first.
- `state.done` is 1.0 on termination (success or collision) or on the env's own time-out;
  `state.info["truncation"]` is 1.0 on a time-out (bootstrap there), `state.info["outcome"]` the int32
  outcome code (`lfjax.env.OUTCOMES`). `state.metrics` holds the reward terms and success/collision/timeout
  indicators, all additive, so `EpisodeWrapper` sums them into per-episode totals.
- `time_limit=False` disables the env's own 500-step limit (done = termination only, truncation 0), which is
  what `training.wrap(..., episode_length=...)` wants: its `EpisodeWrapper` owns time limits and overwrites
  `info["truncation"]` with `steps >= episode_length and not done`, so with our own limit left on, a time-out
  at `episode_length == max_steps` would be reported as a terminal (truncation 0).
- Brax's `AutoResetWrapper` restores the *first* state of each env (`info["first_pipeline_state"]`), so under
  it every episode of one env replays the same geometry and start pose — brax's convention. For a fresh
  geometry per episode use lfjax's own `wrappers.AutoReset`, or call `reset` with new keys.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
from brax.envs import base as brax_base
from flax import struct

from lfjax.env.config import EnvConfig
from lfjax.env.env import LeaderFollowerEnv
from lfjax.env.geometry import GeometrySpec, as_distribution
from lfjax.env.outcome import COLLISION_FOLLOWER, COLLISION_LEADER, COLLISION_ROBOTS, SUCCESS, TIMEOUT
from lfjax.env.params import EnvParams, as_arrays
from lfjax.env.reward import REWARD_TERMS
from lfjax.env.wrappers import FrameStack, FrameStackState

BRAX_ENV_NAME = "lfjax_leader_follower"
NO_TIME_LIMIT = 2**30  # steps; "never" for the env's own time-out when time_limit=False


@struct.dataclass
class BraxPipelineState:
    env_state: FrameStackState
    params: EnvParams
    key: jax.Array  # the channel's key stream (split every step)


class BraxLeaderFollower(brax_base.Env):
    """`FrameStack(LeaderFollowerEnv)` behind brax's `Env` interface; geometry from a fixed distribution."""

    def __init__(
        self,
        config: EnvConfig | None = None,
        frame_stack: int = 3,
        geometry: GeometrySpec = None,
        time_limit: bool = True,
        **env_fields,
    ):
        """`env_fields` override `EnvConfig` fields (num_followers, follower_topology, success_mode,
        follower_obs, …; world.md §17), so `brax.envs.get_environment(name, num_followers=3)` works."""
        config = dataclasses.replace(config if config is not None else EnvConfig(), **env_fields)
        if not time_limit:
            config = dataclasses.replace(config, max_steps=NO_TIME_LIMIT)
        self.config = config
        self.frame_stack = frame_stack
        self.time_limit = time_limit
        self.distribution = as_distribution(geometry)
        self._env = FrameStack(LeaderFollowerEnv(config), frame_stack)

    # -- brax Env interface ------------------------------------------------------------------------------
    @property
    def observation_size(self) -> int:
        return self._env.obs_dim

    @property
    def action_size(self) -> int:
        return self._env.num_actions

    @property
    def backend(self) -> str:
        return "jax"

    @property
    def dt(self) -> float:
        return self.config.dt

    def reset(self, rng: jax.Array) -> brax_base.State:
        params = as_arrays(self.distribution.sample(rng))
        s = self._env.reset(rng, params)
        zero = jnp.zeros((), jnp.float32)
        return brax_base.State(
            pipeline_state=BraxPipelineState(s, params, jax.random.fold_in(rng, 1)),
            obs=s.obs,
            reward=zero,
            done=zero,
            metrics=self._metrics(s.info, jnp.zeros((), jnp.int32)),
            info={"truncation": zero, "outcome": jnp.zeros((), jnp.int32)},
        )

    def step(self, state: brax_base.State, action: jax.Array) -> brax_base.State:
        ps: BraxPipelineState = state.pipeline_state
        index = self.action_index(action)
        key, k_env = jax.random.split(ps.key)
        s = self._env.step(k_env, ps.env_state, index, ps.params)  # the key draws the channel's randomness
        truncated = s.truncated & self.time_limit
        done = (s.terminated | truncated).astype(jnp.float32)
        outcome = s.info["outcome"]
        info = {**state.info, "truncation": truncated.astype(jnp.float32), "outcome": outcome}
        return state.replace(
            pipeline_state=BraxPipelineState(s, ps.params, key),
            obs=s.obs,
            reward=s.reward,
            done=done,
            metrics=self._metrics(s.info, outcome),
            info=info,
        )

    # -- helpers -----------------------------------------------------------------------------------------
    def action_index(self, action: jax.Array) -> jax.Array:
        """An action index (int or float, shape [] or [1]) or a score vector [num_actions] → int32 index []."""
        a = jnp.asarray(action)
        if a.ndim == 1 and a.shape[0] == self.action_size and self.action_size > 1:
            return jnp.argmax(a).astype(jnp.int32)
        if a.size != 1:
            raise ValueError(
                f"action must be an index (shape [] or [1]) or scores of shape [{self.action_size}], got {a.shape}"
            )
        a = a.reshape(())
        if jnp.issubdtype(a.dtype, jnp.floating):
            a = jnp.round(a)
        return a.astype(jnp.int32)

    @staticmethod
    def _metrics(info: dict, outcome: jax.Array) -> dict:
        m = {k: info[k].astype(jnp.float32) for k in REWARD_TERMS}
        m["success"] = (outcome == SUCCESS).astype(jnp.float32)
        m["collision"] = jnp.isin(outcome, jnp.array([COLLISION_LEADER, COLLISION_FOLLOWER, COLLISION_ROBOTS])
                                  ).astype(jnp.float32)
        m["timeout"] = (outcome == TIMEOUT).astype(jnp.float32)
        return m


def register() -> None:
    """Register the env with brax under `BRAX_ENV_NAME` (done on import): `brax.envs.get_environment(...)`."""
    from brax import envs

    envs.register_environment(BRAX_ENV_NAME, BraxLeaderFollower)


register()
