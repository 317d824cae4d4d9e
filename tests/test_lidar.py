"""LiDAR (closed-form ray–segment), point–segment clearances and the swept wall-crossing test."""

import math

import chex
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfjax.env import eval_params, geometry, lidar

FOV = 2 * math.pi / 3
MAX_RANGE = 3.0
HARD = geometry.wall_segments(eval_params("hard"))  # gap x ∈ [3, 5] at y = 4, door y ∈ [6, 7] at x = 8
SETTINGS = settings(max_examples=40, deadline=None)

scan = jax.jit(lidar.lidar_scan, static_argnames=("num_beams", "fov", "max_range"))
scan_hard = jax.jit(lambda p, h: lidar.lidar_scan(p, h, HARD))
clear_hard = jax.jit(lambda p: lidar.clearance(p, HARD))
crosses_hard = jax.jit(lambda a, b: lidar.crosses_any(a, b, HARD))
dist_hard = jax.jit(lambda p: lidar.point_segment_distance(p, HARD))


def f32(*xs):
    return jnp.asarray(xs, jnp.float32)


# ---------------------------------------------------------------- beam layout
def test_beam_offsets_span_the_fov_inclusive():
    off = np.asarray(lidar.beam_offsets(21, FOV))
    assert off.shape == (21,)
    np.testing.assert_allclose(off[0], -FOV / 2, atol=1e-6)
    np.testing.assert_allclose(off[-1], FOV / 2, atol=1e-6)
    np.testing.assert_allclose(off[10], 0.0, atol=1e-6)
    np.testing.assert_allclose(np.diff(off), FOV / 20, atol=1e-6)
    np.testing.assert_array_equal(np.asarray(lidar.beam_offsets(1, FOV)), [0.0])


def test_first_beam_at_heading_minus_half_fov_last_at_plus():
    # One vertical wall x = 1 covering only y ≥ 0: from the origin facing +x, only beams with a
    # non-negative offset (to the left, counter-clockwise) can hit it, at range 1 / cos(offset).
    seg = f32(1.0, 0.0, 1.0, 100.0)[None]
    ranges = np.asarray(scan(f32(0.0, 0.0), jnp.float32(0.0), seg, num_beams=21, fov=FOV, max_range=10.0))
    off = np.linspace(-FOV / 2, FOV / 2, 21)
    assert ranges.shape == (21,)
    np.testing.assert_allclose(ranges[:10], 10.0)  # negative offsets point below y = 0: miss
    np.testing.assert_allclose(ranges[10:], 1.0 / np.cos(off[10:]), rtol=1e-5)
    np.testing.assert_allclose(ranges[-1], 2.0, rtol=1e-5)  # heading + 60°: 1 / cos 60°
    # Mirror the wall below the x-axis: now the first beam (heading − 60°) is the one that hits at 2.0.
    seg = f32(1.0, -100.0, 1.0, 0.0)[None]
    ranges = np.asarray(scan(f32(0.0, 0.0), jnp.float32(0.0), seg, num_beams=21, fov=FOV, max_range=10.0))
    np.testing.assert_allclose(ranges[0], 2.0, rtol=1e-5)
    np.testing.assert_allclose(ranges[11:], 10.0)


def test_single_beam_points_along_the_heading():
    seg = f32(0.0, 2.0, 4.0, 2.0)[None]
    r = scan(f32(1.0, 0.5), jnp.float32(math.pi / 2), seg, num_beams=1, fov=FOV, max_range=MAX_RANGE)
    np.testing.assert_allclose(np.asarray(r), [1.5], rtol=1e-6)


# ---------------------------------------------------------------- hand-computed cases on Hard
def test_wall_straight_ahead():
    # From (2, 2.5) facing +y the centre beam meets the inner wall (left part, x ∈ [0, 3]) at y = 4.
    r = np.asarray(scan_hard(f32(2.0, 2.5), jnp.float32(math.pi / 2)))
    np.testing.assert_allclose(r[10], 1.5, atol=1e-5)
    # Beam at offset α (from vertical) meets y = 4 at 1.5 / cos α while x = 2 + 1.5 tan α stays in [0, 3].
    off = np.linspace(-FOV / 2, FOV / 2, 21)
    for i in range(21):
        x_hit = 2.0 - 1.5 * np.tan(off[i])  # positive offsets turn left (towards −x)
        if 0.0 <= x_hit <= 3.0:  # otherwise the left wall or the gap intervenes
            np.testing.assert_allclose(r[i], min(1.5 / np.cos(off[i]), MAX_RANGE), atol=1e-5)


