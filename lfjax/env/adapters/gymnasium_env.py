"""One leader–follower env behind the Gymnasium API (numpy in, numpy out; jit-compiled reset and step).

    env = LeaderFollowerGymEnv(geometry="hard", frame_stack=3)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

or, through the registry (importing this module registers the id):

    gymnasium.make("lfjax.env.adapters.gymnasium_env:lfjax/LeaderFollower-v0", geometry="generalization")

- extra keyword arguments override `EnvConfig` fields (`num_followers`, `follower_topology`, `success_mode`,
  `follower_obs`, …; world.md §17); the channel's randomness comes from a key stream seeded at reset.
- action space `Discrete(40)` (indices into the action table); observation space a float32 `Box` of
    obs_dim (36 by default; 40 with follower_obs="first_and_last") · frame_stack (newest frame first, world.md
  §7) with finite bounds: LiDAR, flags, sin/cos and the previous
  command in their natural ranges, distances within what max_steps of travel can reach.
- `reset(seed=...)` is deterministic: after `super().reset(seed=seed)` the JAX key is drawn from
  `self.np_random`, and the episode's geometry is sampled from the `GeometryDistribution` with it (default:
  Hard + the world.md §12 start jitter; `"easy"|"medium"|"hard"|"generalization"`, an `EnvParams` or a
  `GeometryDistribution`). `options={"params": EnvParams}` plays exactly that geometry and start pose.
- `terminated` = success or collision, `truncated` = the env's time-out (500 steps by default); `info` holds
  python scalars: the reward terms `r_prog … r_terminal`, `outcome` (int), `outcome_name` (str),
  `lidar_min`, `follower_clearance`, `goal_distance`, `step`.
- `render_mode="rgb_array"` draws a small top-down image (numpy only).
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import gymnasium as gym
import jax
import numpy as np
from gymnasium import spaces

from lfjax.env import geometry as geo
from lfjax.env.config import EnvConfig
from lfjax.env.env import LeaderFollowerEnv
from lfjax.env.geometry import GeometrySpec, as_distribution
from lfjax.env.outcome import OUTCOMES
from lfjax.env.params import EnvParams, as_arrays
from lfjax.env.reward import REWARD_TERMS
from lfjax.env.wrappers import FrameStack

ENV_ID = "lfjax/LeaderFollower-v0"


@functools.lru_cache(maxsize=16)
def _compiled(config: EnvConfig, frame_stack: int):
    """Jitted (sample, reset, step) for one (config, frame_stack), shared by every instance."""
    env = FrameStack(LeaderFollowerEnv(config), frame_stack)

    def outputs(s):
        info = {k: s.info[k] for k in (*REWARD_TERMS, "outcome", "lidar_min", "follower_clearance", "goal_distance")}
        info["step"] = s.inner.step_count
        return {"obs": s.obs, "reward": s.reward, "terminated": s.terminated, "truncated": s.truncated, "info": info}

    @jax.jit
    def sample(key, dist):
        return as_arrays(dist.sample(key))

    @jax.jit
    def reset(key, params):
        s = env.reset(key, params)
        return s, outputs(s)

    @jax.jit
    def step(key, state, action, params):
        s = env.step(key, state, action, params)  # the key draws the channel's delays and losses
        return s, outputs(s)

    return env, sample, reset, step


def observation_bounds(config: EnvConfig, frame_stack: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-component (low, high) of the stacked observation → two float32 [obs_dim · frame_stack] arrays
    (one frame's bounds from `EnvConfig.obs_layout`)."""
    lo, hi = config.obs_layout.bounds(config)
    return np.tile(lo, frame_stack), np.tile(hi, frame_stack)


