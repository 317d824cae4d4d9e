"""Aggregating evaluation results across seeds, and the paper's reference numbers.

Per row of Table 2 and per geometry: the mean over seeds and the interquartile mean (IQM), which one lucky or
unlucky seed moves less than the mean, each with rliable's stratified-bootstrap 95% interval across seeds
(Agarwal et al. 2021). `snapshot_aggregate` does the same for a row's last policy snapshots
(`scripts/score_snapshots.py`), so that one lucky or unlucky final checkpoint cannot decide a row.
`performance_profiles` gives, per row, the fraction of (seed, geometry) runs whose success exceeds each
threshold τ, with bootstrap bands.
"""

from __future__ import annotations

import contextlib
import json
from pathlib import Path

import numpy as np

from lfjax.env import geometry as geo

GEOMETRIES = geo.GEOMETRIES
RATE_KEYS = ("success_rate", "collision_rate", "timeout_rate", "collision_leader_rate", "collision_follower_rate",
             "collision_robots_rate", "time_to_goal_mean", "final_distance_mean")
PAPER_FILE = Path(__file__).parent / "data" / "paper_table2.json"


def paper_reference() -> dict:
    """The paper's own numbers (Table 2, Hard; §5.2) per row, as printed."""
    return json.loads(PAPER_FILE.read_text())["rows"]


@contextlib.contextmanager
def _global_numpy_seed(seed: int):
    """rliable draws its resampling indices from numpy's global generator (its `random_state` argument does not
    reach them), so its bootstraps are seeded there; the caller's global state is put back afterwards."""
    saved = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(saved)


