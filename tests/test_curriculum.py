"""The three-phase curriculum as a function of the global episode count."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lfjax.env import CurriculumConfig, GeometryDistribution, curriculum, geometry

CFG = CurriculumConfig()
stage = jax.jit(lambda ep: curriculum.stage(CFG, ep))


@pytest.mark.parametrize(
    "episode, phase, gap, door, d_coll, strength",
    [
        (0, 1, 3.0, 2.0, 0.35, 0.0),
        (9_999, 1, 3.0, 2.0, 0.35, 0.0),
        (10_000, 2, 3.0, 2.0, 0.50, 0.0),
        (20_000, 2, 2.5, 1.5, 0.50, 0.5),
        (29_999, 2, 2.0 + 1 / 20_000, 1.0 + 1 / 20_000, 0.50, 1 - 1 / 20_000),
        (30_000, 3, 2.0, 1.0, 0.50, 1.0),
        (10**6, 3, 2.0, 1.0, 0.50, 1.0),
    ],
)
def test_phase_boundaries(episode, phase, gap, door, d_coll, strength):
    for st in (curriculum.stage(CFG, episode), stage(jnp.int32(episode))):  # eager and traced agree
        assert int(st.phase) == phase
        np.testing.assert_allclose(float(st.gap_width), gap, atol=1e-5)
        np.testing.assert_allclose(float(st.door_width), door, atol=1e-5)
        np.testing.assert_allclose(float(st.d_coll), d_coll, atol=1e-6)
        np.testing.assert_allclose(float(st.strength), strength, atol=1e-5)


def test_progress_is_monotone_and_clipped():
    eps = jnp.arange(0, 40_000, 500)
    lam = np.asarray(jax.vmap(lambda e: curriculum.phase_progress(CFG, e))(eps))
    assert lam[0] == 0.0 and lam[-1] == 1.0
    assert np.all(np.diff(lam) >= 0)
    gaps = np.asarray(jax.vmap(lambda e: curriculum.stage(CFG, e).gap_width)(eps))
    assert np.all(np.diff(gaps) <= 0) and gaps.min() == pytest.approx(2.0) and gaps.max() == pytest.approx(3.0)


@pytest.mark.parametrize("episode", [0, 10_000, 25_000, 10**6])
def test_disabled_is_phase_three(episode):
    st = curriculum.stage(CurriculumConfig(enabled=False), episode)
    assert int(st.phase) == 3
    np.testing.assert_allclose([float(st.gap_width), float(st.door_width), float(st.d_coll), float(st.strength)],
                               [2.0, 1.0, 0.5, 1.0], atol=1e-6)


def test_custom_schedule_and_final_strength():
    cfg = CurriculumConfig(phase1_end=100, phase2_end=300, final_strength=0.5)
    st = curriculum.stage(cfg, 200)
    assert int(st.phase) == 2
    np.testing.assert_allclose(float(st.strength), 0.25, atol=1e-6)
    np.testing.assert_allclose(float(curriculum.stage(cfg, 300).strength), 0.5, atol=1e-6)
    # phase1_end == phase2_end: straight from phase 1 to phase 3.
    cfg = CurriculumConfig(phase1_end=50, phase2_end=50)
    assert int(curriculum.stage(cfg, 49).phase) == 1 and int(curriculum.stage(cfg, 50).phase) == 3


@pytest.mark.parametrize("ep, gap, door, d_coll, s", [
    (0, 3.0, 2.0, 0.35, 0.0), (15_000, 2.75, 1.75, 0.50, 0.25), (30_000, 2.0, 1.0, 0.50, 1.0),
])
def test_stage_geometry_against_hand_values(ep, gap, door, d_coll, s):
    """A stage's base is the §2 default layout with the stage's widths and d_coll; its episodes (through
    `sample_episode_params` and through the `GeometryDistribution` the learner builds) keep those widths and
    d_coll and move walls and start only within strength s (world.md §10)."""
    st = curriculum.stage(CFG, ep)
    base = curriculum.stage_base(st)
    got = [float(getattr(base, f)) for f in ("wall_y", "gap_x", "door_y", "start_x", "start_y", "start_theta")]
    np.testing.assert_allclose(got, [4.0, 4.0, 6.5, 2.0, 1.7, math.pi / 2], atol=1e-6)
    np.testing.assert_allclose([float(base.gap_width), float(base.door_width), float(base.d_coll)], [gap, door, d_coll],
                               atol=1e-5)
    keys = jax.random.split(jax.random.PRNGKey(ep), 64)
    for draw in (lambda k: curriculum.sample_episode_params(k, st), GeometryDistribution(base, st.strength).sample):
        p = jax.device_get(jax.vmap(draw)(keys))
        geometry.validate_params(p)
        np.testing.assert_allclose(p.gap_width, gap, atol=1e-5)
        np.testing.assert_allclose(p.door_width, door, atol=1e-5)
        np.testing.assert_allclose(p.d_coll, d_coll, atol=1e-6)
        tol = 1e-5
        assert np.all(np.abs(p.wall_y - 4.0) <= 1.0 * s + tol) and np.all(np.abs(p.gap_x - 4.0) <= 2.0 * s + tol)
        assert np.all(np.abs(p.door_y - 6.5) <= 1.0 * s + tol)
        assert np.all(np.abs(p.start_x - 2.0) <= 0.10 + 0.40 * s + tol)
        assert np.all(np.abs(p.start_theta - math.pi / 2) <= math.radians(5 + 25 * s) + tol)
        assert np.ptp(p.start_x) > 0.10 + 0.40 * s  # the start jitter is used (64 draws over ± that range)
        if s == 0:  # phase 1: only the start moves
            np.testing.assert_array_equal([p.wall_y, p.gap_x, p.door_y], np.broadcast_to([[4.0], [4.0], [6.5]], (3, 64)))
        else:
            assert np.ptp(p.wall_y) > s and np.ptp(p.gap_x) > 2 * s


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(phase1_end=-1), "phase1_end"),
        (dict(phase1_end=1.5), "phase1_end"),
        (dict(phase1_end=100, phase2_end=50), "phase2_end"),
        (dict(gap_width=(3.0, -2.0)), "gap_width"),
        (dict(door_width=(2.0,)), "door_width"),
        (dict(d_coll=(0.35, 9.0)), "d_coll"),
        (dict(final_strength=1.5), "final_strength"),
        (dict(final_strength=-0.1), "final_strength"),
    ],
)
def test_invalid_config(kwargs, field):
    with pytest.raises(ValueError, match=rf"curriculum\.{field}"):
        CurriculumConfig(**kwargs)
