"""A privileged waypoint controller: it reads the geometry and the leader pose (gap centre → door centre →
goal) and picks, among the 40 table actions, the one whose 4-step rollout ends nearest a pursuit point on
that path. It exists to prove every evaluation geometry is solvable under our collision rule."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from lfjax.env import geometry as geo
from lfjax.env.actions import golden_ratio_actions
from lfjax.env.env import EnvState
from lfjax.env.kinematics import unicycle_step
from lfjax.env.lidar import lidar_scan
from lfjax.env.params import EnvParams


def pursuit_point(pose: jax.Array, params: EnvParams, gap_passed: jax.Array, door_passed: jax.Array,
                  lookahead: float = 0.6, door_lookahead: float = 0.5) -> jax.Array:
    """The point [2] on the gap → door → goal path that the leader should head for now."""
    x, y = pose[0], pose[1]
    wall_y, gap_x, door_y = params.wall_y, params.gap_x, params.door_y
    # Before the gap: first get under its centre line, then climb straight through it.
    aligned = jnp.abs(x - gap_x) < 0.2
    to_gap = jnp.stack([gap_x, jnp.where(aligned, y + lookahead, jnp.minimum(y + lookahead, wall_y - 1.0))])
    # After the gap: climb clear of the wall, then merge onto the door's centre line y = door_y.
    climbing = y < wall_y + 0.6
    to_door = jnp.where(climbing, jnp.stack([gap_x, wall_y + 1.2]),
                        jnp.stack([jnp.minimum(x + door_lookahead, geo.WORLD_SIZE + geo.GOAL_OFFSET), door_y]))
    to_goal = geo.goal_position(params)
    return jnp.where(door_passed, to_goal, jnp.where(gap_passed, to_door, to_gap))


class WaypointController:
    """`act_with_state(obs, env_state, params, key) -> [B]` action indices (privileged: reads the state)."""

    privileged = True

    def __init__(self, actions: jax.Array | None = None, horizon: int = 4, dt: float = 0.1, frame_stack: int = 1,
                 margin: float = 0.56, robot_gap: float = 0.35):
        self.margin = margin
        self.robot_gap = robot_gap
        self.actions = golden_ratio_actions() if actions is None else actions  # [40, 2]
        self.horizon = horizon
        self.dt = dt
        self.frame_stack = frame_stack

    def _act_one(self, state: EnvState, params: EnvParams) -> jax.Array:
        target = pursuit_point(state.leader, params, state.gap_passed, state.door_passed)

        def rollout(action: jax.Array) -> jax.Array:
            pose = state.leader
            for _ in range(self.horizon):
                pose = unicycle_step(pose, action[0], action[1], self.dt)
            return pose

        ends = jax.vmap(rollout)(self.actions)  # [40, 3]
        cost = jnp.linalg.norm(ends[:, :2] - target[None], axis=-1)
        # Privileged safety: rule out rollouts that end with the LiDAR closer than the margin.
        segments = geo.wall_segments(params)
        lidar_min = jax.vmap(lambda p: jnp.min(lidar_scan(p[:2], p[2], segments)))(ends)  # [40]
        cost = cost + 100.0 * (lidar_min < self.margin)
        # ... and rollouts that end too close to where any follower is now (it is still coming).
        f = state.follower.reshape(-1, 3)  # [N, 3]
        f_ahead = f[:, :2] + 0.45 * self.horizon * self.dt * jnp.stack([jnp.cos(f[:, 2]), jnp.sin(f[:, 2])], -1)
        gaps = jnp.minimum(jnp.linalg.norm(ends[:, None, :2] - f[None, :, :2], axis=-1),
                           jnp.linalg.norm(ends[:, None, :2] - f_ahead[None], axis=-1))  # [40, N]
        too_close = jnp.any(gaps < 2 * self.robot_gap, axis=-1)  # [40]
        cost = cost + 10.0 * too_close
        return jnp.argmin(cost).astype(jnp.int32)

    def act_with_state(self, obs: jax.Array, env_state: EnvState, params: EnvParams, key: jax.Array) -> jax.Array:
        del obs, key
        return jax.vmap(self._act_one)(env_state, params)
