"""How an episode ends (world.md §9): one outcome label per step, and the flags read from it."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from lfjax.env.collision import Contacts

# Outcome labels; 0 while the episode runs.
RUNNING, SUCCESS, COLLISION_LEADER, COLLISION_FOLLOWER, COLLISION_ROBOTS, TIMEOUT = range(6)
OUTCOMES = ("running", "success", "collision_leader", "collision_follower", "collision_robots", "timeout")


class Ending(NamedTuple):
    outcome: jax.Array  # [] int32, one of the labels above
    success: jax.Array  # [] bool
    collision: jax.Array  # [] bool, any of the three collision labels
    terminated: jax.Array  # [] bool: success or collision (no bootstrap)
    truncated: jax.Array  # [] bool: the time-out


def resolve(timed_out: jax.Array, reached: jax.Array, contacts: Contacts) -> Ending:
    """The outcome first, then every flag from it: a collision beats reaching the goal, and a time-out
    counts only if nothing else ended the episode (the later `where` wins)."""
    # Why this shape: with the flags read from one outcome, XLA stops fusing (= recomputing) the swept-collision
    # and clearance tests into each consumer (it did, ≈ 3×); and a `where` chain vectorises, where `jnp.select`
    # reduced over a stacked [6] axis in scalar code (−15% of the bare step at 4096 envs).
    outcome = jnp.full((), RUNNING, jnp.int32)
    for hit, label in ((timed_out, TIMEOUT), (reached, SUCCESS), (contacts.robots_hit, COLLISION_ROBOTS),
                       (contacts.follower_hit, COLLISION_FOLLOWER), (contacts.leader_hit, COLLISION_LEADER)):
        outcome = jnp.where(hit, jnp.int32(label), outcome)
    success = outcome == SUCCESS
    collision = (outcome >= COLLISION_LEADER) & (outcome <= COLLISION_ROBOTS)
    return Ending(outcome, success, collision, success | collision, outcome == TIMEOUT)
