"""Aggregating evaluation results across seeds, and the paper's reference numbers.

Per row of Table 2 and per geometry: the mean over seeds and the interquartile mean (IQM), which one lucky or
unlucky seed moves less than the mean, each with rliable's stratified-bootstrap 95% interval across seeds
(Agarwal et al. 2021). `snapshot_aggregate` does the same for a row's
last policy snapshots (`scripts/score_snapshots.py`), so that one lucky or unlucky final checkpoint cannot
decide a row. `performance_profiles` gives, per row, the fraction of (seed, geometry) runs whose success
exceeds each threshold τ, with bootstrap bands.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np

GEOMETRIES = ("easy", "medium", "hard", "generalization")
RATE_KEYS = ("success_rate", "collision_rate", "timeout_rate", "collision_leader_rate", "collision_follower_rate",
             "collision_robots_rate", "time_to_goal_mean", "final_distance_mean")
PAPER_FILE = Path(__file__).parent / "data" / "paper_table2.json"


def paper_reference() -> dict:
    """The paper's own numbers (Table 2, Hard; §5.2) per row, as printed."""
    return json.loads(PAPER_FILE.read_text())["rows"]


def _interval(scores: np.ndarray, aggregate_fn, reps: int, seed: int) -> tuple[float, list[float]]:
    """A point estimate of `aggregate_fn` over `scores` [runs, tasks] and its 95% percentile interval from
    rliable's stratified bootstrap (runs resampled within each task)."""
    from rliable import library as rly

    with warnings.catch_warnings():  # arch (under rliable) deprecates the RandomState that makes this seeded
        warnings.filterwarnings("ignore", message="random_state is deprecated", category=FutureWarning)
        point, interval = rly.get_interval_estimates(
            {"row": scores}, lambda x: np.array([aggregate_fn(x)]), method="percentile", reps=reps,
            random_state=np.random.RandomState(seed))
    return float(point["row"][0]), [float(interval["row"][0][0]), float(interval["row"][1][0])]


def mean_ci(values: list[float], reps: int = 5_000, seed: int = 0) -> list[float] | None:
    """95% interval of the mean across seeds, rliable's stratified bootstrap (None without values)."""
    from rliable import metrics

    v = np.asarray([x for x in values if x is not None], float)
    if v.size == 0:
        return None
    return _interval(v.reshape(-1, 1), metrics.aggregate_mean, reps, seed)[1]


def iqm_ci(scores: np.ndarray, reps: int = 5_000, seed: int = 0) -> tuple[float, list[float]]:
    """IQM of `scores` [runs, tasks] and its stratified-bootstrap 95% interval (rliable; runs resampled within
    each task). With fewer than 4 runs the IQM trims nothing useful, but the numbers stay defined."""
    from rliable import metrics

    scores = np.asarray(scores, float).reshape(len(scores), -1)  # [runs, tasks]
    return _interval(scores, metrics.aggregate_iqm, reps, seed)


def aggregate(per_seed: dict[str, dict]) -> dict:
    """Per geometry: mean and bootstrap interval across seeds of every rate, and the IQM of success with its
    stratified-bootstrap interval; over all four geometries: mean success and its IQM (geometries as tasks)."""
    agg = {}
    for g in GEOMETRIES:
        rows = [m[g] for m in per_seed.values()]
        out = {"seeds": len(rows), "episodes_per_seed": rows[0]["num_episodes"]}
        for k in RATE_KEYS:
            vals = [r[k] for r in rows if r[k] is not None]
            out[k] = float(np.mean(vals)) if vals else None
            out[k + "_ci95_seeds"] = mean_ci(vals)
        out["success_rate_iqm"], out["success_rate_iqm_ci95"] = iqm_ci(np.array([r["success_rate"] for r in rows]))
        agg[g] = out
    agg["global_success_rate"] = float(np.mean([agg[g]["success_rate"] for g in GEOMETRIES]))
    grid = np.array([[m[g]["success_rate"] for g in GEOMETRIES] for m in per_seed.values()])  # [seeds, 4]
    agg["global_success_iqm"], agg["global_success_iqm_ci95"] = iqm_ci(grid)
    return agg


def snapshot_aggregate(snapshots_eval: dict) -> dict:
    """Per geometry scored by `scripts/score_snapshots.py` (Hard and fresh geometries): each seed's mean success
    over its last snapshots, then across seeds their mean with a bootstrap interval and their IQM with rliable's
    interval; plus the scoring window and how many snapshots each seed contributed."""
    seeds = snapshots_eval["seeds"]
    out = {"last_episodes": snapshots_eval["last_episodes"], "episodes_per_snapshot": snapshots_eval["episodes"],
           "snapshots_per_seed": {s: len(d["snapshots"]) for s, d in seeds.items()}}
    for g in ("hard", "generalization"):
        means = [d[f"{g}_mean"] for d in seeds.values()]  # [seeds]
        iqm, iqm_ci95 = iqm_ci(np.array(means))
        out[g] = {"seeds": len(means), "success_rate": float(np.mean(means)),
                  "success_rate_ci95_seeds": mean_ci(means), "success_rate_iqm": iqm,
                  "success_rate_iqm_ci95": iqm_ci95}
    return out


def performance_profiles(per_row: dict[str, np.ndarray], taus: np.ndarray, reps: int = 2_000
                         ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Per row ({name: [runs, tasks] success}), the fraction of runs with success > τ for each τ, and its
    bootstrap 95% band (rliable's `create_performance_profile`)."""
    from rliable import library as rly

    np.random.seed(0)  # rliable's profile bootstrap draws from numpy's global generator
    return rly.create_performance_profile({k: np.asarray(v, float) for k, v in per_row.items()}, taus, reps=reps)


__all__ = ["GEOMETRIES", "aggregate", "iqm_ci", "mean_ci", "paper_reference", "performance_profiles",
           "snapshot_aggregate"]
