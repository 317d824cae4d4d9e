"""The functional env: config validation, observation, jit/vmap, action clipping, outcomes, no tunnelling."""

import dataclasses
import functools
import math

import chex
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from lfjax.env import (
    OUTCOMES,
    EnvConfig,
    EnvParams,
    GeometryDistribution,
    LeaderFollowerEnv,
    RewardConfig,
    eval_params,
    geometry,
)
from lfjax.env.params import as_arrays
from lfjax.env.wrappers import AutoReset, VmapEnv

KEY = jax.random.PRNGKey(0)
HARD = eval_params("hard")
ENV = LeaderFollowerEnv()
reset = jax.jit(ENV.reset)
step = jax.jit(ENV.step)
CODE = {name: i for i, name in enumerate(OUTCOMES)}
COLLISIONS = [CODE["collision_leader"], CODE["collision_follower"], CODE["collision_robots"]]


# ---------------------------------------------------------------- config
@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(tau_delay=-1), "tau_delay"),
        (dict(tau_delay=1.5), "tau_delay"),
        (dict(num_beams=0), "num_beams"),
        (dict(fov=0.0), "fov"),
        (dict(fov=2 * math.pi + 0.01), "fov"),
        (dict(fov=-1.0), "fov"),
        (dict(action_table="fibonacci"), "action_table"),
        (dict(collision_mode="never"), "collision_mode"),
        (dict(target_mode="anywhere"), "target_mode"),
        (dict(dt=0.0), "dt"),
        (dict(dt=float("nan")), "dt"),
        (dict(max_steps=0), "max_steps"),
        (dict(max_range=-3.0), "max_range"),
        (dict(body_radius=0.0), "body_radius"),
        (dict(d_des=-0.9), "d_des"),
        (dict(k_vp=-0.8), "k_vp"),
        (dict(follower_v_max=0.0), "follower_v_max"),
    ],
)
def test_config_rejects(kwargs, field):
    with pytest.raises(ValueError, match=rf"EnvConfig\.{field}"):
        EnvConfig(**kwargs)


@pytest.mark.parametrize("field", [f.name for f in dataclasses.fields(RewardConfig)])
def test_config_rejects_negative_reward_coefficient(field):
    with pytest.raises(ValueError, match=rf"RewardConfig\.{field}"):
        EnvConfig(reward=RewardConfig(**{field: -1.0}))


def test_config_rejects_zero_d_saf_and_non_reward():
    with pytest.raises(ValueError, match="d_saf"):
        EnvConfig(reward=RewardConfig(d_saf=0.0))
    with pytest.raises(ValueError, match="reward"):
        EnvConfig(reward={"progress": 1.0})


def test_config_accepts_edges():
    EnvConfig(tau_delay=0, fov=2 * math.pi, num_beams=1, k_vd=0.0, k_wd=0.0)


def test_sizes():
    assert ENV.obs_dim == EnvConfig().obs_dim == 36
    assert ENV.num_actions == EnvConfig().num_actions == 40
    assert EnvConfig(num_beams=11).obs_dim == 26


# ---------------------------------------------------------------- observation
def test_reset_observation_by_hand():
    s = reset(KEY, HARD)
    obs = np.asarray(s.obs)
    assert obs.shape == (36,) and obs.dtype == np.float32
    # Leader (2, 1.7) facing +y, target the gap centre (4, 4): in the leader frame (2.3 ahead, 2.0 right).
    np.testing.assert_allclose(obs[:3], [2.3 / 8, -2.0 / 8, math.hypot(2.0, 2.3) / 8], atol=1e-6)
    np.testing.assert_allclose(obs[3], 0.9 / 2, atol=1e-6)  # d_LF / 2
    np.testing.assert_allclose(obs[4:6], [1.0, 0.0], atol=1e-6)  # sin θ, cos θ
    psi = math.atan2(-2.0, 2.3)
    np.testing.assert_allclose(obs[6:8], [math.sin(psi), math.cos(psi)], atol=1e-6)
    np.testing.assert_array_equal(obs[8:12], [0, 0, 0, 0])  # flags and previous command
    np.testing.assert_allclose(obs[12:14], [0.0, -1.0], atol=1e-6)  # follower straight behind: β = π
    np.testing.assert_allclose(obs[14], 0.8 / 3.0, atol=1e-6)  # follower clearance 0.8 m / 3 m
    np.testing.assert_allclose(obs[25], 2.3 / 3.0, atol=1e-6)  # centre beam: the inner wall 2.3 m ahead
    assert np.all((obs[15:] >= 0) & (obs[15:] <= 1))
    assert not bool(s.terminated) and not bool(s.truncated) and int(s.info["outcome"]) == 0


