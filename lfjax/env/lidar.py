"""Closed-form ray–segment LiDAR and point–segment clearances (no occupancy grid)."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp


def beam_offsets(num_beams: int, fov: float) -> jax.Array:
    """Beam angles relative to the heading, evenly spaced over [−fov/2, +fov/2] inclusive → [num_beams]."""
    if num_beams == 1:
        return jnp.zeros((1,), jnp.float32)
    return jnp.linspace(-fov / 2, fov / 2, num_beams, dtype=jnp.float32)


def _cross(ax: jax.Array, ay: jax.Array, bx: jax.Array, by: jax.Array) -> jax.Array:
    return ax * by - ay * bx


def lidar_scan(
    position: jax.Array,
    heading: jax.Array,
    segments: jax.Array,
    num_beams: int = 21,
    fov: float = 2 * math.pi / 3,
    max_range: float = 3.0,
) -> jax.Array:
    """Range along each beam to the nearest wall segment, in metres → [num_beams], `max_range` where nothing
    is hit within range. position [2], heading [], segments [S, 4] of (x0, y0, x1, y1)."""
    angles = heading + beam_offsets(num_beams, fov)  # [N]
    dx, dy = jnp.cos(angles)[:, None], jnp.sin(angles)[:, None]  # [N, 1]
    ax, ay, bx, by = (segments[:, i][None, :] for i in range(4))  # [1, S]
    ex, ey = bx - ax, by - ay
    wx, wy = ax - position[0], ay - position[1]
    denom = _cross(dx, dy, ex, ey)  # [N, S]; 0 for a beam parallel to the segment
    t_num = _cross(wx, wy, ex, ey)
    u_num = _cross(wx, wy, dx, dy)
    # Compare u = u_num / denom with [0, 1] without dividing: flip both by the sign of denom.
    sign = jnp.where(denom >= 0, 1.0, -1.0)
    abs_denom = denom * sign
    u_ok = (u_num * sign >= 0) & (u_num * sign <= abs_denom)
    t_ok = t_num * sign >= 0
    hit = u_ok & t_ok & (abs_denom > 1e-9)
    t = jnp.where(hit, t_num / jnp.where(hit, denom, 1.0), max_range)  # [N, S]
    return jnp.clip(jnp.min(t, axis=-1), 0.0, max_range)  # [N]


def point_segment_distance(point: jax.Array, segments: jax.Array) -> jax.Array:
    """Euclidean distance from point [2] to each segment → [S]."""
    a, b = segments[:, :2], segments[:, 2:]  # [S, 2]
    e = b - a
    w = point[None, :] - a
    u = jnp.clip(jnp.sum(w * e, -1) / jnp.maximum(jnp.sum(e * e, -1), 1e-12), 0.0, 1.0)  # [S]
    closest = a + u[:, None] * e
    return jnp.sqrt(jnp.sum((point[None, :] - closest) ** 2, -1))


def clearance(point: jax.Array, segments: jax.Array) -> jax.Array:
    """Distance from point [2] to the nearest wall → []."""
    return jnp.min(point_segment_distance(point, segments))


def crosses_any(p0: jax.Array, p1: jax.Array, segments: jax.Array) -> jax.Array:
    """Whether the straight move p0 → p1 touches or crosses any segment → [] bool (a swept check, so no
    speed or time step can tunnel through a wall)."""
    a, b = segments[:, :2], segments[:, 2:]  # [S, 2]
    m = p1 - p0
    e = b - a
    d1 = _cross(m[0], m[1], a[:, 0] - p0[0], a[:, 1] - p0[1])
    d2 = _cross(m[0], m[1], b[:, 0] - p0[0], b[:, 1] - p0[1])
    d3 = _cross(e[:, 0], e[:, 1], p0[0] - a[:, 0], p0[1] - a[:, 1])
    d4 = _cross(e[:, 0], e[:, 1], p1[0] - a[:, 0], p1[1] - a[:, 1])
    return jnp.any((d1 * d2 <= 0) & (d3 * d4 <= 0) & (jnp.abs(d3 - d4) > 0))
