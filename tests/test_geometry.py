"""Geometry: wall segments, milestones, closed-form sampling, validation, named evaluation geometries."""

import math

import chex
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfjax.env import (
    EnvConfig,
    EnvParams,
    GeometryDistribution,
    LeaderFollowerEnv,
    eval_params,
    fixed_geometry,
    geometry,
    lidar,
)
from lfjax.env.params import as_arrays

N = 64  # geometries per hypothesis example


@jax.jit
def sample_batch(key, gap_width, door_width, d_coll, strength):
    base = as_arrays(EnvParams(gap_width=gap_width, door_width=door_width, d_coll=d_coll))
    return jax.vmap(lambda k: geometry.sample_geometry(k, base, strength))(jax.random.split(key, N))


def test_hard_wall_segments():
    segs = np.asarray(geometry.wall_segments(eval_params("hard")))
    assert segs.shape == (geometry.NUM_SEGMENTS, 4) == (7, 4)
    expected = [
        [0, 0, 8, 0], [0, 0, 0, 8], [0, 8, 8, 8],  # bottom, left, top
        [8, 0, 8, 6], [8, 7, 8, 8],  # right wall around the door (6.0 – 7.0)
        [0, 4, 3, 4], [5, 4, 8, 4],  # inner wall around the gap (3.0 – 5.0)
    ]
    np.testing.assert_allclose(segs, expected, atol=1e-6)


def test_wall_segments_batch():
    params = jax.vmap(lambda k: geometry.sample_geometry(k, eval_params("hard"), 1.0))(
        jax.random.split(jax.random.PRNGKey(0), 5))
    chex.assert_shape(jax.vmap(geometry.wall_segments)(params), (5, 7, 4))


def test_milestones():
    p = eval_params("medium")
    np.testing.assert_allclose(np.asarray(geometry.gap_centre(p)), [4.0, 4.0])
    np.testing.assert_allclose(np.asarray(geometry.door_centre(p)), [8.0, 6.5])
    np.testing.assert_allclose(np.asarray(geometry.goal_position(p)), [8.6, 6.5], atol=1e-6)


@pytest.mark.parametrize("name, gap, door", [("easy", 3.0, 2.0), ("medium", 2.5, 1.5), ("hard", 2.0, 1.0)])
def test_eval_params(name, gap, door):
    p = eval_params(name)
    assert (p.gap_width, p.door_width, p.d_coll) == (gap, door, 0.5)
    assert (p.wall_y, p.gap_x, p.door_y) == (4.0, 4.0, 6.5)
    assert (p.start_x, p.start_y, p.start_theta) == (2.0, 1.7, math.pi / 2)


def test_eval_params_generalization():
    with pytest.raises(ValueError, match="key"):
        eval_params("generalization")
    a = eval_params("generalization", jax.random.PRNGKey(0))
    b = eval_params("generalization", jax.random.PRNGKey(1))
    geometry.validate_params(a)
    assert float(a.gap_width) == 2.0 and float(a.door_width) == 1.0
    assert float(a.wall_y) != float(b.wall_y)


def test_eval_params_unknown_name():
    with pytest.raises(ValueError, match="geometry name"):
        eval_params("impossible")


# ---------------------------------------------------------------- sampling
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), strength=st.floats(0.0, 1.0), gap=st.floats(2.0, 3.0),
       door=st.floats(1.0, 2.0), d_coll=st.sampled_from([0.35, 0.5]))
