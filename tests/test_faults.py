"""The sensor/actuation fault model (world.md §16): off = nominal bit for bit; each fault does what it says."""

import dataclasses
import functools
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import lfjax
from lfjax.baselines import WaypointController
from lfjax.config import load_config
from lfjax.env import EnvConfig, LeaderFollowerEnv, eval_params
from lfjax.env import faults as flt
from lfjax.env.lidar import lidar_scan

CONFIGS = Path(__file__).resolve().parents[1] / "configs"

HARD = eval_params("hard")
LIDAR = slice(15, 36)  # the 21 range readings of a frame (world.md §7)
ACTIONS = np.random.default_rng(3).integers(0, 40, size=30)


@functools.cache
def _runner(enabled: bool, randomise: bool):
    """One compiled rollout per fault switch; the levels are traced (`EnvParams.faults`), so every test with the
    same switches reuses it."""
    env = LeaderFollowerEnv(EnvConfig(faults=flt.FaultConfig(enabled=enabled, randomise=randomise)))

    @jax.jit
    def run(k, params):
        s0 = env.reset(k, params)

        def body(s, xs):
            a, kk = xs
            s = env.step(kk, s, a, params)
            return s, s

        _, traj = jax.lax.scan(body, s0, (jnp.asarray(ACTIONS), jax.random.split(k, len(ACTIONS))))
        return jax.tree_util.tree_map(lambda a, b: jnp.concatenate([a[None], b]), s0, traj)

    return run


def _rollout(levels: dict | None, enabled: bool = True, key: int = 0, randomise: bool = False):
    """A fixed action sequence on Hard → stacked states [T + 1, ...] (reset first)."""
    params = HARD.replace(faults=flt.as_fault_params(levels))
    return _runner(enabled, randomise)(jax.random.PRNGKey(key), params)


NOMINAL = _rollout(None, enabled=False)


def _same(a, b) -> bool:
    return all(np.array_equal(x, y) for x, y in zip(jax.tree_util.tree_leaves(a), jax.tree_util.tree_leaves(b)))


def test_enabled_at_zero_levels_is_the_nominal_world_bit_for_bit():
    zero = _rollout({})
    assert _same(zero.replace(commands=NOMINAL.commands), NOMINAL)  # only the latency buffer is new
    np.testing.assert_array_equal(zero.commands[1:, 0], NOMINAL.prev_action[1:])


def test_lidar_noise_corrupts_only_what_the_policy_sees():
    noisy = _rollout({"lidar_noise": 0.05})
    np.testing.assert_array_equal(noisy.leader, NOMINAL.leader)  # the world is the same ...
    np.testing.assert_array_equal(noisy.info["lidar_min"], NOMINAL.info["lidar_min"])  # ... and so is its truth
    diff = (noisy.obs[:, LIDAR] - NOMINAL.obs[:, LIDAR]) * 3.0  # m
    inside = (NOMINAL.obs[:, LIDAR] > 0.2) & (NOMINAL.obs[:, LIDAR] < 0.8)  # away from the clip at 0 and 3 m
    assert 0.04 < float(np.std(diff[inside])) < 0.06


@pytest.mark.parametrize("zero, reading", [(0.0, 1.0), (1.0, 0.0)])
def test_beam_dropout_reads_max_range_or_zero(zero, reading):
    dropped = _rollout({"beam_dropout": 1.0, "dropout_zero": zero})
    np.testing.assert_array_equal(dropped.obs[:, LIDAR], reading)
    half = _rollout({"beam_dropout": 0.5})
    frac = float(np.mean((half.obs[:, LIDAR] == 1.0) & (NOMINAL.obs[:, LIDAR] < 1.0)) / np.mean(NOMINAL.obs[:, LIDAR] < 1.0))
    assert 0.4 < frac < 0.6


def test_scan_offset_rotates_the_scan():
    off = _rollout({"scan_offset": 0.2})
    segments = lfjax.env.geometry.wall_segments(lfjax.env.geometry.as_arrays(HARD))
    pose = NOMINAL.leader[5]
    expected = lidar_scan(pose[:2], pose[2] + 0.2, segments) / 3.0
    np.testing.assert_allclose(off.obs[5, LIDAR], expected, atol=1e-6)
    assert not np.allclose(off.obs[5, LIDAR], NOMINAL.obs[5, LIDAR])


@pytest.mark.parametrize("latency", [1, 3])
def test_latency_executes_the_command_from_latency_steps_ago(latency):
    late = _rollout({"latency": latency})
    for t in range(latency + 1):  # zero commands first: the leader stands still
        np.testing.assert_array_equal(late.leader[t], NOMINAL.leader[0])
    np.testing.assert_array_equal(late.leader[latency:], NOMINAL.leader[: len(ACTIONS) + 1 - latency])
    np.testing.assert_array_equal(late.prev_action, NOMINAL.prev_action)  # the policy sees what it sent


def test_slip_shortens_every_step_by_its_factor():
    slip = _rollout({"slip": 0.25})
    step_nom = np.linalg.norm(np.diff(NOMINAL.leader[:2, :2], axis=0))
    step_slip = np.linalg.norm(np.diff(slip.leader[:2, :2], axis=0))
    np.testing.assert_allclose(step_slip, 0.75 * step_nom, rtol=1e-5)
    np.testing.assert_array_equal(slip.leader[1, 2], NOMINAL.leader[1, 2])  # the turn is unchanged


