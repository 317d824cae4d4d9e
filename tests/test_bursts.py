"""Bursty packet loss (world.md §17): the Gilbert–Elliott chain per link keeps the loss rate and gives runs of
the asked mean length; with burst_length 0 (or bursts off) the channel is the independent one, bit for bit."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lfjax.config import load_config
from lfjax.env import follower as fol
from lfjax.env import geometry as geo
from lfjax.env.config import EnvConfig
from lfjax.env.env import LeaderFollowerEnv
from lfjax.env.follower import NEVER
from lfjax.env.params import EnvParams, as_arrays


def _chain(p: float, length: float, steps: int = 40_000, links: int = 64) -> np.ndarray:
    """Lost flags [steps, links] of the chain started from its stationary law."""
    key = jax.random.PRNGKey(3)
    bad0 = fol.burst_start(key, links, jnp.float32(p))

    def one(bad, k):
        bad = fol.burst_step(k, bad, jnp.float32(p), jnp.float32(length))
        return bad, bad

    _, lost = jax.jit(lambda b: jax.lax.scan(one, b, jax.random.split(key, steps)))(bad0)
    return np.asarray(lost)


def _run_lengths(lost: np.ndarray) -> np.ndarray:
    runs = []
    for col in lost.T:
        edges = np.diff(np.concatenate([[0], col.astype(np.int8), [0]]))
        runs += list(np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1))
    return np.asarray(runs)


@pytest.mark.parametrize("p, length", [(0.3, 5.0), (0.1, 2.0), (0.3, 1.0)])
def test_the_chain_keeps_the_loss_rate_and_the_mean_burst(p, length):
    lost = _chain(p, length)
    assert abs(lost.mean() - p) < 0.01
    assert abs(_run_lengths(lost).mean() - length) < 0.05 * length


def test_independent_losses_have_shorter_runs_than_bursts():
    """At 30% loss, independent losses run 1 / (1 − p) ≈ 1.43 messages on average; bursts of 5 run 5."""
    lost = _chain(0.3, 5.0)
    key = jax.random.PRNGKey(4)
    iid = np.asarray(jax.random.uniform(key, lost.shape) < 0.3)
    assert abs(_run_lengths(iid).mean() - 1 / 0.7) < 0.05 and _run_lengths(lost).mean() > 4.5


def _rollout(cfg: EnvConfig, params: EnvParams, steps: int = 120):
    env = LeaderFollowerEnv(cfg)
    actions = jnp.asarray(np.random.default_rng(0).integers(0, 40, steps), jnp.int32)
    key = jax.random.PRNGKey(9)

    def run(params):
        s0 = env.reset(key, params)

        def one(s, x):
            t, a = x
            s1 = env.step(jax.random.fold_in(key, t), s, a, params)
            return s1, (s1, s.delay_head)

        return jax.lax.scan(one, s0, (jnp.arange(steps), actions))[1]

    return jax.jit(run)(as_arrays(params))


def test_burst_length_zero_is_the_independent_channel_bit_for_bit():
    params = geo.fixed_geometry(delay_min=1, packet_loss=0.3)
    off, _ = _rollout(EnvConfig(num_followers=3, follower_topology="leader"), params)
    on, _ = _rollout(EnvConfig(num_followers=3, follower_topology="leader", bursts=True), params)
    assert off.link_bad is None and on.link_bad is not None
    for name in ("leader", "follower", "received", "received_step", "delay_arrival", "obs", "reward"):
        assert np.array_equal(getattr(off, name), getattr(on, name)), name


def test_the_env_loses_exactly_the_messages_sent_in_the_bad_state():
    params = geo.fixed_geometry(delay_min=1, packet_loss=0.3, burst_length=5.0)
    states, head = _rollout(EnvConfig(num_followers=2, bursts=True), params, steps=300)
    written = np.take_along_axis(np.asarray(states.delay_arrival), np.asarray(head)[:, None, None], 2)[..., 0]
    assert np.array_equal(written == NEVER, np.asarray(states.link_bad))  # [T, N]
    assert 0.2 < np.asarray(states.link_bad).mean() < 0.4 and _run_lengths(np.asarray(states.link_bad)).mean() > 3


@pytest.mark.parametrize("kwargs, says", [
    ({"burst_length": 0.5}, r"EnvParams.burst_length must be in \[1, 100\]"),
    ({"burst_length": 1.0, "packet_loss": 0.6}, r"burst_length must be ≥ packet_loss / \(1 − packet_loss\) = 1.5"),
])
def test_bad_burst_lengths_are_refused(kwargs, says):
    with pytest.raises(ValueError, match=says):
        geo.fixed_geometry(**kwargs)


def test_a_training_channel_with_bursts_needs_the_chain_compiled():
    over = {"channel": {"randomise": True, "packet_loss": [0.0, 0.3], "burst_length": [1.0, 8.0]}}
    with pytest.raises(ValueError, match=r"channel.burst_length must be \(0, 0\) unless env.bursts is true"):
        load_config("pqn_platoon", over)
    cfg = load_config("pqn_platoon", {**over, "env": {"bursts": True}})
    params = cfg.channel.distribution(cfg.env.tau_delay).apply(jax.random.PRNGKey(0), geo.fixed_geometry())
    assert 1.0 <= float(params.burst_length) <= 8.0
    with pytest.raises(ValueError, match="ChannelDistribution.burst_length"):
        geo.ChannelDistribution.make(packet_loss=(0.0, 0.6), burst_length=(1.0, 2.0))


def test_the_platoon_grid_has_a_burst_axis():
    from lfjax.baselines import WaypointController
    from lfjax.evaluation.platoon import platoon_grid

    rows = platoon_grid({"waypoint": WaypointController()}, geometries=("hard",), num_followers=(2,),
                        packet_losses=(0.0, 0.3), topologies=("leader",), success_modes=("platoon",),
                        num_episodes=4, burst_lengths=(0.0, 5.0))
    assert [(r["packet_loss"], r["burst_length"]) for r in rows] == [(0.0, 0.0), (0.3, 0.0), (0.3, 5.0)]


# ------------------------------------------------------------------ the graceful-degradation follower law


def test_pd_predict_is_the_paper_s_law_while_nothing_is_lost():
    params = geo.fixed_geometry(delay_min=2, delay_max=4)  # jitter, no loss
    pd, _ = _rollout(EnvConfig(num_followers=3, follower_law="pd"), params)
    pr, _ = _rollout(EnvConfig(num_followers=3, follower_law="pd_predict"), params)
    for name in ("leader", "follower", "obs", "reward", "received"):
        assert np.array_equal(getattr(pd, name), getattr(pr, name)), name
    assert np.array_equal(pr.link_estimate, pr.received)


def test_dead_reckoning_moves_the_last_message_on_at_the_sender_s_speed():
    """A sender driving straight at 0.3 m/s along x whose messages stop: the estimate keeps moving."""
    dt = 0.1
    prev = jnp.array([[1.0, 2.0, 0.0]])
    received = jnp.array([[1.03, 2.0, 0.0]])  # one step later: 0.3 m/s
    est = fol.dead_reckon(received, jnp.array([10]), prev, jnp.array([9]), jnp.int32(20), jnp.int32(4), dt)
    # the message is 10 steps old, 6 beyond the largest delay: 0.6 s at 0.3 m/s = 0.18 m on
    assert np.allclose(est, [[1.03 + 0.18, 2.0, 0.0]], atol=1e-6)
    fresh = fol.dead_reckon(received, jnp.array([16]), prev, jnp.array([15]), jnp.int32(20), jnp.int32(4), dt)
    assert np.array_equal(fresh, received)


def test_a_bad_follower_law_is_refused():
    laws = r"\['auto', 'cacc', 'dcacc', 'pd', 'pd_predict'\]"
    with pytest.raises(ValueError, match=r"EnvConfig.follower_law must be one of " + laws):
        EnvConfig(follower_law="pid")
