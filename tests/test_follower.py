"""The follower: the tau_delay ring buffer and the PD law (eq. 4), alone and inside the env."""

import functools
import math

import chex
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfjax.env import EnvConfig, LeaderFollowerEnv, eval_params
from lfjax.env import follower as fol
from lfjax.env.kinematics import unicycle_step

PD = dict(dt=0.1, k_vp=0.8, k_vd=0.1, k_wp=1.4, k_wd=0.1, v_max=0.45, omega_max=1.0)


def test_init_delay_buffer():
    p = jnp.asarray([1.0, 2.0, 0.5])
    buf, head = fol.init_delay_buffer(p, 4)
    chex.assert_shape(buf, (5, 3))
    np.testing.assert_array_equal(np.asarray(buf), np.tile(np.asarray(p), (5, 1)))
    assert int(head) == 0 and head.dtype == jnp.int32
    buf0, _ = fol.init_delay_buffer(p, 0)
    chex.assert_shape(buf0, (1, 3))


@pytest.mark.parametrize("tau", [0, 1, 4, 7])
def test_push_and_read_delays_by_tau(tau):
    init = jnp.asarray([-1.0, -1.0, -1.0])
    buf, head = fol.init_delay_buffer(init, tau)
    for k in range(3 * (tau + 1) + 2):
        pose = jnp.asarray([float(k), 0.0, 0.0])
        buf, head, delayed = fol.push_and_read(buf, head, pose)
        expected = float(k - tau) if k >= tau else -1.0  # before tau pushes: the initial pose
        assert float(delayed[0]) == expected
        assert 0 <= int(head) <= tau


def test_target_errors_hand_case():
    # Leader at (1, 0) facing +x → target 0.9 behind at (0.1, 0). Follower at the origin facing +y sees it
    # straight to its right: e_x = 0, e_y = −0.1, e_θ = −π/2.
    e = np.asarray(fol.target_errors(jnp.asarray([0.0, 0.0, math.pi / 2]), jnp.asarray([1.0, 0.0, 0.0]), 0.9))
    np.testing.assert_allclose(e, [0.0, -0.1, -math.pi / 2], atol=1e-6)
    # A follower sitting on its target has zero error.
    e = np.asarray(fol.target_errors(jnp.asarray([0.1, 0.0, 0.0]), jnp.asarray([1.0, 0.0, 0.0]), 0.9))
    np.testing.assert_allclose(e[:2], [0.0, 0.0], atol=1e-6)


def test_pd_command_hand_cases():
    v, w = fol.pd_command(jnp.asarray([0.2, 0.0, 0.3]), jnp.asarray([0.1, 0.0, 0.2]), **PD)
    np.testing.assert_allclose([float(v), float(w)], [0.8 * 0.2 + 0.1 * 1.0, 1.4 * 0.3 + 0.1 * 1.0], rtol=1e-5)
    # Saturation: v ∈ [0, 0.45] (never backwards), |ω| ≤ 1.
    v, w = fol.pd_command(jnp.asarray([5.0, 0.0, 3.0]), jnp.asarray([5.0, 0.0, 3.0]), **PD)
    np.testing.assert_allclose([float(v), float(w)], [0.45, 1.0])
    v, w = fol.pd_command(jnp.asarray([-5.0, 0.0, -3.0]), jnp.asarray([-5.0, 0.0, -3.0]), **PD)
    np.testing.assert_allclose([float(v), float(w)], [0.0, -1.0])


def test_pd_heading_derivative_wraps():
    # e_θ jumping from +π−0.05 to −π+0.05 is a change of +0.1 rad, not −2π + 0.1.
    e_prev = jnp.asarray([0.0, 0.0, math.pi - 0.05])
    e = jnp.asarray([0.0, 0.0, -math.pi + 0.05])
    _, w = fol.pd_command(e, e_prev, **{**PD, "omega_max": 100.0})
    np.testing.assert_allclose(float(w), 1.4 * (-math.pi + 0.05) + 0.1 * 0.1 / 0.1, rtol=1e-4)


@settings(max_examples=30, deadline=None)
@given(e=st.lists(st.floats(-10, 10), min_size=3, max_size=3), p=st.lists(st.floats(-10, 10), min_size=3, max_size=3))
def test_pd_command_bounds(e, p):
    v, w = fol.pd_command(jnp.asarray(e, jnp.float32), jnp.asarray(p, jnp.float32), **PD)
    assert 0.0 <= float(v) <= 0.45 and -1.0 <= float(w) <= 1.0


# ---------------------------------------------------------------- inside the env
_errors = jax.jit(fol.target_errors)
_pd = jax.jit(fol.pd_command, static_argnums=(2, 3, 4, 5, 6, 7, 8))
_move = jax.jit(unicycle_step, static_argnums=(3,))
ACTIONS = jnp.asarray([39] * 6 + [33] * 5 + [28] * 4 + [0] * 3 + [36] * 6, jnp.int32)  # turns and stops


@functools.cache
def _rollout(tau):
    env = LeaderFollowerEnv(EnvConfig(tau_delay=tau))
    params = eval_params("hard")

    @jax.jit
    def run(actions):
        s0 = env.reset(jax.random.PRNGKey(0), params)

        def body(s, a):
            s = env.step(jax.random.PRNGKey(0), s, a, params)
            return s, s

        _, traj = jax.lax.scan(body, s0, actions)
        return s0, traj

    return env, run(ACTIONS)