def test_every_sampled_geometry_is_valid(seed, strength, gap, door, d_coll):
    p = jax.device_get(sample_batch(jax.random.PRNGKey(seed), jnp.float32(gap), jnp.float32(door),
                                    jnp.float32(d_coll), jnp.float32(strength)))
    geometry.validate_params(p)  # raises on any invalid one
    s = strength
    wall_y, gap_x, door_y = (np.asarray(x, np.float64) for x in (p.wall_y, p.gap_x, p.door_y))
    tol = 1e-5
    assert np.all(np.abs(wall_y - 4.0) <= 1.0 * s + tol)
    assert np.all(np.abs(gap_x - 4.0) <= 2.0 * s + tol)
    assert np.all(np.abs(door_y - 6.5) <= 1.0 * s + tol)
    # The gap keeps 0.5 m of wall on each side; the door stays 1.0 m above the wall and 0.5 m below the top.
    assert np.all(gap_x - gap / 2 >= 0.5 - tol) and np.all(gap_x + gap / 2 <= 7.5 + tol)
    assert np.all(door_y - door / 2 >= wall_y + 1.0 - tol) and np.all(door_y + door / 2 <= 7.5 + tol)
    # Start jitter ± (0.10 + 0.40 s) m and ± (5° + 25° s).
    xy, th = 0.10 + 0.40 * s, math.radians(5 + 25 * s)
    assert np.all(np.abs(np.asarray(p.start_x) - 2.0) <= xy + tol)
    assert np.all(np.abs(np.asarray(p.start_y) - 1.7) <= xy + tol)
    assert np.all(np.abs(np.asarray(p.start_theta) - math.pi / 2) <= th + tol)
    # Widths and d_coll pass through untouched.
    np.testing.assert_allclose(p.gap_width, gap, rtol=1e-6)
    np.testing.assert_allclose(p.door_width, door, rtol=1e-6)
    np.testing.assert_allclose(p.d_coll, d_coll, rtol=1e-6)


def test_strength_zero_is_start_jitter_only():
    p = jax.device_get(sample_batch(jax.random.PRNGKey(0), jnp.float32(2.0), jnp.float32(1.0), jnp.float32(0.5),
                                    jnp.float32(0.0)))
    np.testing.assert_array_equal(p.wall_y, 4.0)
    np.testing.assert_array_equal(p.gap_x, 4.0)
    np.testing.assert_array_equal(p.door_y, 6.5)
    assert np.std(p.start_x) > 0.02 and np.std(p.start_theta) > 0.01  # but the start does move


def test_full_strength_covers_the_ranges():
    p = jax.device_get(sample_batch(jax.random.PRNGKey(1), jnp.float32(2.0), jnp.float32(1.0), jnp.float32(0.5),
                                    jnp.float32(1.0)))
    assert np.ptp(p.wall_y) > 1.0 and np.ptp(p.gap_x) > 2.0 and np.ptp(p.door_y) > 0.5


_U_A = [1.0, -1.0, 1.0, 0.5, -0.5, -1.0]
_HARD_AT_1 = (5.0, 2.0, 7.0, 2.25, 1.45, math.pi / 3)  # wall +1; gap_x −2; door_y +1 clipped to 8 − 0.5 − 0.5
_HARD_AT_0 = (4.0, 4.0, 6.5, 2.05, 1.65, math.pi / 2 - math.radians(5))  # start jitter ± 0.10 m, ± 5° only


@pytest.mark.parametrize("name, strength, u, expected", [
    ("hard", 1.0, _U_A, _HARD_AT_1),
    ("hard", 5.0, _U_A, _HARD_AT_1),  # strength clipped to 1
    ("hard", 0.0, _U_A, _HARD_AT_0),
    ("hard", -1.0, _U_A, _HARD_AT_0),  # and to 0
    # s = 0.5: wall 4 − 0.3, gap_x 4 + 0.9, door_y 6.5 − 0.5; start ± 0.30 m, ± 17.5°
    ("hard", 0.5, [-0.6, 0.9, -1.0, -1.0, 1.0, 0.2], (3.7, 4.9, 6.0, 1.7, 2.0, math.pi / 2 + math.radians(3.5))),
    # Easy's 2 m door: the wall stops at 8 − 0.5 − 2 − 1 = 4.5 and the door is pinned at 4.5 + 1 + 1 = 6.5
    ("easy", 1.0, [1.0, 0.0, -1.0, 0.0, 0.0, 0.0], (4.5, 4.0, 6.5, 2.0, 1.7, math.pi / 2)),
])
def test_sampling_closed_form_against_hand_values(monkeypatch, name, strength, u, expected):
    """world.md §10's closed form, with the six uniform draws fixed by hand (widths and d_coll pass through)."""
    monkeypatch.setattr(jax.random, "uniform", lambda key, shape, dtype, lo, hi: jnp.asarray(u, dtype))
    base = eval_params(name)
    for p in (geometry.sample_geometry(jax.random.PRNGKey(0), base, strength),
              GeometryDistribution(base, strength).sample(jax.random.PRNGKey(0))):
        got = [float(getattr(p, f)) for f in ("wall_y", "gap_x", "door_y", "start_x", "start_y", "start_theta")]
        np.testing.assert_allclose(got, expected, atol=1e-6)
        np.testing.assert_allclose([float(p.gap_width), float(p.door_width), float(p.d_coll)],
                                   [base.gap_width, base.door_width, 0.5])


