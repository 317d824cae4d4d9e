"""Reward eq. 5: each term by hand, and the logged breakdown against the env's reward over rollouts."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lfjax.baselines import WaypointController
from lfjax.env import OUTCOMES, EnvConfig, GeometryDistribution, LeaderFollowerEnv, RewardConfig, eval_params
from lfjax.env.reward import REWARD_TERMS, reward_terms, total_reward
from lfjax.env.wrappers import AutoReset, VmapEnv

CFG = RewardConfig()
SUCCESS = OUTCOMES.index("success")
COLLISIONS = [OUTCOMES.index(k) for k in ("collision_leader", "collision_follower", "collision_robots")]


def terms(**kw):
    base = dict(d_geo_prev=5.0, d_geo=5.0, cos_psi=0.0, v=0.1, omega=0.5, omega_prev=0.5, newly_gap=0.0,
                newly_door=0.0, lidar_min=2.0, follower_clearance=2.0, success=0.0, collision=0.0)
    base.update(kw)
    out = reward_terms(CFG, *(jnp.float32(base[k]) for k in base))
    return {k: float(v) for k, v in out.items()}


def test_terms_are_the_documented_set():
    assert REWARD_TERMS == ("r_prog", "r_orient", "r_vel", "r_check", "r_smooth", "r_lidar", "r_safety", "r_terminal")
    assert set(terms()) == set(REWARD_TERMS)


def test_quiet_step_is_only_speed_bonus():
    t = terms()
    assert t["r_vel"] == pytest.approx(0.05)
    assert all(t[k] == 0.0 for k in REWARD_TERMS if k != "r_vel")


@pytest.mark.parametrize(
    "kw, term, value",
    [
        (dict(d_geo_prev=5.0, d_geo=4.95), "r_prog", 10 * 0.05),
        (dict(d_geo_prev=5.0, d_geo=5.02), "r_prog", -10 * 0.02),
        (dict(cos_psi=1.0), "r_orient", 0.1),
        (dict(cos_psi=-0.5), "r_orient", -0.05),
        (dict(v=0.0), "r_vel", -0.1),
        (dict(v=0.5), "r_vel", 0.05),
        (dict(newly_gap=1.0), "r_check", 10.0),
        (dict(newly_door=1.0), "r_check", 20.0),
        (dict(omega=1.0, omega_prev=-1.0), "r_smooth", -0.05 * 4.0),
        (dict(lidar_min=0.325), "r_lidar", -2.0 * 0.5**4),
        (dict(lidar_min=0.0), "r_lidar", -2.0),
        (dict(lidar_min=0.65), "r_lidar", 0.0),
        (dict(lidar_min=0.9), "r_lidar", 0.0),
        (dict(follower_clearance=0.6), "r_safety", -1.0),
        (dict(follower_clearance=0.7), "r_safety", 0.0),
        (dict(success=1.0), "r_terminal", 100.0),
        (dict(collision=1.0), "r_terminal", -100.0),
    ],
)
def test_term_by_hand(kw, term, value):
    assert terms(**kw)[term] == pytest.approx(value, abs=1e-5)


def test_total_is_the_sum():
    t = reward_terms(CFG, *(jnp.float32(x) for x in (5.0, 4.9, 0.3, 0.2, 1.0, -0.4, 1.0, 0.0, 0.4, 0.5, 0.0, 1.0)))
    np.testing.assert_allclose(float(total_reward(t)), sum(float(v) for v in t.values()), atol=1e-5)


def test_coefficients_scale_terms():
    cfg = RewardConfig(orient=0.3, stall_penalty=0.7, collision=50.0)
    out = reward_terms(cfg, *(jnp.float32(x) for x in (5.0, 5.0, 1.0, 0.0, 0.0, 0.0, 0, 0, 2.0, 2.0, 0.0, 1.0)))
    assert float(out["r_orient"]) == pytest.approx(0.3)
    assert float(out["r_vel"]) == pytest.approx(-0.7)
    assert float(out["r_terminal"]) == pytest.approx(-50.0)


# ---------------------------------------------------------------- over rollouts
B, T = 16, 160


@pytest.fixture(scope="module")
def random_rollout():
    env = VmapEnv(AutoReset(LeaderFollowerEnv(EnvConfig())), B)
    dist = GeometryDistribution(eval_params("easy"), 0.5)

    @jax.jit
    def run(key):
        s0 = env.reset(key, dist)

        def body(c, _):
            s, k = c
            k, ka, ks = jax.random.split(k, 3)
            a = jax.random.randint(ka, (B,), 0, 40)
            s = env.step(ks, s, a, dist)
            return (s, k), (s.reward, s.info, s.terminated, s.truncated)

        return jax.lax.scan(body, (s0, key), None, length=T)[1]

    return jax.device_get(run(jax.random.PRNGKey(3)))


def test_breakdown_sums_to_reward(random_rollout):
    reward, info, _, _ = random_rollout
    parts = np.stack([info[k] for k in REWARD_TERMS], 0)  # [8, T, B]
    assert np.all(np.isfinite(parts)) and np.all(np.isfinite(reward))
    np.testing.assert_allclose(parts.astype(np.float64).sum(0), reward, atol=1e-5)


def test_term_signs_and_ranges(random_rollout):
    _, info, _, _ = random_rollout
    assert np.all(info["r_smooth"] <= 0) and np.all(info["r_lidar"] <= 0) and np.all(info["r_safety"] <= 0)
    assert np.all(np.abs(info["r_orient"]) <= 0.1 + 1e-6)
    np.testing.assert_allclose(np.abs(info["r_vel"] + 0.025), 0.075, atol=1e-7)  # r_vel ∈ {0.05, −0.1}
    assert np.all(info["r_lidar"] >= -2.0 - 1e-6)
    # d_geo is 1-Lipschitz in the leader position, so |r_prog| ≤ 10 · (top speed · dt) = 0.5 ...
    switch = info["r_check"] != 0
    assert np.all(np.abs(info["r_prog"][~switch]) <= 0.5 + 1e-4)
    # ... except when a milestone is passed: d_geo then drops to the direct distance (triangle inequality), a
    # jump that can only pay. (r_prog stays potential-based over (position, flags): its episode sum telescopes.)
    assert np.all(info["r_prog"][switch] >= -0.5 - 1e-4)


def test_collision_terminal_term(random_rollout):
    _, info, term, _ = random_rollout
    out = info["outcome"]
    coll = np.isin(out, COLLISIONS)
    assert coll.sum() > 0, "random actions should crash somewhere"
    np.testing.assert_allclose(info["r_terminal"][coll], -100.0)
    assert np.all(term[coll])
    np.testing.assert_allclose(info["r_terminal"][~term], 0.0)


@pytest.fixture(scope="module")
def waypoint_rollout():
    env = LeaderFollowerEnv(EnvConfig())
    ctrl = WaypointController()
    n = 4
    dist = GeometryDistribution(eval_params("easy"), 0.0)
    params = jax.vmap(dist.sample)(jax.random.split(jax.random.PRNGKey(5), n))

    @jax.jit
    def run():
        s0 = jax.vmap(env.reset, in_axes=(None, 0))(jax.random.PRNGKey(0), params)

        def body(s, _):
            a = ctrl.act_with_state(s.obs, s, params, None)
            s2 = jax.vmap(env.step, in_axes=(None, 0, 0, 0))(jax.random.PRNGKey(0), s, a, params)
            return s2, (s2.reward, s2.info, s2.terminated, s2.d_geo)

        return s0.d_geo, jax.lax.scan(body, s0, None, length=260)[1]

    return jax.device_get(run())


def test_success_terminal_and_checkpoint_terms(waypoint_rollout):
    d_geo0, (reward, info, term, d_geo) = waypoint_rollout
    for i in range(reward.shape[1]):
        ends = np.nonzero(term[:, i])[0]
        assert ends.size, "the waypoint controller reaches the goal on Easy"
        end = ends[0]
        assert info["outcome"][end, i] == SUCCESS
        np.testing.assert_allclose(info["r_terminal"][end, i], 100.0)
        np.testing.assert_allclose(info["r_terminal"][:end, i], 0.0)
        # +10 once at the gap, +20 once at the door.
        check = info["r_check"][: end + 1, i]
        assert sorted(check[check != 0].tolist()) == [10.0, 20.0]
        # r_prog telescopes: its episode sum is 10 · (d_geo at reset − d_geo at the end).
        np.testing.assert_allclose(info["r_prog"][: end + 1, i].astype(np.float64).sum(),
                                   10 * (d_geo0[i] - d_geo[end, i]), atol=1e-3)
        parts = sum(info[k][: end + 1, i].astype(np.float64) for k in REWARD_TERMS)
        np.testing.assert_allclose(parts, reward[: end + 1, i], atol=1e-5)


def test_milestone_switch_jump_by_hand():
    # Passing the Easy gap (x ∈ [2.5, 5.5]) 1 m right of its centre, moving straight up from y = 3.98:
    # before, d_geo = |gap − p| + |door − gap| + 0.6; after, |door − p'| + 0.6.
    env = LeaderFollowerEnv(EnvConfig(tau_delay=0))
    params = eval_params("easy").replace(start_x=5.0, start_y=3.98, start_theta=math.pi / 2)
    s0 = jax.jit(env.reset)(jax.random.PRNGKey(0), params)
    s1 = jax.jit(env.step)(jax.random.PRNGKey(0), s0, jnp.int32(36), params)  # v = 0.5, ω = +φ⁻³
    assert bool(s1.gap_passed) and not bool(s1.terminated)
    p0, p1 = np.asarray(s0.leader[:2], np.float64), np.asarray(s1.leader[:2], np.float64)
    before = np.hypot(*(p0 - [4.0, 4.0])) + np.hypot(4.0, 2.5) + 0.6
    after = np.hypot(*(p1 - [8.0, 6.5])) + 0.6
    np.testing.assert_allclose(float(s1.info["r_prog"]), 10 * (before - after), atol=1e-4)
    assert float(s1.info["r_prog"]) > 10.0  # ≈ 10 · 1.8 m for one 5 cm step
    np.testing.assert_allclose(float(s1.info["r_check"]), 10.0)


def test_d_geo_is_the_distance_through_the_milestones():
    env = LeaderFollowerEnv()
    s = jax.jit(env.reset)(jax.random.PRNGKey(0), eval_params("hard"))
    # (2, 1.7) → gap (4, 4) → door (8, 6.5) → goal (8.6, 6.5)
    expected = math.hypot(2.0, 2.3) + math.hypot(4.0, 2.5) + 0.6
    np.testing.assert_allclose(float(s.d_geo), expected, rtol=1e-6)
    env_goal = LeaderFollowerEnv(EnvConfig(target_mode="goal"))
    s = jax.jit(env_goal.reset)(jax.random.PRNGKey(0), eval_params("hard"))
    np.testing.assert_allclose(float(s.d_geo), math.hypot(6.6, 4.8), rtol=1e-6)