def _intervals(scores: np.ndarray, aggregate_fn, reps: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A vector-valued aggregate over `scores` [runs, tasks]: its point estimate [K] and 95% percentile interval
    [2, K] from rliable's stratified bootstrap (runs resampled within each task). One call bootstraps every
    component at once: rliable's cost is a Python loop over the resamples, not the aggregate."""
    from rliable import library as rly

    with _global_numpy_seed(seed):
        point, interval = rly.get_interval_estimates({"row": np.asarray(scores, float)}, aggregate_fn,
                                                     method="percentile", reps=reps)
    return np.asarray(point["row"], float), np.asarray(interval["row"], float)


def _column_means(x: np.ndarray) -> np.ndarray:
    return x.mean(axis=0)  # [runs, K] → [K]


def _column_iqms(x: np.ndarray) -> np.ndarray:
    """[runs, K] → each column's interquartile mean, [K]: rliable's `aggregate_iqm` (scipy's `trim_mean` with
    a quarter cut at each end) as a sort and a slice, ≈ 20× cheaper per resample."""
    n = x.shape[0]
    cut = int(0.25 * n)
    return np.sort(x, axis=0)[cut:n - cut].mean(axis=0)


def _column_iqms_and_iqm(x: np.ndarray) -> np.ndarray:
    """[runs, tasks] → each task's IQM over runs, then the IQM over all (run, task) scores: [tasks + 1]."""
    return np.append(_column_iqms(x), _column_iqms(x.reshape(-1, 1)))


def mean_ci(values: list[float], reps: int = 5_000, seed: int = 0) -> list[float] | None:
    """95% interval of the mean across seeds, rliable's stratified bootstrap (None without values)."""
    v = np.asarray([x for x in values if x is not None], float)
    if v.size == 0:
        return None
    return _intervals(v.reshape(-1, 1), _column_means, reps, seed)[1][:, 0].tolist()


def iqm_ci(scores: np.ndarray, reps: int = 5_000, seed: int = 0) -> tuple[float, list[float]]:
    """IQM of `scores` [runs, tasks] and its stratified-bootstrap 95% interval (rliable; runs resampled within
    each task). With fewer than 4 runs the IQM trims nothing useful, but the numbers stay defined."""
    scores = np.asarray(scores, float).reshape(len(scores), -1)  # [runs, tasks]
    point, interval = _intervals(scores, _column_iqms_and_iqm, reps, seed)
    return float(point[-1]), interval[:, -1].tolist()


def aggregate(per_seed: dict[str, dict], reps: int = 5_000, seed: int = 0) -> dict:
    """Per geometry: mean and bootstrap interval across seeds of every rate, and the IQM of success with its
    stratified-bootstrap interval; over all four geometries: mean success and its IQM (geometries as tasks).
    Every interval comes from rliable; the metrics every seed has share one bootstrap call, and so do the IQMs."""
    seeds = list(per_seed.values())
    columns = [(g, k) for g in GEOMETRIES for k in RATE_KEYS]
    values = {c: [m[c[0]][c[1]] for m in seeds] for c in columns}
    complete = [c for c in columns if None not in values[c]]  # e.g. time to goal is None where no episode succeeded
    grid = np.array([values[c] for c in complete]).T  # [seeds, K]
    interval = _intervals(grid, _column_means, reps, seed)[1] if complete else np.zeros((2, 0))
    ci = {c: interval[:, i].tolist() for i, c in enumerate(complete)}
    success = np.array([values[(g, "success_rate")] for g in GEOMETRIES], float).T  # [seeds, 4]
    iqm_point, iqm_interval = _intervals(success, _column_iqms_and_iqm, reps, seed)
    agg = {}
    for j, g in enumerate(GEOMETRIES):
        out = {"seeds": len(seeds), "episodes_per_seed": seeds[0][g]["num_episodes"]}
        for k in RATE_KEYS:
            vals = [x for x in values[(g, k)] if x is not None]
            out[k] = float(np.mean(vals)) if vals else None
            out[k + "_ci95_seeds"] = ci[(g, k)] if (g, k) in ci else mean_ci(vals, reps, seed)
        out["success_rate_iqm"], out["success_rate_iqm_ci95"] = float(iqm_point[j]), iqm_interval[:, j].tolist()
        agg[g] = out
    agg["global_success_rate"] = float(np.mean([agg[g]["success_rate"] for g in GEOMETRIES]))
    agg["global_success_iqm"], agg["global_success_iqm_ci95"] = float(iqm_point[-1]), iqm_interval[:, -1].tolist()
    return agg


def snapshot_aggregate(snapshots_eval: dict, final_per_seed: dict[str, dict] | None = None) -> dict:
    """Per geometry scored by `scripts/score_snapshots.py` (Hard and fresh geometries): each seed's mean success
    over its last snapshots, then across seeds their mean and their IQM, each with rliable's interval; plus the
    scoring window and how many snapshots each seed contributed. With `final_per_seed` (the row's final-policy
    evaluations, `aggregate`'s input), also `final_same_seeds`: the same statistics of the final policies of
    exactly the seeds with snapshots, so final and snapshots compare seed for seed where a row's first seeds
    were trained without snapshots."""
    seeds = snapshots_eval["seeds"]
    out = {"last_episodes": snapshots_eval["last_episodes"], "episodes_per_snapshot": snapshots_eval["episodes"],
           "snapshots_per_seed": {s: len(d["snapshots"]) for s, d in seeds.items()}}
    for g in geo.SOLVED_GEOMETRIES:
        means = [d[f"{g}_mean"] for d in seeds.values()]  # [seeds]
        iqm, iqm_ci95 = iqm_ci(np.array(means))
        out[g] = {"seeds": len(means), "success_rate": float(np.mean(means)),
                  "success_rate_ci95_seeds": mean_ci(means), "success_rate_iqm": iqm,
                  "success_rate_iqm_ci95": iqm_ci95}
    if final_per_seed is not None:
        final = aggregate({s: final_per_seed[s] for s in seeds})
        out["final_same_seeds"] = {g: {k: final[g][k] for k in ("seeds", "success_rate", "success_rate_ci95_seeds",
                                                                 "success_rate_iqm", "success_rate_iqm_ci95")}
                                   for g in geo.SOLVED_GEOMETRIES}
    return out


def probability_of_improvement(x: np.ndarray, y: np.ndarray, reps: int = 2_000, seed: int = 0
                               ) -> tuple[float, list[float]]:
    """P(X > Y): the probability that a run of row X scores above a run of row Y on a task (ties count half),
    averaged over tasks, with its stratified-bootstrap 95% interval (rliable; x [runs_x, tasks], y [runs_y, tasks])."""
    from rliable import library as rly
    from rliable import metrics

    with _global_numpy_seed(seed):
        point, interval = rly.get_interval_estimates({"x,y": (np.asarray(x, float), np.asarray(y, float))},
                                                     metrics.probability_of_improvement, reps=reps)
    return float(point["x,y"]), np.asarray(interval["x,y"], float).reshape(-1).tolist()


def performance_profiles(per_row: dict[str, np.ndarray], taus: np.ndarray, reps: int = 2_000
                         ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Per row ({name: [runs, tasks] success}), the fraction of runs with success > τ for each τ, and its
    bootstrap 95% band (rliable's `create_performance_profile`)."""
    from rliable import library as rly

    with _global_numpy_seed(0):
        return rly.create_performance_profile({k: np.asarray(v, float) for k, v in per_row.items()}, taus, reps=reps)


__all__ = ["GEOMETRIES", "aggregate", "iqm_ci", "mean_ci", "paper_reference", "performance_profiles",
           "probability_of_improvement", "snapshot_aggregate"]
