"""Evaluation, in one place: the evaluator (`evaluator`: greedy episodes vmapped in one compiled rollout → metrics
with Wilson intervals, the fixed keys, what "solved" means), the platoon grid over sizes, topologies, laws and
channels (`platoon`), and the frequency-domain string-stability analysis of the follower laws (`string_stability`).

    from lfjax.evaluation import evaluate, is_solved, EVAL_KEY    # lfjax.evaluate is the same function
"""

from lfjax.evaluation.evaluator import (
    CLEAN_TEST_KEY,
    EVAL_KEY,
    SOLVED_EPISODES,
    SOLVED_GEOMETRIES,
    SOLVED_SUCCESS,
    VALIDATION_KEY,
    episode_distribution,
    evaluate,
    evaluate_many,
    is_solved,
    record_episode,
    wilson_interval,
)

__all__ = ["CLEAN_TEST_KEY", "EVAL_KEY", "SOLVED_EPISODES", "SOLVED_GEOMETRIES", "SOLVED_SUCCESS", "VALIDATION_KEY",
           "episode_distribution", "evaluate", "evaluate_many", "is_solved", "record_episode", "wilson_interval"]
