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


def _columns(segments: jax.Array) -> list[tuple[jax.Array, jax.Array, jax.Array, jax.Array]]:
    """The segments [S, 4] as S tuples of scalars (x0, y0, x1, y1).

    The functions below loop over the (few, static) segments in Python and combine them elementwise
    (min / or): under vmap XLA then emits flat loops over the batch instead of reductions over short minor
    axes ([..., S] and [..., 2]), which vectorise poorly on CPU. Measured on CPU at 4096 envs: the clearance
    about 15x and the env's two LiDAR scans per auto-reset step about 3x faster (scripts/bench_env.py).
    """
    return [(segments[k, 0], segments[k, 1], segments[k, 2], segments[k, 3]) for k in range(segments.shape[0])]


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
    offsets = beam_offsets(num_beams, fov)  # [N], constant
    c, s = jnp.cos(heading), jnp.sin(heading)
    co, so = jnp.cos(offsets), jnp.sin(offsets)
    dx, dy = c * co - s * so, s * co + c * so  # beam directions by rotation: 2 transcendentals, not 2N
    px, py = position[0], position[1]
    # The nearest hit so far as a fraction num / den (den > 0), so the loop needs no division: a hit at
    # t = t_num / denom is nearer when t_num · den < num · denom (after flipping both by the sign of denom).
    num = jnp.full((num_beams,), max_range, jnp.float32)
    den = jnp.ones((num_beams,), jnp.float32)
    for ax, ay, bx, by in _columns(segments):
        ex, ey = bx - ax, by - ay
        wx, wy = ax - px, ay - py
        denom = _cross(dx, dy, ex, ey)  # [N]; 0 for a beam parallel to the segment
        t_num = _cross(wx, wy, ex, ey)  # []
        u_num = _cross(wx, wy, dx, dy)  # [N]
        # Compare u = u_num / denom with [0, 1] and t = t_num / denom with 0 without dividing.
        sign = jnp.where(denom >= 0, 1.0, -1.0)
        abs_denom, t_s, u_s = denom * sign, t_num * sign, u_num * sign
        hit = (u_s >= 0) & (u_s <= abs_denom) & (t_s >= 0) & (abs_denom > 1e-9)
        nearer = hit & (t_s * den < num * abs_denom)
        num = jnp.where(nearer, t_s, num)
        den = jnp.where(nearer, abs_denom, den)
    return jnp.clip(num / den, 0.0, max_range)  # [N]


def _squared_distances(point: jax.Array, segments: jax.Array) -> list[jax.Array]:
    px, py = point[0], point[1]
    out = []
    for ax, ay, bx, by in _columns(segments):
        ex, ey = bx - ax, by - ay
        wx, wy = px - ax, py - ay
        u = jnp.clip((wx * ex + wy * ey) / jnp.maximum(ex * ex + ey * ey, 1e-12), 0.0, 1.0)
        cx, cy = wx - u * ex, wy - u * ey
        out.append(cx * cx + cy * cy)
    return out


def point_segment_distance(point: jax.Array, segments: jax.Array) -> jax.Array:
    """Euclidean distance from point [2] to each segment → [S]."""
    return jnp.sqrt(jnp.stack(_squared_distances(point, segments), -1))


def clearance(point: jax.Array, segments: jax.Array) -> jax.Array:
    """Distance from point [2] to the nearest wall → []."""
    d2 = _squared_distances(point, segments)
    best = d2[0]
    for d in d2[1:]:
        best = jnp.minimum(best, d)
    return jnp.sqrt(best)


def crosses_any(p0: jax.Array, p1: jax.Array, segments: jax.Array) -> jax.Array:
    """Whether the straight move p0 → p1 touches or crosses any segment → [] bool (a swept check, so no
    speed or time step can tunnel through a wall)."""
    mx, my = p1[0] - p0[0], p1[1] - p0[1]
    hit = jnp.zeros((), bool)
    for ax, ay, bx, by in _columns(segments):
        ex, ey = bx - ax, by - ay
        d1 = _cross(mx, my, ax - p0[0], ay - p0[1])
        d2 = _cross(mx, my, bx - p0[0], by - p0[1])
        d3 = _cross(ex, ey, p0[0] - ax, p0[1] - ay)
        d4 = _cross(ex, ey, p1[0] - ax, p1[1] - ay)
        hit = hit | ((d1 * d2 <= 0) & (d3 * d4 <= 0) & (jnp.abs(d3 - d4) > 0))
    return hit
