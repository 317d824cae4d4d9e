"""The controllers that need no learning, scored by the evaluator."""

import jax
import numpy as np
import pytest

from lfjax.baselines import APFController, RandomPolicy, WaypointController
from lfjax.evaluation.evaluator import evaluate, wilson_interval

RATES = ("success_rate", "timeout_rate", "collision_leader_rate", "collision_follower_rate", "collision_robots_rate")


def _check_metrics(m, n):
    assert m["num_episodes"] == n
    np.testing.assert_allclose(sum(m[k] for k in RATES), 1.0, atol=1e-9)
    np.testing.assert_allclose(m["collision_rate"], m["collision_leader_rate"] + m["collision_follower_rate"]
                               + m["collision_robots_rate"], atol=1e-9)
    for k in RATES:
        lo, hi = m[k.replace("_rate", "_ci95")]
        assert 0.0 <= lo <= m[k] <= hi <= 1.0
    assert np.isfinite(m["final_distance_mean"]) and m["final_distance_std"] >= 0


@pytest.mark.parametrize("name", ["easy", "medium", "hard"])
def test_waypoint_solves_fixed_geometries(name):
    m = evaluate(WaypointController(), name, num_episodes=32)
    _check_metrics(m, 32)
    assert m["success_rate"] == 1.0, m
    assert 10.0 < m["time_to_goal_mean"] < 40.0  # seconds of simulated time
    assert m["final_distance_mean"] < 0.30


def test_waypoint_generalizes():
    m = evaluate(WaypointController(), "generalization", num_episodes=64, key=jax.random.PRNGKey(1))
    _check_metrics(m, 64)
    assert m["success_rate"] >= 0.95, m


def test_random_policy_never_succeeds_on_hard():
    m = evaluate(RandomPolicy(), "hard", num_episodes=32)
    _check_metrics(m, 32)
    assert m["success_rate"] == 0.0
    assert m["time_to_goal_mean"] is None


def test_apf_runs():
    m = evaluate(APFController(), "hard", num_episodes=16)
    _check_metrics(m, 16)
    assert m["geometry"] == "hard"


def test_evaluation_is_reproducible():
    a = evaluate(RandomPolicy(), "easy", num_episodes=8, key=jax.random.PRNGKey(4))
    b = evaluate(RandomPolicy(), "easy", num_episodes=8, key=jax.random.PRNGKey(4))
    assert a == b


def test_wilson_interval():
    lo, hi = wilson_interval(50, 100)
    assert (lo, hi) == pytest.approx((0.4038, 0.5962), abs=1e-4)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == pytest.approx(1.0)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_evaluate_rejects_bad_episode_count():
    with pytest.raises(ValueError, match="num_episodes"):
        evaluate(RandomPolicy(), "hard", num_episodes=0)
