"""The leader's progress (world.md §4, §8): the milestones gap → door → goal, the current target point, the
goal distance through the remaining milestones (d_geo), and whether the episode's goal is reached."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from lfjax.env import geometry as geo
from lfjax.env.config import EnvConfig
from lfjax.env.params import EnvParams
from lfjax.env.reductions import length


class Progress(NamedTuple):
    gap_passed: jax.Array  # [] bool
    door_passed: jax.Array  # [] bool
    target: jax.Array  # [2] the point the leader heads for
    d_geo: jax.Array  # [] distance to the goal through the remaining milestones
    goal_distance: jax.Array  # [] straight-line distance to the goal
    at_goal: jax.Array  # [] bool, within goal_radius
    reached: jax.Array  # [] bool: the success condition of `success_mode`


def target_and_dgeo(
    cfg: EnvConfig, pos: jax.Array, params: EnvParams, gap_passed: jax.Array, door_passed: jax.Array
) -> tuple[jax.Array, jax.Array]:
    """Current target point [2] and d_geo [] (goal distance through the remaining milestones)."""
    gap, door, goal = geo.gap_centre(params), geo.door_centre(params), geo.goal_position(params)
    if cfg.target_mode == "goal":
        return goal, length(goal - pos)
    door_to_goal = length(goal - door)
    d_before_gap = length(gap - pos) + length(door - gap) + door_to_goal
    d_before_door = length(door - pos) + door_to_goal
    d_after = length(goal - pos)
    target = jnp.where(door_passed, goal, jnp.where(gap_passed, door, gap))
    d_geo = jnp.where(door_passed, d_after, jnp.where(gap_passed, d_before_door, d_before_gap))
    return target, d_geo


def advance(cfg: EnvConfig, params: EnvParams, gap_passed: jax.Array, door_passed: jax.Array,
            leader: jax.Array, followers: jax.Array, present: jax.Array | None = None) -> Progress:
    """The milestones after a step to leader [3], followers [N, 3] (a milestone once passed stays passed);
    in platoon mode a follower not `present` [N] (a per-episode platoon size) need not get out."""
    gap_passed = gap_passed | (leader[1] > params.wall_y)
    door_passed = door_passed | (leader[0] > geo.WORLD_SIZE)
    target, d_geo = target_and_dgeo(cfg, leader[:2], params, gap_passed, door_passed)
    goal_distance = length(geo.goal_position(params) - leader[:2])
    at_goal = goal_distance < cfg.goal_radius
    if cfg.success_mode == "platoon":  # success once every robot is beyond the door line
        reached = leader[0] > geo.WORLD_SIZE
        for k in range(cfg.num_followers):
            out = followers[k, 0] > geo.WORLD_SIZE
            reached = reached & (out if present is None else out | ~present[k])
    else:
        reached = at_goal
    return Progress(gap_passed, door_passed, target, d_geo, goal_distance, at_goal, reached)
