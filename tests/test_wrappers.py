"""FrameStack, AutoReset and VmapEnv."""

import chex
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lfjax.env import AutoReset, EnvConfig, FrameStack, GeometryDistribution, LeaderFollowerEnv, VmapEnv, eval_params
from lfjax.env.wrappers import EPISODE_METRICS, EpisodeStats, formation_log, make_training_env

KEY = jax.random.PRNGKey(0)
HARD = eval_params("hard")
DIST = GeometryDistribution(HARD, 0.5)
ACTS = [36, 39, 28, 0, 35, 36]


def _states(env, params, actions):
    s = jax.jit(env.reset)(KEY, params)
    step = jax.jit(env.step)
    out = [s]
    for i, a in enumerate(actions):
        s = step(jax.random.PRNGKey(i + 1), s, jnp.int32(a), params)
        out.append(s)
    return out


# ---------------------------------------------------------------- FrameStack
@pytest.mark.parametrize("n", [1, 3, 4])
def test_frame_stack_newest_first(n):
    bare = _states(LeaderFollowerEnv(), HARD, ACTS)
    stacked = _states(FrameStack(LeaderFollowerEnv(), n), HARD, ACTS)
    assert FrameStack(LeaderFollowerEnv(), n).obs_dim == 36 * n
    frames = [np.asarray(s.obs) for s in bare]
    for t, s in enumerate(stacked):
        assert s.obs.shape == (36 * n,)
        # slot j holds the frame from j steps ago; before the episode start, copies of the first frame.
        expected = np.concatenate([frames[max(t - j, 0)] for j in range(n)])
        np.testing.assert_allclose(np.asarray(s.obs), expected, atol=1e-6)
        np.testing.assert_allclose(np.asarray(s.frames), expected.reshape(n, 36), atol=1e-6)
        np.testing.assert_allclose(float(s.reward), float(bare[t].reward), atol=1e-6)
    chex.assert_trees_all_close(stacked[-1].inner, bare[-1], atol=1e-6)


def test_frame_stack_reset_holds_copies():
    s = jax.jit(FrameStack(LeaderFollowerEnv(), 3).reset)(KEY, HARD)
    f = np.asarray(s.obs).reshape(3, 36)
    np.testing.assert_array_equal(f[0], f[1])
    np.testing.assert_array_equal(f[0], f[2])


@pytest.mark.parametrize("n", [0, -1, 2.0])
def test_frame_stack_rejects(n):
    with pytest.raises(ValueError, match="frame_stack"):
        FrameStack(LeaderFollowerEnv(), n)


def test_wrapper_forwards_attributes():
    env = VmapEnv(FrameStack(AutoReset(LeaderFollowerEnv()), 3), 4)
    assert env.num_actions == 40 and env.obs_dim == 108 and env.num_frames == 3
    assert env.config == EnvConfig()


# ---------------------------------------------------------------- AutoReset
CFG = EnvConfig(max_steps=3)  # time out after three steps, so episodes end fast


def test_auto_reset_restarts_with_a_fresh_geometry():
    inner = LeaderFollowerEnv(CFG)
    env = AutoReset(inner)
    s = jax.jit(env.reset)(KEY, DIST)
    step, bare_step, sample = jax.jit(env.step), jax.jit(inner.step), jax.jit(DIST.sample)
    geo0 = s.params
    chex.assert_trees_all_close(geo0, sample(KEY))
    for t in range(3):
        k = jax.random.PRNGKey(10 + t)
        prev = s
        s = step(k, s, jnp.int32(36), DIST)
        bare = bare_step(k, prev.env_state, jnp.int32(36), prev.params)
        # reward / flags / info describe the transition that just happened ...
        np.testing.assert_allclose(float(s.reward), float(bare.reward), atol=1e-6)
        assert bool(s.truncated) == bool(bare.truncated) == (t == 2)
        np.testing.assert_allclose(np.asarray(s.info["final_obs"]), np.asarray(bare.obs), atol=1e-6)
        if t < 2:
            chex.assert_trees_all_close(s.env_state, bare, atol=1e-6)
            chex.assert_trees_all_close(s.params, geo0)
    # ... and after the time-out the obs is the first obs of the next episode, with a new geometry.
    assert int(s.info["outcome"]) == 5  # timeout
    new_params = sample(jax.random.PRNGKey(12))
    fresh = jax.jit(inner.reset)(jax.random.PRNGKey(12), new_params)
    chex.assert_trees_all_close(s.params, new_params)
    np.testing.assert_allclose(np.asarray(s.obs), np.asarray(fresh.obs), atol=1e-6)
    chex.assert_trees_all_close(s.env_state, fresh, atol=1e-6)
    assert int(s.env_state.step_count) == 0
    assert not np.allclose(np.asarray(s.obs), np.asarray(s.info["final_obs"]))


