"""Robot dynamics (world.md §18): off means exact (v, ω); on, the lag, time constant and limits hold."""

import dataclasses
import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import lfjax
from lfjax import cli
from lfjax.baselines import WaypointController
from lfjax.env import dynamics as dyn
from lfjax.env.config import EnvConfig
from lfjax.env.env import LeaderFollowerEnv

FULL = 39  # the action (v, ω) = (0.5, 1.0)


def _drive(cfg: EnvConfig, action: int, steps: int, num_followers: int = 1):
    env = LeaderFollowerEnv(dataclasses.replace(cfg, num_followers=num_followers))
    params = env.default_params()
    state = env.reset(jax.random.PRNGKey(0), params)
    step = jax.jit(env.step)
    out = [state]
    for t in range(steps):
        state = step(jax.random.PRNGKey(t), state, action, params)
        out.append(state)
    return env, out


def test_off_by_default_adds_nothing_to_the_state():
    _, states = _drive(EnvConfig(), FULL, 2)
    assert states[-1].velocity is None and states[-1].command_history is None and states[-1].robot_dynamics is None


def test_ideal_robots_drive_like_the_kinematic_world():
    _, kin = _drive(EnvConfig(), FULL, 30)
    _, ideal = _drive(EnvConfig(dynamics=dyn.preset("ideal")), FULL, 30)
    # The only difference: the first substep's ramp from rest (0.5 m/s at 20 m/s² takes 25 ms).
    assert np.linalg.norm(np.asarray(kin[-1].leader[:2] - ideal[-1].leader[:2])) < 0.03
    np.testing.assert_allclose(np.asarray(ideal[-1].velocity[0]), [0.5, 1.0], atol=1e-5)


def test_sluggish_robot_keeps_its_lag_and_acceleration_limit():
    env, s = _drive(EnvConfig(dynamics=dyn.preset("sluggish")), FULL, 12)
    d = dyn.PRESETS["sluggish"]
    v = np.array([np.asarray(x.velocity[0]) for x in s])  # [13, 2] the leader's (v, ω) after each step
    np.testing.assert_array_equal(v[1], [0.0, 0.0])  # 0.1 s lag: nothing moves in the first step
    np.testing.assert_array_equal(np.asarray(s[1].leader), np.asarray(s[0].leader))
    dv = np.diff(v, axis=0)
    assert np.all(dv[:, 0] <= d["accel"] * env.config.dt + 1e-6) and np.all(dv[:, 1] <= d["alpha"] * env.config.dt + 1e-6)
    assert v[-1, 0] > 0.25  # still accelerating towards 0.5 m/s after 1.2 s, but moving


def test_pioneer_robot_responds_within_the_first_step():
    _, s = _drive(EnvConfig(dynamics=dyn.preset("pioneer")), FULL, 1)
    v = np.asarray(s[1].velocity[0])
    np.testing.assert_allclose(v, [0.075, 0.25], atol=1e-6)  # accel·dt, alpha·dt: the limits bind from rest


def test_followers_get_their_own_dynamics():
    _, s = _drive(EnvConfig(dynamics=dyn.preset("sluggish")), FULL, 20, num_followers=2)
    assert s[-1].velocity.shape == (3, 2) and s[-1].command_history.shape == (3, dyn.MAX_LAG_STEPS + 1, 2)
    leader_only = dataclasses.replace(dyn.preset("sluggish"), followers=False)
    d = dyn.sample(jax.random.PRNGKey(1), leader_only, 3)
    np.testing.assert_allclose(np.asarray(d.accel), [0.3, 20.0, 20.0], rtol=1e-6)
    np.testing.assert_allclose(np.asarray(d.lag), [0.1, 0.0, 0.0], rtol=1e-6)


def test_draws_cover_the_configured_ranges():
    cfg = dyn.DynamicsConfig(enabled=True, accel_min=0.25, accel_max=20.0, lag_min=0.0, lag_max=0.15)
    d = dyn.sample(jax.random.PRNGKey(0), cfg, 20_000)
    a, lag = np.asarray(d.accel), np.asarray(d.lag)
    assert a.min() >= 0.25 - 1e-6 and a.max() <= 20.0 + 1e-4 and lag.min() >= 0 and lag.max() <= 0.15 + 1e-7
    # log-uniform: the geometric mean sits at sqrt(0.25 · 20) ≈ 2.24, half the draws below it
    assert abs(np.mean(a < np.sqrt(0.25 * 20.0)) - 0.5) < 0.02
    assert abs(np.mean(lag) - 0.075) < 0.003


@pytest.mark.parametrize("fields, message", [
    (dict(lag_max=0.25), "EnvConfig.dynamics.lag_max must be in [0, 0.2]"),
    (dict(accel_min=1.0, accel_max=0.5), "EnvConfig.dynamics.accel_max must be ≥ accel_min"),
    (dict(substeps=0), "EnvConfig.dynamics.substeps must be an int in [1, 50]"),
    (dict(alpha_min=0.0), "EnvConfig.dynamics.alpha_min must be in [0.001, inf)"),
])
def test_bad_dynamics_are_refused_naming_the_field(fields, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        EnvConfig(dynamics=dyn.DynamicsConfig(enabled=True, **fields))


def test_the_cli_offers_every_preset():
    assert cli.DYNAMICS == tuple(dyn.PRESETS)
    with pytest.raises(ValueError, match="dynamics preset must be one of"):
        dyn.preset("tank")


def test_evaluate_under_dynamics_and_nominal_by_default():
    policy = WaypointController()
    nominal = lfjax.evaluate(policy, "hard", num_episodes=4)
    again = lfjax.evaluate(policy, "hard", num_episodes=4, env_config=EnvConfig(dynamics=dyn.preset("sluggish")))
    for k in ("success_rate", "time_to_goal_mean", "final_distance_mean"):  # a policy's own dynamics: ignored
        assert again[k] == nominal[k], k
    slow = lfjax.evaluate(policy, "hard", num_episodes=4, dynamics="sluggish")
    assert slow["time_to_goal_mean"] is None or slow["time_to_goal_mean"] > nominal["time_to_goal_mean"]
    assert jnp.isfinite(slow["final_distance_mean"])