def test_actuation_noise_moves_the_leader_and_depends_on_the_key():
    a, b = _rollout({"v_noise": 0.05, "omega_noise": 0.1}), _rollout({"v_noise": 0.05, "omega_noise": 0.1}, key=1)
    assert not np.allclose(a.leader, NOMINAL.leader)
    assert not np.allclose(a.leader, b.leader)


def test_odometry_drift_moves_the_estimate_not_the_robot():
    drift = _rollout({"odom_drift": 0.01})
    np.testing.assert_array_equal(drift.leader, NOMINAL.leader)
    np.testing.assert_array_equal(drift.obs[:, LIDAR], NOMINAL.obs[:, LIDAR])
    assert float(np.abs(drift.drift[-1]).max()) > 0
    sin_est = np.sin(NOMINAL.leader[-1, 2] + drift.drift[-1, 2])
    np.testing.assert_allclose(drift.obs[-1, 4], sin_est, atol=1e-6)
    assert drift.obs[-1, 4] != NOMINAL.obs[-1, 4]


def test_randomised_levels_lie_below_the_configured_ones():
    top = flt.as_fault_params({"lidar_noise": 0.1, "scan_offset": 0.2, "latency": 3, "slip": 0.3})
    draws = jax.vmap(flt.sample_levels, in_axes=(0, None))(jax.random.split(jax.random.PRNGKey(0), 2000), top)
    assert 0 <= float(draws.lidar_noise.min()) and float(draws.lidar_noise.max()) <= 0.1
    assert -0.2 <= float(draws.scan_offset.min()) < -0.15 and 0.15 < float(draws.scan_offset.max()) <= 0.2
    assert sorted(np.unique(draws.latency).tolist()) == [0.0, 1.0, 2.0, 3.0]
    assert float(draws.beam_dropout.max()) == 0.0  # a level left at 0 stays off
    # the env draws them at reset, per episode, when `randomise` is set
    r = _rollout({"lidar_noise": 0.1, "latency": 3}, randomise=True)
    assert 0 < float(r.faults.lidar_noise[0]) < 0.1 and float(r.faults.latency[0]).is_integer()


@pytest.mark.parametrize("kwargs, field", [(dict(latency=4), "latency"), (dict(latency=1.5), "latency"),
                                           (dict(slip=1.0), "slip"), (dict(lidar_noise=-0.1), "lidar_noise"),
                                           (dict(beam_dropout=1.5), "beam_dropout"), (dict(enabled=1), "enabled")])
def test_fault_config_rejects(kwargs, field):
    with pytest.raises(ValueError, match=rf"faults\.{field}"):
        flt.FaultConfig(**kwargs)


def test_evaluate_takes_fault_levels_and_checks_them():
    ctl = WaypointController()
    nominal = lfjax.evaluate(ctl, "hard", num_episodes=16)
    assert lfjax.evaluate(ctl, "hard", num_episodes=16, faults={}) == nominal
    slow = lfjax.evaluate(ctl, "hard", num_episodes=16, faults={"slip": 0.5})
    assert slow["time_to_goal_mean"] is None or slow["time_to_goal_mean"] > nominal["time_to_goal_mean"]
    with pytest.raises(ValueError, match=r"faults\.latency"):
        lfjax.evaluate(ctl, "hard", num_episodes=16, faults={"latency": 7})
    with pytest.raises(ValueError, match="unknown fault level"):
        lfjax.evaluate(ctl, "hard", num_episodes=16, faults={"gust": 1.0})


def test_fault_section_loads_from_yaml(tmp_path):
    (tmp_path / "c.yaml").write_text("inherit: " + str(CONFIGS / "pqn_smoke.yaml") + "\n"
                                     "env:\n  faults:\n    enabled: true\n    randomise: true\n    latency: 2\n")
    cfg = load_config(tmp_path / "c.yaml")
    assert cfg.env.faults == flt.FaultConfig(enabled=True, randomise=True, latency=2)
    assert dataclasses.replace(cfg.env, faults=flt.FaultConfig()) == load_config(CONFIGS / "pqn_smoke.yaml").env


def test_fault_ramp_grows_the_training_levels_from_zero():
    from lfjax.env import curriculum as cur

    top = flt.as_fault_params({"lidar_noise": 0.1, "dropout_zero": 0.5, "latency": 3, "slip": 0.3})
    ramped = cur.CurriculumConfig(enabled=False, fault_ramp_episodes=1000)
    at = lambda cfg, ep: cur.distribution(cfg, jnp.int32(ep), top).base.faults  # noqa: E731
    f0, f_half, f_end, f_late = (at(ramped, e) for e in (0, 500, 1000, 5000))
    assert float(f0.lidar_noise) == float(f0.slip) == float(f0.latency) == 0.0
    assert float(f0.dropout_zero) == 0.5  # a mode's share, not a severity: never ramped
    np.testing.assert_allclose([float(f_half.lidar_noise), float(f_half.slip)], [0.05, 0.15], rtol=1e-6)
    assert float(f_half.latency) == 1.0  # floor(1.5)
    assert _same(f_end, top) and _same(f_late, top)
    assert _same(at(cur.CurriculumConfig(enabled=False), 0), top)  # no ramp: full levels from the start
    with pytest.raises(ValueError, match=r"curriculum\.fault_ramp_episodes"):
        cur.CurriculumConfig(fault_ramp_episodes=-1)