def test_auto_reset_after_collision():
    # A start 0.2 m from the bottom wall for the follower: the very first step collides and restarts.
    dist = GeometryDistribution(HARD.replace(start_y=1.1), 0.0)
    env = AutoReset(LeaderFollowerEnv())
    s = jax.jit(env.reset)(KEY, dist)
    s = jax.jit(env.step)(KEY, s, jnp.int32(4), dist)
    assert bool(s.terminated) and int(s.info["outcome"]) == 3  # collision_follower
    np.testing.assert_allclose(float(s.reward), float(s.info["r_terminal"]) + sum(
        float(s.info[k]) for k in ("r_prog", "r_orient", "r_vel", "r_check", "r_smooth", "r_lidar", "r_safety")),
        atol=1e-5)
    assert int(s.env_state.step_count) == 0 and not bool(s.env_state.terminated)


def test_frame_stack_over_auto_reset():
    inner = LeaderFollowerEnv(CFG)
    env = FrameStack(AutoReset(inner), 3)
    s = jax.jit(env.reset)(KEY, DIST)
    np.testing.assert_allclose(np.asarray(s.info["final_obs"]), np.asarray(s.obs))
    step = jax.jit(env.step)
    history = [np.asarray(s.obs).reshape(3, 36)]
    for t in range(3):
        prev = s
        s = step(jax.random.PRNGKey(20 + t), s, jnp.int32(39), DIST)
        history.append(np.asarray(s.obs).reshape(3, 36))
    assert bool(s.truncated)
    # final_obs = [terminal frame, the frames before it]; obs = copies of the new episode's first frame.
    final = np.asarray(s.info["final_obs"]).reshape(3, 36)
    bare = jax.jit(inner.step)(jax.random.PRNGKey(22), prev.inner.env_state, jnp.int32(39), prev.inner.params)
    np.testing.assert_allclose(final[0], np.asarray(bare.obs), atol=1e-6)
    np.testing.assert_allclose(final[1:], history[2][:2], atol=1e-6)
    new = np.asarray(s.obs).reshape(3, 36)
    np.testing.assert_allclose(new, np.tile(np.asarray(s.inner.env_state.obs)[None], (3, 1)), atol=1e-6)
    # Before the end, final_obs is just the current stack.
    mid = step(jax.random.PRNGKey(30), s, jnp.int32(39), DIST)
    np.testing.assert_allclose(np.asarray(mid.info["final_obs"]), np.asarray(mid.obs), atol=1e-6)


# ---------------------------------------------------------------- VmapEnv
def test_vmap_env_shapes_and_independent_keys():
    b = 5
    env = make_training_env(EnvConfig(), frame_stack=3, num_envs=b)
    assert isinstance(env, EpisodeStats) and isinstance(env.env, VmapEnv)
    assert isinstance(env.env.env, FrameStack) and isinstance(env.env.env.env, AutoReset)
    s = jax.jit(env.reset)(KEY, DIST)
    chex.assert_shape(s.obs, (b, 108))
    chex.assert_shape(s.info["final_obs"], (b, 108))
    s = jax.jit(env.step)(KEY, s, jnp.arange(b), DIST)
    chex.assert_shape(s.obs, (b, 108))
    chex.assert_shape([s.reward, s.terminated, s.truncated, s.info["outcome"]], (b,))
    chex.assert_shape(s.inner.inner.params.wall_y, (b,))
    assert len(np.unique(np.asarray(s.inner.inner.params.gap_x))) == b  # one key per env


def test_vmap_env_batched_params():
    b = 3
    params = jax.vmap(DIST.sample)(jax.random.split(KEY, b))
    env = VmapEnv(LeaderFollowerEnv(), b, batched_params=True)
    s0 = jax.jit(env.reset)(KEY, params)
    s = jax.jit(env.step)(KEY, s0, jnp.zeros((b,), jnp.int32), params)
    chex.assert_shape(s.obs, (b, 36))
    one = jax.jit(LeaderFollowerEnv().reset)(KEY, jax.tree_util.tree_map(lambda x: x[1], params))
    chex.assert_trees_all_close(jax.tree_util.tree_map(lambda x: x[1], s0), one, atol=1e-6)