def test_beam_through_the_door_reads_max_range():
    # From (7.5, 6.5) facing +x: beams within ±45° leave through the door (y ∈ [6, 7] at x = 8).
    r = np.asarray(scan_hard(f32(7.5, 6.5), jnp.float32(0.0)))
    off = np.linspace(-FOV / 2, FOV / 2, 21)
    np.testing.assert_allclose(r[10], MAX_RANGE)
    through = np.abs(0.5 * np.tan(off)) < 0.5
    np.testing.assert_allclose(r[through], MAX_RANGE)
    # The outermost beams hit the right wall beside the door at 0.5 / cos 60° = 1.0.
    np.testing.assert_allclose(r[[0, -1]], 1.0, atol=1e-5)
    np.testing.assert_allclose(r[~through], 0.5 / np.cos(off[~through]), atol=1e-5)


def test_beam_through_the_gap():
    # From (4, 3) facing +y the centre beam passes the gap and meets the top wall 5 m away: max range.
    r = np.asarray(scan_hard(f32(4.0, 3.0), jnp.float32(math.pi / 2)))
    np.testing.assert_allclose(r[10], MAX_RANGE)


@SETTINGS
@given(heading=st.floats(-math.pi, math.pi))
def test_nothing_in_range_reads_max_range(heading):
    # The outer box only: from its centre every wall is ≥ 4 m away along any ray.
    box = geometry.wall_segments(eval_params("hard"))[:3]
    box = jnp.concatenate([box, f32(8.0, 0.0, 8.0, 8.0)[None]], 0)
    r = scan(f32(4.0, 4.0), jnp.asarray(heading, jnp.float32), box, num_beams=21, fov=FOV, max_range=MAX_RANGE)
    np.testing.assert_array_equal(np.asarray(r), np.full(21, MAX_RANGE, np.float32))


def test_parallel_beam_misses_collinear_segment():
    seg = f32(1.0, 0.0, 2.0, 0.0)[None]
    r = scan(f32(0.0, 0.0), jnp.float32(0.0), seg, num_beams=1, fov=FOV, max_range=MAX_RANGE)
    assert float(r[0]) == MAX_RANGE  # a beam along the segment's own line counts as no hit


def test_segment_behind_is_not_seen():
    seg = f32(-1.0, -5.0, -1.0, 5.0)[None]
    r = scan(f32(0.0, 0.0), jnp.float32(0.0), seg, num_beams=21, fov=FOV, max_range=MAX_RANGE)
    np.testing.assert_array_equal(np.asarray(r), np.full(21, MAX_RANGE, np.float32))


# ---------------------------------------------------------------- properties
positions = st.tuples(st.floats(0.05, 7.95), st.floats(0.05, 7.95))


@SETTINGS
@given(pos=positions, heading=st.floats(-4 * math.pi, 4 * math.pi))
def test_lidar_in_range_and_hits_lie_on_walls(pos, heading):
    p = f32(*pos)
    r = np.asarray(scan_hard(p, jnp.asarray(heading, jnp.float32)))
    assert r.shape == (21,)
    assert np.all(np.isfinite(r)) and np.all(r >= 0.0) and np.all(r <= MAX_RANGE)
    angles = heading + np.linspace(-FOV / 2, FOV / 2, 21)
    for i in np.nonzero(r < MAX_RANGE)[0]:
        d = np.array([np.cos(angles[i]), np.sin(angles[i])])
        hit = np.asarray(pos) + r[i] * d
        # The reported hit point is on a wall ...
        assert float(clear_hard(jnp.asarray(hit, jnp.float32))) < 1e-3
        # ... and the beam reaches it unobstructed (stop 1 cm short: no wall crossed on the way).
        short = np.asarray(pos) + max(r[i] - 1e-2, 0.0) * d
        assert not bool(crosses_hard(p, jnp.asarray(short, jnp.float32)))


@SETTINGS
@given(pos=positions, heading=st.floats(-math.pi, math.pi))
def test_lidar_min_is_at_least_the_clearance(pos, heading):
    r = np.asarray(scan_hard(f32(*pos), jnp.asarray(heading, jnp.float32)))
    c = float(clear_hard(f32(*pos)))
    assert r.min() >= c - 1e-4  # no beam can find a wall closer than the nearest wall


