"""The observation: one table of the frame layout (`ObsLayout`), and `observe`, which fills a frame.

Every reader of a frame reads this table: the env, the wrappers (`FrameStack` stacks `ObsLayout.dim`
entries), the Gymnasium adapter (`bounds`), the baselines (named slices), viz (`lidar`), and the exported
`policy.json` (`frame_names`). The numpy-only runtime keeps its own copy (it must not import lfjax); a test
holds the two equal.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import jax
import jax.numpy as jnp
import numpy as np

from lfjax.env import geometry as geo
from lfjax.env.actions import OMEGA_MAX, V_MAX
from lfjax.env.reductions import length

if TYPE_CHECKING:
    from lfjax.env.config import EnvConfig

OBS_DIM = 15  # head entries of the default layout; + num_beams LiDAR readings = 36 with the default 21 beams
# One frame's head (world.md §7): entry names in order, the default 15; "first_and_last" appends 4.
HEAD_NAMES = ("e_x", "e_y", "d_target", "d_lf", "sin_theta", "cos_theta", "sin_psi", "cos_psi", "gap_passed",
              "door_passed", "v_prev", "omega_prev", "sin_beta", "cos_beta", "follower_clearance")
LAST_FOLLOWER_NAMES = ("d_last", "sin_beta_last", "cos_beta_last", "last_follower_clearance")
VELOCITY_NAMES = ("v_meas", "omega_meas")  # velocity_obs: the leader's executed (v, ω) over the last step
V_SCALE, OMEGA_SCALE = V_MAX, OMEGA_MAX  # the previous and the measured (v, ω) are divided by these


@dataclasses.dataclass(frozen=True)
class ObsLayout:
    """Where everything sits in one observation frame (gymnax's get_obs / observation_space in one place).

    Named slices into a frame: `target_error` (e_x, e_y), `target_distance`, `follower_distance`,
    `heading` (sin, cos θ_L), `target_bearing` (sin, cos ψ), `milestones` (gap_passed, door_passed),
    `prev_action` (v, ω), `follower_bearing` (sin, cos β), `follower_clearance`, `last_follower` (empty
    unless follower_obs = "first_and_last": d_last, sin, cos β_last, clearance), `velocity` (empty unless
    velocity: v_meas, ω_meas), `lidar`."""

    num_beams: int = 21
    follower_obs: str = "first"
    velocity: bool = False

    @property
    def head_names(self) -> tuple[str, ...]:
        last = LAST_FOLLOWER_NAMES if self.follower_obs == "first_and_last" else ()
        return HEAD_NAMES + last + (VELOCITY_NAMES if self.velocity else ())

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Every entry of a frame by name: the head, then `lidar_0` … `lidar_{num_beams − 1}`."""
        return self.head_names + tuple(f"lidar_{k}" for k in range(self.num_beams))

    @property
    def head_dim(self) -> int:
        return len(self.head_names)

    @property
    def dim(self) -> int:
        return self.head_dim + self.num_beams

    def stacked_dim(self, frame_stack: int) -> int:
        """Entries of the policy's input, `frame_stack` frames newest first → [frame_stack · dim]."""
        return self.dim * frame_stack

    def index(self, name: str) -> int:
        """Position of a head entry by its name (`HEAD_NAMES`, `LAST_FOLLOWER_NAMES`)."""
        return self.head_names.index(name)

    target_error = property(lambda self: slice(0, 2))
    target_distance = property(lambda self: slice(2, 3))
    follower_distance = property(lambda self: slice(3, 4))
    heading = property(lambda self: slice(4, 6))
    target_bearing = property(lambda self: slice(6, 8))
    milestones = property(lambda self: slice(8, 10))
    prev_action = property(lambda self: slice(10, 12))
    follower_bearing = property(lambda self: slice(12, 14))
    follower_clearance = property(lambda self: slice(14, 15))
    last_follower = property(lambda self: slice(OBS_DIM, self.head_dim - 2 * self.velocity))
    measured_velocity = property(lambda self: slice(self.head_dim - 2 * self.velocity, self.head_dim))
    lidar = property(lambda self: slice(self.head_dim, self.dim))

    def bounds(self, cfg: EnvConfig) -> tuple[np.ndarray, np.ndarray]:
        """Finite per-entry (low, high) of one frame → two float32 [dim] arrays: LiDAR, flags, sin/cos and the
        previous command in their natural ranges, distances within what max_steps of travel can reach."""
        travel = (V_MAX + cfg.follower_v_max) * cfg.dt * cfg.max_steps
        reach = geo.WORLD_SIZE * math.sqrt(2.0) + geo.GOAL_OFFSET + cfg.num_followers * cfg.d_des + travel
        pos, dlf = reach / cfg.obs_pos_scale, reach / cfg.obs_dlf_scale
        lo = [-pos, -pos, 0.0, 0.0, -1, -1, -1, -1, 0, 0, 0, -1, -1, -1, 0]
        hi = [pos, pos, pos, dlf, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1]
        if self.follower_obs == "first_and_last":
            lo, hi = lo + [0.0, -1, -1, 0], hi + [dlf, 1, 1, 1]
        if self.velocity:  # fault noise may push the executed (v, ω) past the commanded range
            lo, hi = lo + [-2.0, -3.0], hi + [2.0, 3.0]
        return (np.array(lo + [0.0] * self.num_beams, np.float32), np.array(hi + [1.0] * self.num_beams, np.float32))


def in_leader_frame(c: jax.Array, s: jax.Array, rel: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """A world-frame offset rel [2] in the leader's frame (heading cos c, sin s) → (x ahead, y left, |rel|)."""
    return c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1], length(rel)


def ratio(a: jax.Array, d: jax.Array, at_zero: jax.Array | float) -> jax.Array:
    """a / d clipped to [−1, 1] for a component a of a vector of length d; `at_zero` where d = 0."""
    return jnp.where(d > 0, jnp.clip(a / jnp.where(d > 0, d, 1.0), -1.0, 1.0), at_zero)


def _sin_cos(y: jax.Array, x: jax.Array, d: jax.Array) -> tuple[jax.Array, jax.Array]:
    # sin/cos of a bearing straight from its frame coordinates: the same numbers as sin(atan2(y, x)) and
    # cos(atan2(y, x)) without three transcendentals per bearing (atan2(0, 0) = 0 → (0, 1) at distance 0);
    # clipped because the rounded ratio can exceed 1 by an ulp.
    return ratio(y, d, 0.0), ratio(x, d, 1.0)


def observe(
    cfg: EnvConfig,
    leader: jax.Array,
    followers: jax.Array,
    target: jax.Array,
    ranges: jax.Array,
    prev_action: jax.Array,
    gap_passed: jax.Array,
    door_passed: jax.Array,
    follower_clear: jax.Array,
    velocity: jax.Array | None = None,
) -> jax.Array:
    """The single-frame observation → [obs_layout.dim] (world.md §7, §17; every distance over a fixed
    scale). followers [N, 3], follower_clear [N]: follower 1 always, follower N with "first_and_last";
    velocity [2] the leader's executed (v, ω), read with velocity_obs."""
    c, s = jnp.cos(leader[2]), jnp.sin(leader[2])
    e_x, e_y, dist = in_leader_frame(c, s, target - leader[:2])  # target bearing ψ = atan2(e_y, e_x)
    f_x, f_y, dist_f = in_leader_frame(c, s, followers[0, :2] - leader[:2])  # follower bearing β
    sin_psi, cos_psi = _sin_cos(e_y, e_x, dist)
    sin_beta, cos_beta = _sin_cos(f_y, f_x, dist_f)
    head = [
        e_x / cfg.obs_pos_scale,
        e_y / cfg.obs_pos_scale,
        dist / cfg.obs_pos_scale,
        dist_f / cfg.obs_dlf_scale,
        s, c,
        sin_psi, cos_psi,
        gap_passed.astype(jnp.float32), door_passed.astype(jnp.float32),
        prev_action[0] / V_SCALE, prev_action[1] / OMEGA_SCALE,
        sin_beta, cos_beta,
        jnp.minimum(follower_clear[0] / cfg.max_range, 1.0),
    ]
    if cfg.follower_obs == "first_and_last":
        l_x, l_y, dist_l = in_leader_frame(c, s, followers[-1, :2] - leader[:2])
        head += [dist_l / cfg.obs_dlf_scale, *_sin_cos(l_y, l_x, dist_l),
                 jnp.minimum(follower_clear[-1] / cfg.max_range, 1.0)]
    if cfg.velocity_obs:
        head += [velocity[0] / V_SCALE, velocity[1] / OMEGA_SCALE]
    return jnp.concatenate([jnp.stack(head), ranges / cfg.max_range]).astype(jnp.float32)