@pytest.mark.parametrize("b", [0, -2, 1.5])
def test_vmap_env_rejects(b):
    with pytest.raises(ValueError, match="num_envs"):
        VmapEnv(LeaderFollowerEnv(), b)


# ---------------------------------------------------------------- EpisodeStats
def test_episode_stats_counts_returns_and_the_success_ring():
    """Short time-outs end episodes at known steps; the counts, returns, lengths and ring follow them."""
    b, w, t_max = 3, 4, 3
    env = make_training_env(EnvConfig(max_steps=t_max), frame_stack=1, num_envs=b, window=w)
    s = jax.jit(env.reset)(KEY, DIST)
    step = jax.jit(env.step)
    rewards, sums = [], []
    for i in range(2 * t_max):
        s = step(jax.random.PRNGKey(i), s, jnp.zeros((b,), jnp.int32), DIST)
        rewards.append(np.asarray(s.reward))
        sums.append(jax.device_get(s.step_sums))
    assert set(sums[0]) == {*EPISODE_METRICS, "spacing_sq"}
    outcome_done = [x["episodes_done"] for x in sums]
    assert outcome_done == [0, 0, b, 0, 0, b] and int(s.episodes) == 2 * b  # every env times out at step 3
    assert [x["timeouts"] for x in sums] == outcome_done and all(x["successes"] == 0 for x in sums)
    np.testing.assert_allclose(sums[2]["return_sum"], np.sum(rewards[:3]), rtol=1e-5)
    np.testing.assert_allclose(sums[5]["return_sum"], np.sum(rewards[3:]), rtol=1e-5)
    assert sums[2]["length_sum"] == b * t_max and np.all(np.asarray(s.ep_length) == 0)
    # the ring holds the last w = 4 of the 6 episodes: env returns of episode 2 (slots 3, 0, 1 → wrap) ...
    ring = np.asarray(s.recent_return)
    second = np.sum(rewards[3:], axis=0)  # [b] returns of each env's second episode
    np.testing.assert_allclose(sorted(ring[[3, 0, 1]]), sorted(second), rtol=1e-5)
    np.testing.assert_allclose(ring[2], np.sum(rewards[:3], axis=0)[2], rtol=1e-5)  # ... and one of episode 1
    m = env.window_metrics(s)
    np.testing.assert_allclose(float(m["return_window"]), ring.mean(), rtol=1e-5)
    assert float(m["success_window"]) == 0.0


def test_episode_stats_sums_each_followers_squared_spacing_error():
    b = 4
    env = make_training_env(EnvConfig(num_followers=3), frame_stack=1, num_envs=b, window=4)
    s = jax.jit(env.reset)(KEY, DIST)
    step = jax.jit(env.step)
    for i in range(6):  # turning in place opens spacing errors down the chain
        s = step(jax.random.PRNGKey(i), s, jnp.full((b,), 39, jnp.int32), DIST)
        e = np.asarray(s.info["spacing_error"])  # [B, 3]
        assert np.asarray(s.step_sums["spacing_sq"]).shape == (3,)
        np.testing.assert_allclose(np.asarray(s.step_sums["spacing_sq"]), np.sum(e * e, 0), rtol=1e-6)
    assert np.all(e[:, 0] > 0)


def test_formation_log_is_the_rms_per_follower_and_the_largest_gain():
    sq = jnp.asarray([[4.0, 1.0, 8.0], [12.0, 3.0, 24.0]])  # [T=2, N=3] Σ_envs e² per step
    m = formation_log(sq, jnp.int32(4))  # 4 env steps: rms = sqrt([16, 4, 32] / 4) = [2, 1, 2√2]
    np.testing.assert_allclose(np.asarray(m["spacing_rmse"]), [2.0, 1.0, 2 * np.sqrt(2)], rtol=1e-6)
    np.testing.assert_allclose(float(m["string_gain_max"]), 2 * np.sqrt(2), rtol=1e-6)
    assert set(formation_log(sq[:, :1], jnp.int32(4))) == {"spacing_rmse"}  # one follower: no gain