def test_goal_target_mode():
    env = LeaderFollowerEnv(EnvConfig(target_mode="goal"))
    obs = np.asarray(jax.jit(env.reset)(KEY, HARD).obs)
    np.testing.assert_allclose(obs[:3], [4.8 / 8, -6.6 / 8, math.hypot(6.6, 4.8) / 8], atol=1e-6)


def test_jit_matches_eager():
    actions = [36, 0]
    with jax.disable_jit():
        s = ENV.reset(KEY, HARD)
        eager = [s]
        for a in actions:
            s = ENV.step(KEY, s, jnp.int32(a), HARD)
            eager.append(s)
    s = reset(KEY, HARD)
    chex.assert_trees_all_close(s, eager[0], atol=1e-5)
    for a, e in zip(actions, eager[1:], strict=True):
        s = step(KEY, s, jnp.int32(a), HARD)
        chex.assert_trees_all_close(s, e, atol=1e-5)


def test_vmap_shapes():
    b = 6
    params = jax.vmap(GeometryDistribution(HARD, 1.0).sample)(jax.random.split(KEY, b))
    s = jax.jit(jax.vmap(ENV.reset))(jax.random.split(KEY, b), params)
    s = jax.jit(jax.vmap(ENV.step))(jax.random.split(KEY, b), s, jnp.arange(b), params)
    chex.assert_shape(s.obs, (b, 36))
    chex.assert_shape([s.reward, s.terminated, s.truncated, s.step_count, s.d_geo], (b,))
    chex.assert_shape(s.leader, (b, 3))
    chex.assert_shape([s.follower, s.follower_errors], (b, 1, 3))  # [N, 3] per env, N = 1
    chex.assert_shape(s.delay_buffer, (b, 1, 5, 3))
    per_follower = {"follower_clearances", "spacing_error", "follower_collided"}
    for k, v in s.info.items():
        chex.assert_shape(v, (b, 1) if k in per_follower else (b,)), k


# ---------------------------------------------------------------- actions
@pytest.mark.parametrize("bad, good", [(1000, 39), (40, 39), (-5, 0), (-1, 0)])
def test_out_of_range_actions_are_clipped(bad, good):
    s0 = reset(KEY, HARD)
    chex.assert_trees_all_equal(step(KEY, s0, jnp.int32(bad), HARD), step(KEY, s0, jnp.int32(good), HARD))


def test_step_bookkeeping():
    s0 = reset(KEY, HARD)
    s1 = step(KEY, s0, jnp.int32(36), HARD)
    np.testing.assert_allclose(np.asarray(s1.prev_action), np.asarray(ENV.actions[36]))
    np.testing.assert_allclose(np.asarray(s1.obs[10:12]), np.asarray(ENV.actions[36]) / [0.5, 1.0], atol=1e-6)
    assert int(s1.step_count) == 1 and int(step(KEY, s1, jnp.int32(3), HARD).step_count) == 2
    # The env ignores its key: same transition under any key.
    chex.assert_trees_all_equal(s1, step(jax.random.PRNGKey(99), s0, jnp.int32(36), HARD))


# ---------------------------------------------------------------- outcomes
def _run(cfg, params, actions, with_reset=False):
    s0, traj = _compiled_run(cfg)(as_arrays(params), jnp.asarray(actions, jnp.int32))
    return (s0, traj) if with_reset else traj


@functools.cache
def _compiled_run(cfg):
    env = LeaderFollowerEnv(cfg)

    @jax.jit
    def run(params, actions):
        def body(s, a):
            s = env.step(KEY, s, a, params)
            return s, s

        s0 = env.reset(KEY, params)
        return s0, jax.lax.scan(body, s0, actions)[1]

    return run


