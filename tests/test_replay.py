"""Functional PER / uniform replay: never an unfilled or zero-priority slot, finite weights, proportional."""

import chex
import jax
import jax.numpy as jnp
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from lfjax.agent.replay import PrioritizedReplay, UniformReplay, next_obs_from

CAP, D, F = 64, 6, 2


def _add(buf, state, n, start):
    obs = jnp.arange(start, start + n, dtype=jnp.float32)[:, None] * jnp.ones((1, D))
    return buf.add(state, obs, obs[:, :F] + 0.5, jnp.arange(n) % 40, jnp.ones(n), jnp.ones(n))


@jax.jit
def _sample_update(state, key, td_scale):
    buf = PrioritizedReplay(CAP, D, F)
    k1, k2 = jax.random.split(key)
    idx, batch, w = buf.sample(state, k1, 16, jnp.float32(0.4))
    td = td_scale * jax.random.exponential(k2, (16,)) * jax.random.bernoulli(k2, 0.7, (16,))
    return buf.update_priorities(state, idx, td), idx, w, state.priority[idx]


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.integers(1, 12), st.floats(0.0, 1e4)), min_size=1, max_size=40), st.integers(0, 2**31 - 1))
def test_per_never_returns_unfilled_or_zero_priority_and_weights_finite(ops, seed):
    buf = PrioritizedReplay(CAP, D, F)
    state = buf.init()
    key = jax.random.PRNGKey(seed)
    added = 0
    for n, td_scale in ops:
        state = _add(buf, state, n, added)
        added += n
        key, k = jax.random.split(key)
        state, idx, w, prio = _sample_update(state, k, jnp.float32(td_scale))
        idx, w, prio = np.asarray(idx), np.asarray(w), np.asarray(prio)
        assert (idx >= 0).all() and (idx < min(added, CAP)).all()
        assert (prio > 0).all()
        assert np.isfinite(w).all() and (w > 0).all() and (w <= 1.0 + 1e-6).all()
    assert int(state.size) == min(added, CAP)


def test_per_samples_proportionally_to_priority():
    buf = PrioritizedReplay(8, 1, 1, alpha=1.0, eps=0.0)
    state = buf.add(buf.init(), jnp.zeros((8, 1)), jnp.zeros((8, 1)), jnp.zeros(8, jnp.int32), jnp.zeros(8), jnp.ones(8))
    target = jnp.array([1.0, 2.0, 3.0, 4.0, 0.5, 0.5, 4.0, 1.0])
    state = buf.update_priorities(state, jnp.arange(8), target)
    idx = jax.jit(jax.vmap(lambda k: buf.sample(state, k, 32, 1.0)[0]))(jax.random.split(jax.random.PRNGKey(0), 500))
    freq = np.bincount(np.asarray(idx).ravel(), minlength=8) / idx.size
    np.testing.assert_allclose(freq, np.asarray(target / target.sum()), atol=0.01)


def test_per_unfilled_slots_never_sampled_and_new_at_max_priority():
    buf = PrioritizedReplay(100, D, F)
    state = _add(buf, buf.init(), 5, 0)
    state = buf.update_priorities(state, jnp.arange(5), jnp.array([10.0, 0.0, 0.0, 0.0, 0.0]))
    np.testing.assert_allclose(float(state.max_priority), (10.0 + 1e-6) ** 0.6, rtol=1e-6)
    state = _add(buf, state, 3, 5)
    np.testing.assert_allclose(np.asarray(state.priority[5:8]), float(state.max_priority))
    idx, _, w = buf.sample(state, jax.random.PRNGKey(1), 2000 // 16 * 16, 0.5)
    assert np.asarray(idx).max() < 8


def test_uniform_replay_same_interface():
    buf = UniformReplay(CAP, D, F)
    state = _add(buf, buf.init(), 10, 0)
    idx, batch, w = buf.sample(state, jax.random.PRNGKey(0), 32, 0.4)
    assert np.asarray(idx).max() < 10
    np.testing.assert_array_equal(np.asarray(w), 1.0)
    assert buf.update_priorities(state, idx, jnp.ones(32)) is state
    chex.assert_shape(batch.next_obs, (32, D))


def test_ring_overwrites_oldest_and_next_obs_rebuilt():
    buf = UniformReplay(4, D, F)
    state = _add(buf, buf.init(), 3, 0)
    state = _add(buf, state, 3, 3)  # 6 written into 4 slots: 4, 5 overwrite 0, 1
    np.testing.assert_array_equal(np.asarray(state.obs[:, 0]), [4, 5, 2, 3])
    assert int(state.insert_pos) == 2 and int(state.size) == 4
    obs = jnp.arange(6.0)[None]
    np.testing.assert_array_equal(np.asarray(next_obs_from(obs, jnp.array([[9.0, 8.0]]))), [[9, 8, 0, 1, 2, 3]])


def test_invalid_add_writes_nothing():
    buf = PrioritizedReplay(CAP, D, F)
    s0 = buf.init()
    s1 = buf.add(s0, jnp.ones((3, D)), jnp.ones((3, F)), jnp.zeros(3, jnp.int32), jnp.ones(3), jnp.ones(3), valid=False)
    chex.assert_trees_all_equal(s0, s1)


def test_full_size_replay_fits_100mb_per_seed():
    buf = PrioritizedReplay(100_000, 108, 36)
    state = jax.eval_shape(buf.init)
    nbytes = sum(np.prod(x.shape) * x.dtype.itemsize for x in jax.tree_util.tree_leaves(state))
    assert nbytes <= 100e6, nbytes


def test_two_level_search_matches_a_full_prefix_sum():
    """The block search picks the slot a float64 prefix sum over the whole buffer would pick."""
    cap = 1000  # blocks of 25
    buf = PrioritizedReplay(cap, 1, 1)
    rng = np.random.default_rng(0)
    prio = rng.exponential(size=cap) * (rng.random(cap) < 0.6)  # ~40% zeros, including whole runs
    prio[300:420] = 0.0
    state = buf.init().replace(priority=jnp.asarray(prio, jnp.float32), size=jnp.int32(cap),
                               insert_pos=jnp.int32(0))
    u = jnp.asarray(rng.random(4096), jnp.float32)
    idx = np.asarray(jax.jit(buf._search)(state, u))
    cum = np.cumsum(np.asarray(prio, np.float32).astype(np.float64))
    expected = np.searchsorted(cum, np.asarray(u, np.float64) * cum[-1], side="right")
    assert (prio[idx] > 0).all()
    assert np.mean(idx == expected) > 0.995  # float32 vs float64 mass can disagree at a slot edge
