"""The leader–predecessor cooperative follower law `cacc` (world.md §17): two links per follower, the leader's
speed as feed-forward, and a gap law on the predecessor that slows a follower along its curve."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lfjax.env import chain
from lfjax.env import follower as fol
from lfjax.env import geometry as geo
from lfjax.env.config import EnvConfig
from lfjax.env.env import LeaderFollowerEnv

GAINS = dict(dt=0.1, k_vp=0.8, k_vd=0.1, k_wp=1.4, k_wd=0.1, v_max=0.45, omega_max=1.0, k_ff=1.0, k_gap=1.0,
             min_gap=0.7)


def _command(errors, predecessor, leader_speed=0.3, predecessor_speed=0.0, pose=(0.0, 0.0, 0.0)):
    e = jnp.asarray(errors, jnp.float32)
    return fol.cacc_command(e, e, jnp.asarray(pose, jnp.float32), jnp.float32(leader_speed),
                            jnp.asarray(predecessor, jnp.float32), jnp.float32(predecessor_speed), **GAINS)


def test_far_from_its_predecessor_the_law_is_eq_4_plus_the_leader_s_speed():
    v, omega = _command([0.1, 0.0, 0.0], [5.0, 0.0, 0.0])
    assert np.isclose(v, 0.8 * 0.1 + 0.3) and omega == 0.0
    e = [0.5 * np.cos(np.pi / 3), 0.5 * np.sin(np.pi / 3), np.pi / 3]  # 0.5 m away, 60° off
    v, _ = _command(e, [5.0, 0.0, 0.0], leader_speed=0.1)  # the feed-forward counts along the bearing
    assert np.isclose(v, 0.8 * 0.25 + 0.1 * 0.5, atol=1e-6)


def test_no_faster_than_the_arc_to_the_target_allows():
    """A target 0.1 m away, 60° off: the arc there has curvature 2·sin 60° / 0.1 m, so at ω_max = 1 rad/s
    the follower may drive 0.1 / (2·0.866) = 0.058 m/s, however fast eq. 4 and the leader ask."""
    e = [0.1 * np.cos(np.pi / 3), 0.1 * np.sin(np.pi / 3), np.pi / 3]
    v, _ = _command(e, [5.0, 0.0, 0.0])
    assert np.isclose(v, 0.1 / (2 * np.sin(np.pi / 3)), atol=1e-6)


def test_the_gap_law_stops_a_follower_behind_a_standing_predecessor():
    v, omega = _command([0.5, 0.1, 0.2], [0.6, 0.0, 0.0])  # 0.6 m ahead, inside the 0.7 m gap
    assert v == 0.0 and omega == 0.0
    v, omega = _command([0.5, 0.1, 0.2], [0.8, 0.0, 0.0])  # capped at 1·(0.8 − 0.7) = 0.1 m/s on its curve
    v_free, omega_free = _command([0.5, 0.1, 0.2], [5.0, 0.0, 0.0])
    assert np.isclose(v, 0.1, atol=1e-6) and np.isclose(omega / v, omega_free / v_free, rtol=1e-5)
    v, _ = _command([0.5, 0.1, 0.2], [0.8, 0.0, 0.0], predecessor_speed=0.2)  # a moving predecessor: + its speed
    assert np.isclose(v, 0.3, atol=1e-6)


def test_a_predecessor_behind_does_not_cap():
    v, _ = _command([0.1, 0.0, 0.0], [-0.6, 0.0, 0.0])
    assert np.isclose(v, 0.8 * 0.1 + 0.3)


@pytest.mark.parametrize("topology", ["leader", "predecessor"])
def test_each_follower_hears_the_leader_and_its_predecessor(topology):
    """Over a lossless channel of fixed delay τ, link i carries the leader and link N + i robot i − 1, τ
    steps late; the targets come from the topology's link."""
    n, tau = 3, 4
    cfg = EnvConfig(num_followers=n, follower_topology=topology, follower_law="cacc")
    env, params = LeaderFollowerEnv(cfg), geo.fixed_geometry()
    assert chain.num_links(cfg) == 2 * n
    key = jax.random.PRNGKey(0)
    actions = jnp.asarray(np.random.default_rng(1).integers(0, 40, 60), jnp.int32)

    def one(s, a):
        s1 = env.step(key, s, a, params)
        return s1, s1

    s0 = env.reset(key, params)
    _, states = jax.jit(lambda s: jax.lax.scan(one, s, actions))(s0)
    robots = np.concatenate([np.asarray(states.leader)[:, None], np.asarray(states.follower)], 1)  # [T, N + 1, 3]
    received = np.asarray(states.received)  # [T, 2N, 3]
    for t in range(tau + 1, 60):  # after step t + 1 the link holds what was sent at step t + 1 − τ: s_{t − τ}
        assert np.allclose(received[t, :n], robots[t - tau - 1, 0], atol=1e-6)
        assert np.allclose(received[t, n:], robots[t - tau - 1, :n], atol=1e-6)
    assert env.follower_targets(jax.tree_util.tree_map(lambda x: x[-1], states)).shape == (n, 2)


def _final_gaps(law: str) -> np.ndarray:
    """Each link's gap [N] after the leader drives 2.5 s at full speed and stands still for 10 s."""
    cfg = EnvConfig(num_followers=4, follower_topology="leader", follower_law=law, d_des=0.55)
    env, params = LeaderFollowerEnv(cfg), geo.fixed_geometry()
    key = jax.random.PRNGKey(0)
    fast = jnp.argmax(env.actions[:, 0] - jnp.abs(env.actions[:, 1]))  # full speed, straightest
    stop = jnp.argmin(env.actions[:, 0] + jnp.abs(env.actions[:, 1]))  # standing still
    actions = jnp.concatenate([jnp.full((25,), fast), jnp.full((100,), stop)]).astype(jnp.int32)
    step = lambda s, a: (env.step(key, s, a, params),) * 2  # noqa: E731
    _, states = jax.jit(lambda s: jax.lax.scan(step, s, actions))(env.reset(key, params))
    robots = np.concatenate([np.asarray(states.leader)[:, None, :2], np.asarray(states.follower)[..., :2]], 1)
    return np.linalg.norm(robots[-1, 1:] - robots[-1, :-1], axis=-1)


def test_the_gap_law_holds_a_wider_gap_than_the_path_asks():
    """d_des 0.55 m: the paper's law closes each link to about d_des behind a leader that stops; `cacc` keeps
    every robot about cacc_min_gap (0.7 m) behind the one ahead."""
    pd, cacc = _final_gaps("pd"), _final_gaps("cacc")
    assert pd.min() < 0.6 and cacc.min() > 0.66, (pd, cacc)
