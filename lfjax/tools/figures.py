"""What `scripts/make_figures.py` and `lfjax figures` run, flags included: the evaluations and the training
summaries (`lfjax.tools.table_rows` says which rows and their labels, `lfjax.tools.table2` writes the Markdown,
`lfjax.tools.figure_plots` draws the figures). The script's own text:

Regenerate every table and figure of the reproduction from committed files only.

Inputs: results/runs/<variant>/seed<k>/{policy.msgpack, log.jsonl.gz} (trained policies, params only) and the
baseline controllers. Outputs: results/table2.json, results/table2.md, results/figures/{fig3_success.png,
learning_curves.png}. Every policy is re-evaluated with the fixed evaluation key (cached per policy file
hash in results/eval_cache/, so a rerun with unchanged policies is fast). Each row's label and group (which
figure panel and table block it is in) are `run.label` and `run.group` of its configs/<variant>.yaml (or of
the run folder's variant.yaml, for a row trained from another config with a command-line flag).

    python scripts/make_figures.py [--episodes 500] [--variants full,no_per]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from lfjax.analysis import GEOMETRIES, aggregate, paper_reference, snapshot_aggregate
from lfjax.monitor import log_file, read_log
from lfjax.tools import table_rows
from lfjax.tools.figure_plots import draw_figures
from lfjax.tools.table2 import render_markdown
from lfjax.tools.table_rows import PAPER_GROUP, ROOT, _group, reported_variants, variant_meta

CONTROLLERS = ("waypoint", "apf", "random")
# The rows of the PER claim (episodes to the reward plateau, with and without PER).
PER_CLAIM_ROWS = ("full", "full_snapshots", "full_beta1", "full_lr_quarter", "no_per")


def _file_hash(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16]


EVALUATED: list[float] = []  # seconds of each evaluation this call made (a cached policy adds none)


def evaluate_cached(name: str, make_policy, cache_key: str, episodes: int) -> dict:
    """Every geometry's metrics of one policy under the evaluation key, cached per policy file hash in
    results/eval_cache/ with the command, commit and CPU that evaluated it (an older cache without them is
    evaluated again)."""
    import lfjax
    from lfjax.provenance import stamp

    cache = table_rows.RESULTS / "eval_cache" / f"{name}_{cache_key}_{episodes}.json"
    if cache.is_file():
        data = json.loads(cache.read_text())
        if "results" in data and all(data.get(k) for k in ("command", "git_commit", "cpu")):
            return data["results"]
    t = time.time()
    policy = make_policy()
    out = {g: lfjax.evaluate(policy, g, num_episodes=episodes) for g in GEOMETRIES}
    EVALUATED.append(time.time() - t)
    cache.parent.mkdir(parents=True, exist_ok=True)
    payload = {**stamp(f"python scripts/make_figures.py --episodes {episodes} (evaluating {name})"), "policy": name,
               "policy_sha256_16": cache_key, "episodes": episodes, "eval_wall_s": round(EVALUATED[-1], 2),
               "results": out}
    cache.write_text(json.dumps(payload, indent=1) + "\n")
    return out


def trained_at(run: Path) -> dict:
    """The commits and CPUs that trained a run's policies, from its run records (run.json, run_seeds*.json, or
    seed<k>/run.json where each seed was trained alone)."""
    commits, cpus = [], []
    for rec in sorted(run.glob("run*.json")) + sorted(run.glob("seed*/run.json")):  # bench_solve keeps one per seed
        meta = json.loads(rec.read_text())
        for leg in [meta, *meta.get("resumes", [])]:
            c, cpu = leg.get("git_commit"), (leg.get("cpu") or "").split(";")[0]
            if c and c[:10] not in commits:
                commits.append(c[:10])
            if cpu and cpu not in cpus:
                cpus.append(cpu)
    return {"git_commits": commits, "cpus": cpus}


def plateau_episode(log: list[dict], frac: float = 0.95) -> dict | None:
    """First episode count at which the running return reaches `frac` of its final plateau (mean of the last
    10% of chunks), measured from the initial return; with both returns, so a plateau at a failing level (a
    seed that never learns reaches it at once) reads as what it is."""
    ret = np.array([r["return_window"] for r in log], float)
    eps = np.array([r["episodes"] for r in log])
    if ret.size < 10:
        return None
    final = ret[-max(ret.size // 10, 1):].mean()
    start = ret[0]
    level = start + frac * (final - start)
    hit = np.flatnonzero(ret >= level) if final >= start else np.flatnonzero(ret <= level)
    return {"episode": int(eps[hit[0]]) if hit.size else None,
            "start_return": round(float(start), 1), "plateau_return": round(float(final), 1)}


def first_episode_at(log: list[dict], level: float = 0.8) -> int | None:
    """First episode count at which the training success over the last 100 episodes reaches `level`; None if
    it never does. A second reading of "how fast", one a seed that never learns cannot pass."""
    hit = [r["episodes"] for r in log if r["success_window"] >= level]
    return hit[0] if hit else None


def phase_summary(log: list[dict]) -> dict:
    """Per curriculum phase of one training log: the best training success window (and the episode count of
    its chunk) and the median over the phase of each chunk's mean replayed Q (chunks that updated); then the
    final window and the first 80% window. The per-seed phase tables of the run READMEs are these numbers."""
    out = {}
    for phase in sorted({r["phase"] for r in log}):
        rows = [r for r in log if r["phase"] == phase]
        best = max(rows, key=lambda r: r["success_window"])
        q = [r["q_mean"] for r in rows if r.get("updated", 0) > 0]
        out[str(phase)] = {"best_success_window": round(best["success_window"], 3), "best_at_episode": best["episodes"],
                           "median_q": round(float(np.median(q)), 1) if q else None,
                           "episodes": [rows[0]["episodes"], rows[-1]["episodes"]]}
    return {"phases": out, "final_success_window": round(log[-1]["success_window"], 3),
            "first_80pct_episode": first_episode_at(log)}


def main(argv: list[str] | None = None, prog: str = "lfjax figures") -> int:
    """The flags of `scripts/make_figures.py` (and `lfjax figures`) → the tables and figures, the Markdown printed."""
    ap = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n", 1)[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=500)
    ap.add_argument("--variants", default=None, help="comma-separated subset (default: every results/runs/*)")
    ap.add_argument("--results", default=str(ROOT / "results"), help="results directory (default: results/)")
    args = ap.parse_args(argv)
    command = (f"python scripts/make_figures.py --episodes {args.episodes}"
               + (f" --results {args.results}" if Path(args.results) != ROOT / "results" else ""))
    print(make_figures(Path(args.results), args.episodes, args.variants.split(",") if args.variants else None, command))
    return 0


def make_figures(results: Path, episodes: int, only: list[str] | None, command: str) -> str:
    """Evaluate every reported row of `results`/runs (`only`: those named) and the controllers, write
    table2.json, table2.md and the figures under `results` → the Markdown."""
    from lfjax.provenance import git_commit, host_cpu

    t_start = time.time()
    table_rows.RESULTS = results  # where variant_meta and the evaluation cache look
    EVALUATED.clear()  # a second call in one process starts afresh, as a second run of the script does
    variant_meta.cache_clear()
    runs = results / "runs"
    variants = reported_variants(runs, only)
    table = {"variants": {}, "controllers": {}, "paper": paper_reference(), "episodes": episodes,
             "command": command, "git_commit": git_commit(), "cpu": host_cpu(),
             "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    table["variants"], logs = evaluate_variants(runs, variants, episodes)
    table["controllers"] = evaluate_controllers(episodes)
    table |= training_claims(logs)
    results.mkdir(exist_ok=True)
    table["wall_s"] = round(time.time() - t_start, 1)  # this call, its evaluations included
    table["evaluated_this_call"] = len(EVALUATED)  # 0 when every policy's evaluation was cached
    (results / "table2.json").write_text(json.dumps(table, indent=1) + "\n")
    (results / "table2.md").write_text(render_markdown(table))
    draw_figures(table, logs, results / "figures")
    return (results / "table2.md").read_text()


def evaluate_variants(runs: Path, variants: list[str], episodes: int) -> tuple[dict, dict]:
    """Each variant's seeds evaluated (cached), aggregated, with where they were trained and their snapshots'
    scores → (the table's "variants", the training logs to draw: {variant: {seed: log}})."""
    import lfjax

    rows: dict = {}
    logs: dict = {}
    for v in variants:
        per_seed = {}
        for seed_dir in sorted((runs / v).glob("seed*")):
            pf = seed_dir / "policy.msgpack"
            if not pf.is_file():
                continue
            per_seed[seed_dir.name] = evaluate_cached(f"{v}_{seed_dir.name}", lambda p=seed_dir: lfjax.load_policy(p),
                                                      _file_hash(pf), episodes)
            # A validation-selected seed (selection.json) carries its source run's log: that curve is drawn once.
            if log_file(seed_dir) is not None and not (seed_dir / "selection.json").is_file():
                logs.setdefault(v, {})[seed_dir.name] = read_log(seed_dir)
        if per_seed:
            rows[v] = {"per_seed": per_seed, "aggregate": aggregate(per_seed), "trained_at": trained_at(runs / v)}
            snaps = runs / v / "snapshots_eval.json"
            if snaps.is_file():  # the row's last policy snapshots, scored by scripts/score_snapshots.py
                rows[v]["snapshots"] = snapshot_aggregate(json.loads(snaps.read_text()), per_seed)
    return rows, logs


def evaluate_controllers(episodes: int) -> dict:
    """The baseline controllers' metrics per geometry (cached)."""
    from lfjax.baselines import APFController, RandomPolicy, WaypointController

    makers: tuple[tuple[str, Callable], ...] = (("waypoint", WaypointController), ("apf", APFController),
                                                ("random", RandomPolicy))
    return {c: evaluate_cached(c, make, "controller", episodes) for c, make in makers}


def training_claims(logs: dict) -> dict:
    """From the training logs: the PER claim (episodes to the reward plateau and to 80% training success, with
    and without PER) and every paper-protocol seed's training per curriculum phase."""
    per_claim = {v: {s: plateau_episode(lg) for s, lg in logs[v].items()} for v in PER_CLAIM_ROWS if v in logs}
    return {"per_plateau_episodes": per_claim,
            "per_episodes_to_80pct_success": {v: {s: first_episode_at(lg) for s, lg in logs[v].items()}
                                              for v in per_claim},
            "training_phases": {v: {s: phase_summary(lg) for s, lg in logs[v].items()} for v in logs
                                if _group(v) == PAPER_GROUP}}
