"""Functional PER / uniform replay: never an unfilled or zero-priority slot, finite weights, proportional."""

import chex
import jax
import jax.numpy as jnp
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from lfjax.learners.replay import PrioritizedReplay, UniformReplay, next_obs_from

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


def _nstep_reference(records, idx, n, e, gamma):
    """records[slot] = (env, t, reward, discount, last, next_obs id); the n-step target by walking env time."""
    by_env_t = {(r[0], r[1]): r for r in records.values()}
    env, t, *_ = records[idx]
    ret, m = 0.0, 0
    for k in range(n):
        r = by_env_t.get((env, t + k))
        if r is None:
            break
        ret += gamma**k * r[2]
        m, end = k + 1, r
        if r[4]:
            break
    return ret, end[3] * gamma ** (m - 1), end[5]


@settings(max_examples=20, deadline=None)
@given(st.integers(1, 4), st.integers(1, 5), st.integers(0, 2**31 - 1), st.sampled_from([37, 40, 64]))
def test_n_step_targets_match_walking_each_envs_episode(num_envs, n, seed, cap):
    """Against a reference that follows each env through time: returns cut at episode ends and at the newest
    data, bootstrap discount γ^(m−1)·d, next observation of the last transition used — also across the ring's
    wrap-around (capacities that are not a multiple of num_envs included)."""
    from lfjax.learners.replay import NStepReplay

    gamma = 0.9
    if n * num_envs > cap:
        return
    buf = NStepReplay(UniformReplay(cap, 1, 1), n, num_envs, gamma)
    state = buf.init()
    rng = np.random.default_rng(seed)
    records, pos, uid = {}, 0, 0
    for t in range(int(rng.integers(1, 3 * cap // num_envs + 2))):
        reward = rng.normal(size=num_envs).astype(np.float32)
        last = rng.random(num_envs) < 0.3
        discount = np.where(last & (rng.random(num_envs) < 0.5), 0.0, 1.0).astype(np.float32)  # some time-outs
        ids = np.arange(uid, uid + num_envs, dtype=np.float32)[:, None]
        state = buf.add(state, ids, ids + 0.5, jnp.zeros(num_envs, jnp.int32), jnp.asarray(reward),
                        jnp.asarray(discount), last=jnp.asarray(last))
        for env in range(num_envs):
            records[(pos + env) % cap] = (env, t, float(reward[env]), float(discount[env]), bool(last[env]),
                                          uid + env + 0.5)
        pos, uid = (pos + num_envs) % cap, uid + num_envs
    idx = jnp.arange(int(state.size), dtype=jnp.int32)
    batch = jax.jit(buf._gather)(state, idx)
    for i in range(int(state.size)):
        ret, disc, nxt = _nstep_reference(records, i, n, num_envs, gamma)
        np.testing.assert_allclose(float(batch.reward[i]), ret, rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(float(batch.discount[i]), disc, rtol=1e-6)
        assert float(batch.next_obs[i, 0]) == nxt


def test_one_step_replay_equals_the_base_batch():
    from lfjax.learners.replay import NStepReplay

    base = PrioritizedReplay(CAP, D, F)
    one = NStepReplay(base, 1, 4, 0.99)
    s1, s0 = one.init(), base.init()
    for start in range(0, 40, 4):
        obs = jnp.arange(start, start + 4, dtype=jnp.float32)[:, None] * jnp.ones((1, D))
        args = (obs, obs[:, :F] + 0.5, jnp.arange(4), jnp.arange(4.0) + start, jnp.ones(4))
        s1, s0 = one.add(s1, *args, last=jnp.arange(4) == start % 3), base.add(s0, *args)
    k = jax.random.PRNGKey(3)
    i1, b1, w1 = one.sample(s1, k, 16, 0.5)
    i0, b0, w0 = base.sample(s0, k, 16, 0.5)
    chex.assert_trees_all_equal((i1, b1, w1), (i0, b0, w0))


def test_importance_weights_scale_each_samples_gradient():
    """dqn_loss: scaling one sample's weight by k scales its gradient contribution by k (and the weight picks
    which sample contributes)."""
    from lfjax.learners.dqn import dqn_loss
    from lfjax.learners.networks import QNetwork
    from lfjax.learners.replay import Batch

    net = QNetwork(num_actions=4, hidden=8, num_layers=1, head_hidden=8)
    k = jax.random.split(jax.random.PRNGKey(0), 4)
    params, target = net.init(k[0], jnp.zeros((1, D))), net.init(k[1], jnp.zeros((1, D)))
    batch = Batch(obs=jax.random.normal(k[2], (3, D)), action=jnp.array([0, 2, 3]), reward=jnp.array([0.3, -0.2, 0.1]),
                  discount=jnp.array([1.0, 0.0, 1.0]), next_obs=jax.random.normal(k[3], (3, D)))
    grad = jax.jit(jax.grad(lambda p, w: dqn_loss(p, target, batch, w, net.apply, 0.9, True, 1.0)[0]))
    flat = lambda g: np.concatenate([np.ravel(x) for x in jax.tree_util.tree_leaves(g)])  # noqa: E731
    g = [flat(grad(params, jnp.eye(3)[i])) for i in range(3)]
    assert all(np.linalg.norm(x) > 1e-4 for x in g)
    assert np.linalg.norm(g[0] - g[1]) > 1e-4  # one-hot weights select different samples
    np.testing.assert_allclose(flat(grad(params, 3.0 * jnp.eye(3)[1])), 3.0 * g[1], rtol=1e-4, atol=1e-7)
    np.testing.assert_allclose(flat(grad(params, jnp.array([2.0, 0.0, 0.5]))), 2.0 * g[0] + 0.5 * g[2], rtol=1e-4, atol=1e-6)


def test_update_priorities_writes_exactly_the_sampled_slots():
    buf = PrioritizedReplay(CAP, D, F)
    state = _add(buf, buf.init(), 40, 0)
    rng = np.random.default_rng(0)
    state = buf.update_priorities(state, jnp.arange(40), jnp.asarray(rng.exponential(size=40), jnp.float32))
    idx, _, _ = buf.sample(state, jax.random.PRNGKey(2), 8, 0.4)
    idx = np.asarray(idx)
    assert len(set(idx.tolist())) == 8  # distinct, so every write is observable
    td = np.array([0.0, -0.5, 1.0, 2.5, -3.0, 0.1, 7.0, -0.01], np.float32)
    new = buf.update_priorities(state, jnp.asarray(idx), jnp.asarray(td))
    before, after = np.asarray(state.priority), np.asarray(new.priority)
    changed = np.flatnonzero(before != after)
    assert set(changed.tolist()) <= set(idx.tolist())
    keep = np.setdiff1d(np.arange(CAP), idx)
    np.testing.assert_array_equal(after[keep], before[keep])  # every other slot untouched, unfilled ones at 0
    np.testing.assert_allclose(after[idx], (np.abs(td) + 1e-6) ** 0.6, rtol=1e-6)
    np.testing.assert_allclose(float(new.max_priority), max(float(state.max_priority), (7.0 + 1e-6) ** 0.6), rtol=1e-6)


def test_per_importance_weights_are_n_p_to_the_minus_beta_over_the_batch_max():
    """A hand-made buffer (N = 50 filled slots of 64, known priorities): w_i = (N·P(i))^−β / max_batch."""
    n, beta = 50, 0.7
    buf = PrioritizedReplay(CAP, D, F)
    prio = np.zeros(CAP, np.float32)
    prio[:n] = np.linspace(0.05, 3.0, n, dtype=np.float32)[np.random.default_rng(1).permutation(n)]
    state = buf.init().replace(priority=jnp.asarray(prio), size=jnp.int32(n), insert_pos=jnp.int32(n))
    idx, _, w = buf.sample(state, jax.random.PRNGKey(5), 16, jnp.float32(beta))
    idx, w = np.asarray(idx), np.asarray(w)
    assert (idx < n).all()
    p = prio.astype(np.float64) / prio.sum()
    raw = (n * p[idx]) ** -beta
    np.testing.assert_allclose(w, raw / raw.max(), rtol=1e-5)
    assert w.min() < 0.5  # the batch spans priorities far enough apart for the test to see the weights