def test_sampling_is_key_dependent():
    dist = GeometryDistribution(eval_params("hard"), 1.0)
    a, c = dist.sample(jax.random.PRNGKey(7)), dist.sample(jax.random.PRNGKey(8))
    assert float(a.gap_x) != float(c.gap_x) and float(a.wall_y) != float(c.wall_y)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), strength=st.floats(0.0, 1.0), gap=st.floats(2.0, 3.0),
       door=st.floats(1.0, 2.0))
def test_sampled_starts_are_collision_free(seed, strength, gap, door):
    p = sample_batch(jax.random.PRNGKey(seed), jnp.float32(gap), jnp.float32(door), jnp.float32(0.5),
                     jnp.float32(strength))
    s = _reset_batch(p)
    cfg = EnvConfig()
    assert np.all(np.asarray(s.info["lidar_min"]) >= 0.5)  # not already inside the LiDAR margin
    assert np.all(np.asarray(s.info["follower_clearance"]) > cfg.body_radius)
    seg = jax.vmap(geometry.wall_segments)(p)
    lead_clear = jax.vmap(lambda q, sg: lidar.clearance(q[:2], sg))(s.leader, seg)
    assert np.all(np.asarray(lead_clear) > cfg.body_radius)


_env = LeaderFollowerEnv()
_reset_batch = jax.jit(jax.vmap(lambda p: _env.reset(jax.random.PRNGKey(0), p)))


# ---------------------------------------------------------------- validation
def test_fixed_geometry_defaults():
    """world.md §2's default (= Hard) layout and start pose."""
    p = fixed_geometry()
    assert (p.wall_y, p.gap_x, p.gap_width, p.door_y, p.door_width, p.d_coll) == (4.0, 4.0, 2.0, 6.5, 1.0, 0.5)
    assert (p.start_x, p.start_y, p.start_theta) == (2.0, 1.7, math.pi / 2)
    q = fixed_geometry(wall_y=3.5, gap_x=5.0, gap_width=2.5, door_y=6.0, door_width=1.5, d_coll=0.35)
    assert (q.wall_y, q.gap_x, q.gap_width, q.door_y, q.door_width, q.d_coll) == (3.5, 5.0, 2.5, 6.0, 1.5, 0.35)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(gap_width=0.0), "gap_width"),
        (dict(gap_width=-1.0), "gap_width"),
        (dict(door_width=0.0), "door_width"),
        (dict(door_width=-0.5), "door_width"),
        (dict(gap_x=1.0, gap_width=3.0), "gap_x"),  # the gap sticks out of the left wall
        (dict(gap_x=7.5, gap_width=2.0), "gap_x"),
        (dict(door_y=7.8, door_width=1.0), "door_y"),  # the door sticks out of the top wall
        (dict(wall_y=6.0, door_y=6.2, door_width=1.0), "door_y"),  # the door reaches below the inner wall
        (dict(door_width=5.0), "door_width"),  # wider than the room above the wall
        (dict(wall_y=8.5), "wall_y"),
        (dict(d_coll=-0.1), "d_coll"),
        (dict(d_coll=float("nan")), "d_coll"),
        (dict(gap_width=float("inf")), "gap_width"),
    ],
)
def test_fixed_geometry_rejects(kwargs, field):
    with pytest.raises(ValueError, match=rf"EnvParams\.{field}"):
        fixed_geometry(**kwargs)


def test_validate_params_start_and_batches():
    with pytest.raises(ValueError, match="start_y"):
        geometry.validate_params(EnvParams(start_y=4.5))  # the start must lie below the inner wall
    batch = jax.vmap(lambda k: geometry.sample_geometry(k, eval_params("hard"), 1.0))(
        jax.random.split(jax.random.PRNGKey(0), 4))
    geometry.validate_params(batch)
    bad = batch.replace(gap_width=batch.gap_width.at[2].set(-1.0))
    with pytest.raises(ValueError, match="gap_width"):
        geometry.validate_params(bad)


def test_validate_params_refuses_tracers():
    with pytest.raises(ValueError, match="concrete"):
        jax.jit(lambda w: geometry.validate_params(EnvParams(gap_width=w)).gap_width)(2.0)