@pytest.mark.parametrize("tau", [0, 2, 4])
def test_follower_tracks_the_leader_pose_from_tau_steps_ago(tau):
    env, (s0, traj) = _rollout(tau)
    cfg = env.config
    leaders = np.concatenate([np.asarray(s0.leader)[None], np.asarray(traj.leader)])  # poses at t = 0..T
    followers = np.concatenate([np.asarray(s0.follower)[None, 0], np.asarray(traj.follower)[:, 0]])  # N = 1
    errors = np.concatenate([np.asarray(s0.follower_errors)[None, 0], np.asarray(traj.follower_errors)[:, 0]])
    for k in range(1, len(ACTIONS) + 1):
        # Step k moves the leader from its pose at time k−1; the follower's target is the leader pose from
        # tau steps before that (the initial pose while the history is shorter).
        delayed = leaders[max(k - 1 - tau, 0)]
        e = np.asarray(_errors(jnp.asarray(followers[k - 1]), jnp.asarray(delayed), cfg.d_des))
        np.testing.assert_allclose(errors[k], e, atol=1e-5)
        v, w = _pd(jnp.asarray(e), jnp.asarray(errors[k - 1]), cfg.dt, cfg.k_vp, cfg.k_vd, cfg.k_wp,
                              cfg.k_wd, cfg.follower_v_max, cfg.follower_omega_max)
        expected = np.asarray(_move(jnp.asarray(followers[k - 1]), v, w, cfg.dt))
        np.testing.assert_allclose(followers[k], expected, atol=1e-5)
        # The ring buffer holds exactly the last tau + 1 leader poses (times k−1−tau .. k−1).
        buf = np.asarray(traj.delay_buffer[k - 1, 0])
        hist = leaders[max(k - 1 - tau, 0):k]
        for pose in hist:
            assert np.any(np.all(np.abs(buf - pose) < 1e-6, axis=-1))


def test_delay_changes_the_follower_path():
    # With a turning leader, a 4-step delay must make a difference (the test above is not vacuous).
    _, (_, traj4) = _rollout(4)
    _, (_, traj0) = _rollout(0)
    assert np.max(np.abs(np.asarray(traj4.follower) - np.asarray(traj0.follower))) > 1e-3
    chex.assert_trees_all_close(traj4.leader, traj0.leader)  # the leader does not care


def test_follower_starts_on_its_target():
    env = LeaderFollowerEnv()
    s = jax.jit(env.reset)(jax.random.PRNGKey(0), eval_params("hard"))
    np.testing.assert_allclose(np.asarray(s.follower), [[2.0, 0.8, math.pi / 2]], atol=1e-6)  # [N, 3]
    np.testing.assert_allclose(np.asarray(s.follower_errors)[0, :2], [0.0, 0.0], atol=1e-6)


@pytest.mark.parametrize("jit", [False, True])
def test_follower_on_its_target_does_not_turn_eagerly_or_under_jit(jit):
    """world.md §6: at reset the follower stands on its target, where atan2 is undefined; with the dead-band it
    holds its heading for the τ + 1 steps before the leader's motion reaches it, eagerly and compiled."""
    from lfjax.env import EnvConfig, LeaderFollowerEnv, eval_params

    env, params = LeaderFollowerEnv(EnvConfig()), eval_params("hard").replace(start_theta=0.7)
    reset, step = (jax.jit(env.reset), jax.jit(env.step)) if jit else (env.reset, env.step)
    with jax.disable_jit(not jit):
        s = reset(jax.random.PRNGKey(0), params)
        theta0 = float(s.follower[0, 2])
        for _ in range(5):  # τ + 1 = 5 steps on the initial pose
            s = step(jax.random.PRNGKey(0), s, jnp.asarray(39), params)
            assert float(s.follower[0, 2]) == theta0 and float(s.follower_errors[0, 2]) == 0.0


def test_compiled_follower_holds_still_from_fresh_start_poses():
    """Compiled reset and step from 300 fresh-geometry start poses (±0.5 m, ±30°): float32 residues of the
    start chain must not turn the follower before its delayed target moves (τ steps)."""
    from lfjax.env import EnvConfig, LeaderFollowerEnv, eval_params
    from lfjax.env.geometry import sample_geometry

    env = LeaderFollowerEnv(EnvConfig())
    keys = jax.random.split(jax.random.PRNGKey(7), 300)
    params = jax.vmap(sample_geometry, in_axes=(0, None, None))(keys, eval_params("hard"), 1.0)
    reset, step = jax.jit(jax.vmap(env.reset)), jax.jit(jax.vmap(env.step))
    s = reset(keys, params)
    theta0 = np.asarray(s.follower[:, 0, 2])
    for _ in range(env.config.tau_delay):
        s = step(keys, s, jnp.full((300,), 39), params)
    turned = np.abs(np.asarray(s.follower[:, 0, 2]) - theta0)
    assert turned.max() < 1e-6, f"{int((turned > 1e-6).sum())} of 300 followers turned, up to {turned.max():.3f} rad"


def test_dead_band_edges():
    # just outside the dead-band the law is eq. 4 again
    e = fol.target_errors(jnp.asarray([0.1 - 2e-4, 0.0, 0.0]), jnp.asarray([1.0, 0.0, 0.0]), 0.9)
    assert float(e[2]) == pytest.approx(0.0) and float(e[0]) > 0
    e = fol.target_errors(jnp.asarray([0.1, -2e-4, 0.0]), jnp.asarray([1.0, 0.0, 0.0]), 0.9)
    assert float(e[2]) == pytest.approx(math.pi / 2, abs=1e-3)
    e = fol.target_errors(jnp.asarray([0.1, -5e-5, 0.0]), jnp.asarray([1.0, 0.0, 0.0]), 0.9)
    assert float(e[2]) == 0.0