# ---------------------------------------------------------------- clearances
def test_point_segment_distance_hand_cases():
    d = np.asarray(dist_hard(f32(2.0, 2.0)))  # bottom, left, inner-left all 2 m away
    assert d.shape == (7,)
    np.testing.assert_allclose(d[[0, 1, 5]], 2.0, atol=1e-6)
    np.testing.assert_allclose(float(clear_hard(f32(2.0, 2.0))), 2.0, atol=1e-6)
    # In the middle of the gap: the nearest points are the gap edges (3, 4) and (5, 4), 1 m away.
    np.testing.assert_allclose(float(clear_hard(f32(4.0, 4.0))), 1.0, atol=1e-6)
    # Beside the door: the door edges (8, 6) and (8, 7) are 0.5 m from (8, 6.5) ...
    np.testing.assert_allclose(float(clear_hard(f32(8.0, 6.5))), 0.5, atol=1e-6)
    # ... and an endpoint-closest case: from (9, 5) to the lower right wall's end (8, 6).
    np.testing.assert_allclose(float(dist_hard(f32(9.0, 7.0))[3]), math.hypot(1.0, 1.0), atol=1e-6)


def test_degenerate_segment_is_a_point():
    seg = f32(1.0, 1.0, 1.0, 1.0)[None]
    np.testing.assert_allclose(float(lidar.clearance(f32(4.0, 5.0), seg)), 5.0, atol=1e-6)


# ---------------------------------------------------------------- swept crossing
@pytest.mark.parametrize(
    "p0, p1, expected",
    [
        ((2.0, 3.9), (2.0, 4.1), True),  # through the inner wall, left of the gap
        ((6.0, 4.1), (6.0, 3.9), True),  # through the inner wall, right of the gap, downwards
        ((4.0, 3.9), (4.0, 4.1), False),  # through the gap
        ((7.9, 6.5), (8.1, 6.5), False),  # through the door
        ((7.9, 5.0), (8.1, 5.0), True),  # through the right wall below the door
        ((2.0, 3.9), (2.5, 3.9), False),  # parallel to the wall
        ((2.0, 3.9), (2.0, 3.9), False),  # no move
        ((2.0, 3.9), (2.0, 4.0), True),  # ends exactly on the wall: touches
        ((1.0, 1.0), (20.0, 1.0), True),  # a huge step cannot jump the right wall
        ((0.5, 0.5), (-0.5, -0.5), True),  # through the corner
    ],
)
def test_crosses_any_cases(p0, p1, expected):
    assert bool(crosses_hard(f32(*p0), f32(*p1))) is expected


def _segments_intersect(p0, p1, segs):
    """Float64 reference: proper or touching intersection of p0→p1 with any segment."""
    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    for x0, y0, x1, y1 in segs:
        a, b = (x0, y0), (x1, y1)
        d1, d2 = orient(p0, p1, a), orient(p0, p1, b)
        d3, d4 = orient(a, b, p0), orient(a, b, p1)
        if d1 * d2 < 0 and d3 * d4 < 0:
            return True
    return False


@settings(max_examples=50, deadline=None)
@given(p0=positions, step=st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0)))
def test_crosses_any_matches_reference(p0, step):
    p1 = (p0[0] + step[0], p0[1] + step[1])
    segs = np.asarray(HARD, np.float64)
    ref = _segments_intersect(p0, p1, segs)
    got = bool(crosses_hard(f32(*p0), f32(*p1)))
    if ref:
        assert got  # every proper crossing is caught
    elif got:
        # A crossing the float64 reference calls none must be a touch: the two segments (nearly) meet.
        assert min(_segment_gap(p0, p1, s) for s in segs) < 1e-4


def _point_seg(p, a, b):
    p, a, b = (np.asarray(v, np.float64) for v in (p, a, b))
    e = b - a
    u = np.clip(np.dot(p - a, e) / max(np.dot(e, e), 1e-300), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + u * e)))


def _segment_gap(p0, p1, seg):
    """Distance between segment p0→p1 and a non-intersecting wall segment (float64)."""
    a, b = seg[:2], seg[2:]
    return min(_point_seg(p0, a, b), _point_seg(p1, a, b), _point_seg(a, p0, p1), _point_seg(b, p0, p1))


def test_lidar_is_vmappable_and_jittable():
    pos = jnp.tile(f32(2.0, 2.5)[None], (5, 1))
    heads = jnp.full((5,), math.pi / 2, jnp.float32)
    r = jax.jit(jax.vmap(lambda p, h: lidar.lidar_scan(p, h, HARD)))(pos, heads)
    chex.assert_shape(r, (5, 21))
    chex.assert_trees_all_close(r[0], lidar.lidar_scan(pos[0], heads[0], HARD), atol=1e-6)
