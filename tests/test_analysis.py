"""lfjax.analysis: IQM with rliable's interval, the bootstrap of the mean, aggregation, the paper's numbers."""

import numpy as np
import pytest

from lfjax.analysis import (
    GEOMETRIES,
    aggregate,
    iqm_ci,
    mean_ci,
    paper_reference,
    probability_of_improvement,
    snapshot_aggregate,
)


def test_column_iqms_are_rliables_iqm():
    from rliable import metrics

    from lfjax.analysis import _column_iqms

    rng = np.random.default_rng(0)
    for runs, tasks in ((1, 1), (3, 4), (5, 1), (8, 3), (11, 2)):
        x = rng.random((runs, tasks))
        assert np.allclose(_column_iqms(x), [metrics.aggregate_iqm(x[:, j]) for j in range(tasks)])
        assert np.isclose(_column_iqms(x.reshape(-1, 1))[0], metrics.aggregate_iqm(x))


def test_iqm_trims_a_quarter_at_each_end():
    iqm, (lo, hi) = iqm_ci(np.arange(8.0))  # trims 0, 1 and 6, 7 → mean of 2..5
    assert iqm == 3.5 and lo <= iqm <= hi
    assert iqm_ci(np.array([0.0, 1.0, 1.0, 1.0, 1.0]))[0] == 1.0  # one failed seed of five does not move it
    assert iqm_ci(np.ones(5))[1] == [1.0, 1.0]
    assert iqm_ci(np.array([0.2, 0.9, 0.4]), seed=3) == iqm_ci(np.array([0.2, 0.9, 0.4]), seed=3)  # seeded


def test_intervals_are_seeded_and_leave_numpys_global_state_alone():
    values = [0.1, 0.5, 0.9, 0.3, 0.2]
    first = mean_ci(values)
    np.random.seed(123)
    expected_draw = np.random.rand()
    np.random.seed(123)
    assert mean_ci(values) == first and iqm_ci(np.array(values)) == iqm_ci(np.array(values))
    assert np.random.rand() == expected_draw  # the bootstrap did not consume the caller's global stream
    assert mean_ci(values, seed=1) != first


def test_mean_ci_of_the_mean():
    assert mean_ci([]) is None and mean_ci([0.7]) == [0.7, 0.7] and mean_ci([0.2, None, 0.2]) == [0.2, 0.2]
    lo, hi = mean_ci([0.0, 0.5, 1.0])
    assert 0.0 <= lo < 0.5 < hi <= 1.0
    # One failed seed of five: a resample holds k ~ Binomial(5, 0.2) failures, P(k ≥ 3) = 5.8%, P(k ≥ 4) = 0.7%,
    # so the mean's 2.5% quantile is at k = 3, 1 − 3/5 = 0.4 (the IQM's would be 1 − 2/3).
    assert mean_ci([0.0, 1.0, 1.0, 1.0, 1.0]) == pytest.approx([0.4, 1.0])


def _metrics(success: float) -> dict:
    rates = dict.fromkeys(("collision_rate", "timeout_rate", "collision_leader_rate", "collision_follower_rate",
                           "collision_robots_rate"), 1.0 - success)
    return {"num_episodes": 10, "success_rate": success, "time_to_goal_mean": 17.0 if success else None,
            "final_distance_mean": 0.3, **rates}


def test_aggregate_means_iqm_and_global():
    success = {g: [0.0, 1.0, 1.0, 1.0, 1.0] for g in GEOMETRIES} | {"generalization": [0.0, 0.0, 0.0, 1.0, 1.0]}
    per_seed = {f"seed{i}": {g: _metrics(success[g][i]) for g in GEOMETRIES} for i in range(5)}
    agg = aggregate(per_seed)
    assert agg["hard"]["success_rate"] == 0.8 and agg["hard"]["success_rate_iqm"] == 1.0
    assert agg["generalization"]["success_rate"] == 0.4 and agg["generalization"]["success_rate_iqm"] == pytest.approx(1 / 3)
    # global: the mean of the four geometries' means; the IQM over all 20 (seed, geometry) scores, 6 of them 0,
    # so the middle ten hold one 0
    assert agg["hard"]["seeds"] == 5 and agg["global_success_rate"] == pytest.approx(0.7)
    assert agg["global_success_iqm"] == pytest.approx(0.9)
    # every interval is rliable's: the mean's as in test_mean_ci_of_the_mean, here from one call over all metrics
    assert agg["hard"]["success_rate_ci95_seeds"] == pytest.approx([0.4, 1.0])
    assert agg["medium"]["collision_rate_ci95_seeds"] == pytest.approx([0.0, 0.6])
    assert agg["easy"]["time_to_goal_mean"] == 17.0 and agg["easy"]["time_to_goal_mean_ci95_seeds"] == [17.0, 17.0]
    lo, hi = agg["hard"]["success_rate_iqm_ci95"]
    assert lo <= 1.0 <= hi


def test_snapshot_aggregate_scores_each_seed_by_its_snapshot_mean():
    seeds = {f"seed{i}": {"snapshots": [{}] * (i + 1), "hard_mean": h, "generalization_mean": 0.5}
             for i, h in enumerate([0.0, 1.0, 1.0, 1.0, 1.0])}
    agg = snapshot_aggregate({"seeds": seeds, "last_episodes": 5000, "episodes": 200})
    assert agg["hard"]["success_rate"] == 0.8 and agg["hard"]["success_rate_iqm"] == 1.0 and agg["hard"]["seeds"] == 5
    assert agg["generalization"]["success_rate_iqm_ci95"] == [0.5, 0.5]
    assert agg["snapshots_per_seed"] == {"seed0": 1, "seed1": 2, "seed2": 3, "seed3": 4, "seed4": 5}
    assert agg["last_episodes"] == 5000 and agg["episodes_per_snapshot"] == 200
    # paired with the final policies of exactly the seeds with snapshots (seed5 has none: left out)
    final = {f"seed{i}": {g: _metrics(h) for g in GEOMETRIES} for i, h in enumerate([1.0, 0.0, 0.0, 0.0, 0.0, 1.0])}
    paired = snapshot_aggregate({"seeds": seeds, "last_episodes": 5000, "episodes": 200}, final)
    assert paired["final_same_seeds"]["hard"]["seeds"] == 5 and paired["final_same_seeds"]["hard"]["success_rate"] == 0.2
    assert paired["hard"] == agg["hard"] and "final_same_seeds" not in agg


def test_paper_reference_is_the_printed_table():
    paper = paper_reference()
    assert paper["full"]["success"] == 100.0 and paper["full"]["generalization"] == 74.0
    assert paper["no_dueling"]["success"] == 71.2 and paper["no_stacking"]["success"] == 0.0


def test_probability_of_improvement_counts_pairs_and_ties():
    x = np.array([[1.0, 1.0], [1.0, 0.9], [0.8, 1.0]])  # [runs, tasks]
    y = np.array([[0.9, 1.0], [0.5, 0.9]])
    # task 0: each 1.0 beats 0.9 and 0.5 (4 wins), 0.8 beats 0.5 only (1): 5 of 6 pairs;
    # task 1: each 1.0 ties 1.0 (½) and beats 0.9 (1), 0.9 loses to 1.0 and ties 0.9 (½): 3.5 of 6
    p, (lo, hi) = probability_of_improvement(x, y, reps=200)
    assert p == pytest.approx((5 / 6 + 3.5 / 6) / 2)
    assert 0.0 <= lo <= p <= hi <= 1.0
    assert probability_of_improvement(y, y, reps=50)[0] == pytest.approx(0.5)
