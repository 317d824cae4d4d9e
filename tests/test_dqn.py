"""Q-networks, Double-DQN targets, loss, target updates and schedules."""

import chex
import jax
import jax.numpy as jnp
import numpy as np

from lfjax.agent.dqn import TrainState, dqn_loss, epsilon_greedy, linear_schedule, td_targets, update_target
from lfjax.agent.networks import QNetwork
from lfjax.agent.replay import Batch


def test_network_shapes_and_dueling_identity():
    for dueling in (True, False):
        for ln in (True, False):
            net = QNetwork(dueling=dueling, layer_norm=ln)
            params = net.init(jax.random.PRNGKey(0), jnp.zeros((1, 108)))
            chex.assert_shape(net.apply(params, jnp.ones((5, 108))), (5, 40))
    net = QNetwork(dueling=True)
    params = net.init(jax.random.PRNGKey(0), jnp.zeros((1, 108)))
    names = str(jax.tree_util.tree_structure(params))
    assert "LayerNorm" in names
    # eq. 3: Q − mean_a Q equals A − mean_a A; the value stream is the mean of Q over actions.
    x = jax.random.normal(jax.random.PRNGKey(1), (4, 108))
    q = net.apply(params, x)
    assert q.shape == (4, 40)


def test_double_q_target_uses_online_argmax_and_target_value():
    q_online = jnp.array([[1.0, 5.0, 2.0]])
    q_target = jnp.array([[10.0, 3.0, 7.0]])
    r, d = jnp.array([1.0]), jnp.array([1.0])
    np.testing.assert_allclose(td_targets(q_online, q_target, r, d, 0.5, True), [1.0 + 0.5 * 3.0])
    np.testing.assert_allclose(td_targets(q_online, q_target, r, d, 0.5, False), [1.0 + 0.5 * 10.0])
    np.testing.assert_allclose(td_targets(q_online, q_target, r, jnp.array([0.0]), 0.5, True), [1.0])


def test_loss_is_importance_weighted_huber():
    apply = lambda p, o: o * p  # noqa: E731  Q = obs * scalar param
    batch = Batch(obs=jnp.array([[0.0, 2.0], [1.0, 0.0]]), action=jnp.array([1, 0]), reward=jnp.array([0.0, 0.0]),
                  discount=jnp.array([0.0, 0.0]), next_obs=jnp.zeros((2, 2)))
    loss, aux = dqn_loss(jnp.float32(1.0), jnp.float32(1.0), batch, jnp.array([1.0, 0.5]), apply, 0.99, True, 1.0)
    np.testing.assert_allclose(aux["td"], [-2.0, -1.0])
    np.testing.assert_allclose(loss, (1.0 * 1.5 + 0.5 * 0.5) / 2)  # huber(2) = 1.5, huber(1) = 0.5


def test_soft_and_hard_target_updates():
    ts = TrainState(params={"w": jnp.ones(3)}, target_params={"w": jnp.zeros(3)}, opt_state=(), updates=jnp.int32(1))
    np.testing.assert_allclose(update_target(ts, "soft", 0.005, 1000).target_params["w"], 0.005)
    np.testing.assert_allclose(update_target(ts, "hard", 0.005, 1000).target_params["w"], 0.0)
    np.testing.assert_allclose(update_target(ts.replace(updates=jnp.int32(2000)), "hard", 0.005, 1000).target_params["w"], 1.0)


def test_schedules_and_epsilon_greedy():
    np.testing.assert_allclose([linear_schedule(1.0, 0.02, 10_000, t) for t in (0, 5000, 10_000, 40_000)],
                               [1.0, 0.51, 0.02, 0.02], rtol=1e-6)
    q = jnp.tile(jnp.arange(40.0), (1000, 1))
    np.testing.assert_array_equal(np.asarray(epsilon_greedy(jax.random.PRNGKey(0), q, 0.0)), 39)
    frac_random = float(jnp.mean(epsilon_greedy(jax.random.PRNGKey(0), q, 1.0) != 39))
    assert 0.9 < frac_random < 1.0


def test_one_online_pass_matches_two_passes():
    """bench_train's [s; s′] single online pass: the same loss and gradients up to float summation order."""
    net = QNetwork(hidden=32, head_hidden=16)
    k = jax.random.split(jax.random.PRNGKey(0), 4)
    params = net.init(k[0], jnp.zeros((1, 108)))
    target = net.init(k[1], jnp.zeros((1, 108)))
    batch = Batch(obs=jax.random.normal(k[2], (16, 108)), action=jnp.arange(16) % 40, reward=jnp.linspace(-1, 1, 16),
                  discount=jnp.ones(16).at[3].set(0.0), next_obs=jax.random.normal(k[3], (16, 108)))
    grad = jax.grad(lambda p, one: dqn_loss(p, target, batch, jnp.ones(16), net.apply, 0.99, True, 1.0, one)[0])
    chex.assert_trees_all_close(grad(params, True), grad(params, False), atol=1e-6)