def _first_end(traj):
    done = np.asarray(traj.terminated | traj.truncated)
    return int(np.argmax(done)) if done.any() else None


def test_collision_leader_body():
    traj = _run(EnvConfig(collision_mode="body"), EnvParams(start_x=2.0, start_y=3.4, start_theta=math.pi / 2),
                [36] * 10)
    end = _first_end(traj)
    assert end is not None and int(traj.info["outcome"][end]) == CODE["collision_leader"]
    assert bool(traj.terminated[end]) and not bool(traj.truncated[end])
    # Body mode: the centre is within a body radius of the wall (it started 0.6 m away, 3 cm per step).
    assert float(traj.leader[end, 1]) > 4.0 - 0.25 - 1e-6 and float(traj.leader[end - 1, 1]) <= 4.0 - 0.25
    np.testing.assert_allclose(float(traj.info["r_terminal"][end]), -100.0)


def test_collision_mode_lidar_versus_body():
    params = EnvParams(start_x=2.0, start_y=3.55, start_theta=math.pi / 2)  # 0.45 m below the inner wall
    lid = _run(EnvConfig(), params, [4])  # turn in place
    body = _run(EnvConfig(collision_mode="body"), params, [4])
    assert int(lid.info["outcome"][0]) == CODE["collision_leader"]  # min LiDAR 0.45 < d_coll 0.5
    assert int(body.info["outcome"][0]) == CODE["running"]  # body clearance 0.45 > 0.25
    # d_coll is per-episode geometry: 0.35 (phase 1) lets the same pose pass.
    lid35 = _run(EnvConfig(), params.replace(d_coll=0.35), [4])
    assert int(lid35.info["outcome"][0]) == CODE["running"]


def test_collision_follower():
    # Leader at y = 1.1 facing +y: the follower starts 0.9 behind, 0.2 m from the bottom wall.
    traj = _run(EnvConfig(), EnvParams(start_y=1.1), [4])
    assert int(traj.info["outcome"][0]) == CODE["collision_follower"] and bool(traj.terminated[0])


def test_collision_robots():
    traj = _run(EnvConfig(d_des=0.3), HARD, [4])  # the robots start 0.3 apart, bodies 0.25 each
    assert int(traj.info["outcome"][0]) == CODE["collision_robots"] and bool(traj.terminated[0])


def test_timeout_is_truncation():
    traj = _run(EnvConfig(max_steps=5), HARD, [4] * 6)  # turning in place
    trunc = np.asarray(traj.truncated)
    np.testing.assert_array_equal(trunc[:5], [False] * 4 + [True])
    assert not np.any(np.asarray(traj.terminated[:5]))
    assert int(traj.info["outcome"][4]) == CODE["timeout"]
    np.testing.assert_allclose(float(traj.info["r_terminal"][4]), 0.0)


def test_success():
    # Just inside the door, facing the goal (8.6, 6.5): one step at 0.5 m/s ends within 0.30 of it.
    params = EnvParams(start_x=8.28, start_y=6.5, start_theta=0.0)
    traj = _run(EnvConfig(), params, [36, 36])
    assert int(traj.info["outcome"][0]) == CODE["success"] and bool(traj.terminated[0])
    np.testing.assert_allclose(float(traj.info["r_terminal"][0]), 100.0)
    assert bool(traj.door_passed[0]) and bool(traj.gap_passed[0])


# ---------------------------------------------------------------- properties
@functools.cache
def _random_rollout_fn(b, t):
    env = VmapEnv(AutoReset(LeaderFollowerEnv()), b)

    @jax.jit
    def run(key, gap, door, strength):
        base = as_arrays(EnvParams(gap_width=gap, door_width=door))
        dist = GeometryDistribution(base, strength)
        s0 = env.reset(key, dist)

        def body(c, _):
            s, k = c
            k, ka, ks = jax.random.split(k, 3)
            s = env.step(ks, s, jax.random.randint(ka, (b,), 0, 40), dist)
            return (s, k), s.obs

        return s0.obs, jax.lax.scan(body, (s0, key), None, length=t)[1]

    return run


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), gap=st.floats(2.0, 3.0), door=st.floats(1.0, 2.0),
       strength=st.floats(0.0, 1.0))
