"""Collisions (world.md §9, §17): a robot against a wall (body overlap or a swept crossing over the step),
the leader's LiDAR inside d_coll, and every pair of robots touching."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from lfjax.env.config import EnvConfig
from lfjax.env.lidar import clearance, crosses_any
from lfjax.env.reductions import any_of, length, smallest


class Contacts(NamedTuple):
    """What one step's motion touched."""

    leader_hit: jax.Array  # [] bool: the leader against a wall (or inside d_coll, collision_mode "lidar")
    follower_hit: jax.Array  # [] bool: any follower against a wall
    robots_hit: jax.Array  # [] bool: any two robots touching
    follower_collided: jax.Array  # [N] bool: follower k hit a wall or another robot
    lidar_min: jax.Array  # [] the leader's nearest true range
    follower_clear: jax.Array  # [N] each follower's clearance to the nearest wall


def pairs(num_robots: int) -> list[tuple[int, int]]:
    """Every pair (i, j), i < j, of robot indices (0 = the leader, k = follower k)."""
    return [(i, j) for i in range(num_robots) for j in range(i + 1, num_robots)]


def detect(cfg: EnvConfig, segments: jax.Array, d_coll: jax.Array, ranges: jax.Array,
           leader_before: jax.Array, leader: jax.Array, followers_before: jax.Array, followers: jax.Array,
           present: jax.Array | None = None) -> Contacts:
    """The contacts of a step from poses before → after (leader [3], followers [N, 3]) among the wall
    segments, with the leader's true scan `ranges` [num_beams]; a follower not `present` [N] (a per-episode
    platoon size, world.md §17) touches nothing."""
    n = cfg.num_followers
    lidar_min = smallest(ranges)
    l_clear = clearance(leader[:2], segments)
    f_clear = jax.vmap(clearance, in_axes=(0, None))(followers[:, :2], segments)  # [N]
    leader_hit = (l_clear < cfg.body_radius) | crosses_any(leader_before[:2], leader[:2], segments)
    if cfg.collision_mode == "lidar":
        leader_hit = leader_hit | (lidar_min < d_coll)
    f_cross = jax.vmap(crosses_any, in_axes=(0, 0, None))(followers_before[:, :2], followers[:, :2], segments)
    wall_hit = (f_clear < cfg.body_radius) | f_cross  # [N]
    if present is not None:
        wall_hit = wall_hit & present
    # Every pair of robots (0 = the leader); a follower is "involved" if it hit a wall or another robot.
    robots = jnp.concatenate([leader[None, :2], followers[:, :2]])  # [N + 1, 2]
    involved = [wall_hit[k] for k in range(n)]
    robots_hit = jnp.zeros((), bool)
    for i, j in pairs(n + 1):
        touch = length(robots[i] - robots[j]) < 2 * cfg.body_radius
        if present is not None:  # i < j, so j > 0 is a follower; i may be the leader
            touch = touch & present[j - 1] & (present[i - 1] if i > 0 else True)
        robots_hit = robots_hit | touch
        for r in (i, j):
            if r > 0:
                involved[r - 1] = involved[r - 1] | touch
    return Contacts(leader_hit, any_of(wall_hit), robots_hit, jnp.stack(involved), lidar_min, f_clear)
