"""Q-networks, Double-DQN targets, loss, target updates and schedules."""

import chex
import jax
import jax.numpy as jnp
import numpy as np

from lfjax.learners.base import epsilon_greedy, linear_schedule
from lfjax.learners.dqn import TrainState, dqn_loss, td_targets, update_target
from lfjax.learners.networks import QNetwork
from lfjax.learners.replay import Batch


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
    q, state = net.apply(params, x, capture_intermediates=True, mutable=["intermediates"])
    assert q.shape == (4, 40)
    value, adv = _dueling_streams(state["intermediates"])
    np.testing.assert_allclose(np.asarray(q - q.mean(-1, keepdims=True)), np.asarray(adv - adv.mean(-1, keepdims=True)),
                               atol=1e-5)
    np.testing.assert_allclose(np.asarray(q.mean(-1)), np.asarray(value[:, 0]), atol=1e-5)  # V = mean_a Q
    assert float(jnp.std(adv.mean(-1))) > 1e-3  # mean_a A varies over the batch: V = mean_a Q is not V = mean_a (V + A)


def _dueling_streams(intermediates: dict) -> tuple[jax.Array, jax.Array]:
    """The value (1 output) and advantage (40 outputs) head outputs among the captured Dense layers."""
    dense = {k: v["__call__"][0] for k, v in intermediates.items() if k.startswith("Dense_")}
    (value,) = [y for y in dense.values() if y.shape[-1] == 1]
    (adv,) = [y for y in dense.values() if y.shape[-1] == 40]
    return value, adv


def test_double_q_target_uses_online_argmax_and_target_value():
    q_online = jnp.array([[1.0, 5.0, 2.0]])
    q_target = jnp.array([[10.0, 3.0, 7.0]])
    r, d = jnp.array([1.0]), jnp.array([1.0])
    np.testing.assert_allclose(td_targets(q_online, q_target, r, d, 0.5, True), [1.0 + 0.5 * 3.0])
    np.testing.assert_allclose(td_targets(q_online, q_target, r, d, 0.5, False), [1.0 + 0.5 * 10.0])
    np.testing.assert_allclose(td_targets(q_online, q_target, r, jnp.array([0.0]), 0.5, True), [1.0])


def test_double_and_vanilla_targets_on_a_batch_match_a_hand_computation():
    """Several rows, γ = 0.9, discounts 1 and 0 mixed; the online and target argmaxes differ in every row."""
    q_online = jnp.array([[1.0, 5.0, 2.0], [0.0, -1.0, 3.0], [4.0, 2.0, 1.0], [-2.0, -3.0, -1.0]])
    q_target = jnp.array([[10.0, 3.0, 7.0], [2.0, 8.0, -4.0], [0.5, 6.0, 9.0], [1.0, 5.0, 0.0]])
    r = jnp.array([1.0, -0.5, 2.0, 0.25])
    d = jnp.array([1.0, 0.0, 1.0, 1.0])
    # Double-Q: a* = argmax online = [1, 2, 0, 2], evaluated by the target net: [3, -4, 0.5, 0].
    double = [1.0 + 0.9 * 3.0, -0.5, 2.0 + 0.9 * 0.5, 0.25 + 0.9 * 0.0]
    # vanilla: max over the target net = [10, 8, 9, 5].
    vanilla = [1.0 + 0.9 * 10.0, -0.5, 2.0 + 0.9 * 9.0, 0.25 + 0.9 * 5.0]
    np.testing.assert_allclose(td_targets(q_online, q_target, r, d, 0.9, True), double, rtol=1e-6)
    np.testing.assert_allclose(td_targets(q_online, q_target, r, d, 0.9, False), vanilla, rtol=1e-6)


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