def test_observations_finite_under_random_actions(seed, gap, door, strength):
    obs0, obs = _random_rollout_fn(8, 60)(jax.random.PRNGKey(seed), jnp.float32(gap), jnp.float32(door),
                                          jnp.float32(strength))
    obs = np.concatenate([np.asarray(obs0)[None], np.asarray(obs)])
    assert obs.shape == (61, 8, 36)
    assert np.all(np.isfinite(obs))
    assert np.all((obs[..., 15:] >= 0) & (obs[..., 15:] <= 1))  # LiDAR normalised
    assert np.all(np.abs(obs[..., 4:8]) <= 1 + 1e-6) and np.all(np.abs(obs[..., 12:14]) <= 1 + 1e-6)


def _crossings(path, segs):
    """Float64 reference: index of the first move path[t−1] → path[t] that properly crosses a wall (or None)."""
    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    for t in range(1, len(path)):
        p0, p1 = path[t - 1], path[t]
        for x0, y0, x1, y1 in segs:
            a, b = (x0, y0), (x1, y1)
            if orient(p0, p1, a) * orient(p0, p1, b) < 0 and orient(a, b, p0) * orient(a, b, p1) < 0:
                return t
    return None


@pytest.mark.parametrize("dt", [0.1, 0.6])
@pytest.mark.parametrize("mode", ["body", "lidar"])
@settings(max_examples=25, deadline=None)
@given(x0=st.floats(1.2, 6.8), gap_to_wall=st.floats(0.26, 0.9), phi=st.floats(-1.2, 1.2),
       acts=st.lists(st.integers(32, 39), min_size=12, max_size=12))
def test_no_tunnelling(mode, dt, x0, gap_to_wall, phi, acts):
    """Start below the inner wall facing it, drive at top speed: the first step whose move crosses a wall
    (leader or follower centre) must be flagged as a collision, at that step or earlier."""
    cfg = EnvConfig(collision_mode=mode, dt=dt)
    params = HARD.replace(start_x=x0, start_y=4.0 - gap_to_wall, start_theta=math.pi / 2 + phi)
    s0, traj = _run(cfg, params, acts, with_reset=True)
    segs = np.asarray(geometry.wall_segments(HARD), np.float64)
    leader = np.concatenate([np.asarray(s0.leader)[None, :2], np.asarray(traj.leader)[:, :2]]).astype(np.float64)
    follower = np.concatenate([np.asarray(s0.follower)[None, 0, :2], np.asarray(traj.follower)[:, 0, :2]]).astype(np.float64)
    crossed = [t for t in (_crossings(leader, segs), _crossings(follower, segs)) if t is not None]
    outcome = np.asarray(traj.info["outcome"])
    term = np.asarray(traj.terminated)
    event(f"crossed a wall: {bool(crossed)}")
    if crossed:
        t = min(crossed)  # move t is env step index t − 1
        hit = np.nonzero(term[:t])[0]
        assert hit.size, f"crossed a wall at step {t} without a collision"
        assert outcome[hit[0]] in COLLISIONS
    # A flagged collision is always a collision outcome, never success / timeout.
    if term.any():
        assert outcome[np.argmax(term)] in COLLISIONS + [CODE["success"]]


def test_large_step_cannot_jump_a_wall():
    # dt = 3 s at 0.5 m/s: one 1.5 m jump from 0.6 m below the wall to 0.9 m above it. The end pose is far
    # from every wall, so only the swept check can catch it.
    cfg = EnvConfig(collision_mode="body", dt=3.0)
    params = HARD.replace(start_x=1.5, start_y=3.4, start_theta=math.pi / 2)
    traj = _run(cfg, params, [36])  # v = 0.5, ω = +φ⁻³: a 1.47 m chord to about (1.0, 4.8)
    lead = np.asarray(traj.leader[0])
    assert lead[1] > 4.5  # it did end up beyond the wall ...
    assert int(traj.info["outcome"][0]) in COLLISIONS  # ... and that is a collision
