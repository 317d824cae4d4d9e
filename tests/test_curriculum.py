"""The three-phase curriculum as a function of the global episode count."""

import chex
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


def test_stage_geometry_is_valid():
    for ep in (0, 15_000, 30_000):
        st = curriculum.stage(CFG, ep)
        base = curriculum.stage_base(st)
        np.testing.assert_allclose(float(base.gap_width), float(st.gap_width))
        keys = jax.random.split(jax.random.PRNGKey(ep), 32)
        p = jax.vmap(curriculum.sample_episode_params, in_axes=(0, None))(keys, st)
        geometry.validate_params(jax.device_get(p))
        q = jax.vmap(GeometryDistribution(base, st.strength).sample)(keys)
        chex.assert_trees_all_close(p, q)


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