class LeaderFollowerGymEnv(gym.Env):
    """`FrameStack(LeaderFollowerEnv)` as a single Gymnasium env."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        config: EnvConfig | None = None,
        frame_stack: int = 3,
        geometry: GeometrySpec = None,
        render_mode: str | None = None,
        **env_fields: Any,
    ):
        """`env_fields` override `EnvConfig` fields (e.g. num_followers=3, follower_topology="leader",
        success_mode="platoon", follower_obs="first_and_last"), so `gymnasium.make(..., num_followers=3)` works."""
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.config = dataclasses.replace(config if config is not None else EnvConfig(), **env_fields)
        if not (isinstance(frame_stack, int) and frame_stack >= 1):
            raise ValueError(f"frame_stack must be an int in [1, inf), got {frame_stack!r}")
        self.frame_stack = frame_stack
        self.render_mode = render_mode
        self.distribution = as_distribution(geometry)
        self._env, self._sample, self._reset, self._step = _compiled(self.config, frame_stack)
        self.action_space = spaces.Discrete(self._env.num_actions)
        low, high = observation_bounds(self.config, frame_stack)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self._state = None
        self._params = None
        self._key = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        key = jax.random.PRNGKey(int(self.np_random.integers(0, 2**31 - 1)))
        self._key = jax.random.fold_in(key, 1)  # the channel's key stream for this episode
        params = (options or {}).get("params")
        if params is None:
            params = self._sample(key, self.distribution)
        else:
            params = as_arrays(geo.validate_params(params))
        self._params = params
        self._state, out = self._reset(key, params)
        obs, _, _, _, info = self._to_numpy(out)
        return obs, info

    def step(self, action: Any):
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        self._key, k = jax.random.split(self._key)
        self._state, out = self._step(k, self._state, np.asarray(action, np.int32), self._params)
        return self._to_numpy(out)

    @staticmethod
    def _to_numpy(out: dict) -> tuple[np.ndarray, float, bool, bool, dict]:
        out = jax.device_get(out)
        info = {k: (int(v) if k in ("outcome", "step") else float(v)) for k, v in out["info"].items()}
        info["outcome_name"] = OUTCOMES[info["outcome"]]
        obs = np.array(out["obs"], dtype=np.float32)  # a fresh, writable copy
        return obs, float(out["reward"]), bool(out["terminated"]), bool(out["truncated"]), info

    @property
    def params(self) -> EnvParams | None:
        """This episode's geometry (None before the first reset)."""
        return self._params

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        return render_rgb(self._state, self._params, self.config)


def render_rgb(state, params: EnvParams | None, config: EnvConfig, size: int = 160) -> np.ndarray:
    """Top-down view → uint8 [size, size, 3]: walls black, goal green, leader red, followers blue."""
    img = np.full((size, size, 3), 255, np.uint8)
    if state is None or params is None:
        return img
    lo, hi = -0.3, geo.WORLD_SIZE + geo.GOAL_OFFSET + 0.4
    scale = (size - 1) / (hi - lo)

    def to_px(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        col = np.clip(np.round((x - lo) * scale).astype(int), 0, size - 1)
        row = np.clip(np.round((hi - y) * scale).astype(int), 0, size - 1)
        return row, col

    yy, xx = np.mgrid[0:size, 0:size]
    wx, wy = lo + xx / scale, hi - yy / scale

    def disc(centre: np.ndarray, radius: float, colour: tuple[int, int, int]) -> None:
        img[(wx - centre[0]) ** 2 + (wy - centre[1]) ** 2 <= radius**2] = colour

    segments = np.asarray(geo.wall_segments(params))
    t = np.linspace(0.0, 1.0, 4 * size)
    for x0, y0, x1, y1 in segments:
        r, c = to_px(x0 + t * (x1 - x0), y0 + t * (y1 - y0))
        img[r, c] = 0
    inner = state.inner if hasattr(state, "inner") else state
    disc(np.asarray(geo.goal_position(params)), config.goal_radius, (0, 170, 0))
    for pose in np.asarray(inner.follower).reshape(-1, 3):
        disc(pose, config.body_radius, (40, 80, 220))
    disc(np.asarray(inner.leader), config.body_radius, (220, 40, 40))
    return img


def register() -> None:
    """Register `ENV_ID` with Gymnasium (done on import; a no-op when already registered)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point=f"{__name__}:LeaderFollowerGymEnv", nondeterministic=False)


register()
