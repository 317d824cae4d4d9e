"""On-board sensing of the robot ahead (world.md §17): each follower's own range sensor measures the range and
bearing to its predecessor (the leader for follower 1), with no channel in between. It is a 2D LiDAR of the
leader's range (`max_range`, 3 m) with a field of view of `sense_fov` (270°: a follower in the folded start
chain faces along the chain, not towards its predecessor); the predecessor's identity is taken as known.

A measurement exists when the predecessor's centre is within the sensor's range and field of view and no wall
crosses the line between the two centres (the LiDAR's float32 segment geometry, `lidar.crosses_any`). Robots
do not occlude each other: the predecessor is the nearest robot on the path ahead. With the fault model on,
the range gets the LiDAR's Gaussian noise and a measurement is dropped with the beam-dropout probability.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from lfjax.env import faults as flt
from lfjax.env.kinematics import wrap_angle
from lfjax.env.lidar import crosses_any

SENSE_STREAM = 0x53454E53  # folded into the step key for the sensor's noise and dropouts


class Sensed(NamedTuple):
    """Each follower's measurement of its predecessor this step."""

    valid: jax.Array  # [N] bool: in range, in view, not behind a wall (and not dropped)
    range: jax.Array  # [N] m, centre to centre (0 where not valid)
    bearing: jax.Array  # [N] rad, in the follower's frame (0 where not valid)


def predecessors(leader: jax.Array, followers: jax.Array) -> jax.Array:
    """The robot each follower follows: the leader for follower 1, follower i − 1 for follower i → [N, 3]."""
    return jnp.concatenate([leader[None], followers[:-1]])


def measure(followers: jax.Array, ahead: jax.Array, segments: jax.Array, max_range: float, fov: float) -> Sensed:
    """The exact measurements [N] of `ahead` [N, 3] from `followers` [N, 3] past the walls segments [S, 4]."""
    rel = ahead[:, :2] - followers[:, :2]  # [N, 2]
    rng = jnp.sqrt(rel[:, 0] * rel[:, 0] + rel[:, 1] * rel[:, 1])
    bearing = wrap_angle(jnp.arctan2(rel[:, 1], rel[:, 0]) - followers[:, 2])
    blocked = jax.vmap(crosses_any, in_axes=(0, 0, None))(followers[:, :2], ahead[:, :2], segments)  # [N]
    valid = (rng <= max_range) & (jnp.abs(bearing) <= fov / 2) & ~blocked
    return Sensed(valid, jnp.where(valid, rng, 0.0), jnp.where(valid, bearing, 0.0))


def corrupt(key: jax.Array, sensed: Sensed, faults: flt.FaultParams, max_range: float) -> Sensed:
    """The fault model on the measurements: range noise σ = `lidar_noise`, dropped with `beam_dropout`."""
    k_noise, k_drop = jax.random.split(jax.random.fold_in(key, SENSE_STREAM))
    noise = faults.lidar_noise * jax.random.normal(k_noise, sensed.range.shape)
    dropped = jax.random.uniform(k_drop, sensed.range.shape) < faults.beam_dropout
    valid = sensed.valid & ~dropped
    rng = jnp.clip(sensed.range + noise, 0.0, max_range)
    return Sensed(valid, jnp.where(valid, rng, 0.0), jnp.where(valid, sensed.bearing, 0.0))


def position(followers: jax.Array, sensed: Sensed) -> jax.Array:
    """Where each follower places its predecessor in the world frame from its own pose [N, 3] → [N, 2]."""
    angle = followers[:, 2] + sensed.bearing
    return followers[:, :2] + sensed.range[:, None] * jnp.stack([jnp.cos(angle), jnp.sin(angle)], -1)
