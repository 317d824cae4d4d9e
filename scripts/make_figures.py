#!/usr/bin/env python
"""Regenerate every table and figure of the reproduction from committed files only.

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
import functools
import hashlib
import json
import time
from pathlib import Path

import numpy as np
import yaml

from lfjax.analysis import GEOMETRIES, aggregate, paper_reference, performance_profiles, snapshot_aggregate
from lfjax.monitor import log_file, read_log

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
# A row's label and group are data: `run.label` and `run.group` in configs/<variant>.yaml, or the run folder's
# variant.yaml where the row has no config of its own (`variant_meta`). The
# groups this script lays out: the paper-protocol rows (their own figure panels and phase table), the PQN block.
PAPER_GROUP, PQN_GROUP = "paper protocol", "PQN"
# The order of the rows in every table and figure (a variant not listed follows, by name): the paper's protocol,
# each row beside its diagnostics and redraw, then the PQN rows, each beside its retrain with snapshots.
ROW_ORDER = ["full", "full_snapshots", "full_beta1", "full_lr_quarter", "no_dueling", "no_dueling_beta1", "no_per",
             "no_stacking", "no_golden_ratio", "vanilla_dqn", "vanilla_dqn_no_layernorm", "no_layernorm",
             "no_curriculum", "full_goal_target", "pqn", "pqn_budget", "pqn_snapshots"] + [
    r for v in ("pqn_no_stacking", "pqn_uniform_actions", "pqn_plain_head", "pqn_no_layernorm", "pqn_curriculum")
    for r in (v, f"{v}_snapshots")]
# Footnotes of Table 2. Diagnostics: protocol runs that test an explanation of a paper row.
DIAGNOSTIC = {"full_beta1": "PER with β = 1 throughout: is Full's β schedule what breaks it?",
              "full_lr_quarter": "Full with Adam's lr at a quarter (1.25e-4), as Schaul et al. ran PER: is it the β "
                                 "bias or the step size?",
              "no_dueling_beta1": "No Dueling with β = 1 throughout: the plain head against full_beta1's dueling head",
              "vanilla_dqn_no_layernorm": "vanilla DQN without LayerNorm: is our LayerNorm trunk why vanilla DQN "
                                          "beats the paper's?"}
# Paper rows drawn a second time (new seeds, another machine), listed beside the first draw.
REDRAWN = {"full_snapshots": "Full retrained: a second draw of 5 seeds on the AMD machine with a policy snapshot "
                             "every 10 chunks (configs/full.yaml with --snapshot-every 10)"}
# The "changes" column of the PQN block (configs/pqn*.yaml: the paper's ablations under the second learner).
PQN_ABLATES = {"pqn": "– (validated every chunk, the best kept, stopped once solved)",
               "pqn_budget": "the same training to the budget, the last step kept (the default before validation)",
               "pqn_no_stacking": "No Stacking (1 frame)",
               "pqn_uniform_actions": "No Golden Ratio (uniform table)", "pqn_plain_head": "No Dueling (plain head)",
               "pqn_no_layernorm": "no LayerNorm", "pqn_curriculum": "the paper's curriculum added"}
# Each row retrained as 5 vmapped seeds on the AMD machine with a snapshot every 20 rollouts, to score it over its last snapshots.
RETRAINED = " (retrained: 5 vmapped seeds on the AMD machine, a snapshot every 20 rollouts)"
PQN_ABLATES |= {f"{v}_snapshots": ("the pqn_budget recipe" if v == "pqn" else a) + RETRAINED
                for v, a in list(PQN_ABLATES.items()) if v != "pqn_budget"}
# A run no shipped config describes (a validation-selected copy, scripts/select_policy.py) is one of ours.
UNCONFIGURED = ("{name} (ours)", "ours")
CONTROLLERS = ("waypoint", "apf", "random")


def _file_hash(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16]


EVALUATED: list[float] = []  # seconds of each evaluation this call made (a cached policy adds none)


def evaluate_cached(name: str, make_policy, cache_key: str, episodes: int) -> dict:
    """Every geometry's metrics of one policy under the evaluation key, cached per policy file hash in
    results/eval_cache/ with the command, commit and CPU that evaluated it (an older cache without them is
    evaluated again)."""
    import lfjax
    from lfjax.provenance import stamp

    cache = RESULTS / "eval_cache" / f"{name}_{cache_key}_{episodes}.json"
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


def main() -> None:
    global RESULTS
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=500)
    ap.add_argument("--variants", default=None, help="comma-separated subset (default: every results/runs/*)")
    ap.add_argument("--results", default=str(ROOT / "results"), help="results directory (default: results/)")
    args = ap.parse_args()
    RESULTS = Path(args.results)

    t_start = time.time()
    import lfjax
    from lfjax.baselines import APFController, RandomPolicy, WaypointController
    from lfjax.provenance import git_commit, host_cpu

    runs = RESULTS / "runs"
    variants = reported_variants(runs, args.variants.split(",") if args.variants else None)
    table = {"variants": {}, "controllers": {}, "paper": paper_reference(), "episodes": args.episodes,
             "command": f"python scripts/make_figures.py --episodes {args.episodes}"
                        + (f" --results {args.results}" if Path(args.results) != ROOT / "results" else ""),
             "git_commit": git_commit(), "cpu": host_cpu(),
             "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    logs = {}
    for v in variants:
        per_seed = {}
        for seed_dir in sorted((runs / v).glob("seed*")):
            pf = seed_dir / "policy.msgpack"
            if not pf.is_file():
                continue
            per_seed[seed_dir.name] = evaluate_cached(f"{v}_{seed_dir.name}", lambda p=seed_dir: lfjax.load_policy(p),
                                                      _file_hash(pf), args.episodes)
            # A validation-selected seed (selection.json) carries its source run's log: that curve is drawn once.
            if log_file(seed_dir) is not None and not (seed_dir / "selection.json").is_file():
                logs.setdefault(v, {})[seed_dir.name] = read_log(seed_dir)
        if per_seed:
            table["variants"][v] = {"per_seed": per_seed, "aggregate": aggregate(per_seed), "trained_at": trained_at(runs / v)}
            snaps = runs / v / "snapshots_eval.json"
            if snaps.is_file():  # the row's last policy snapshots, scored by scripts/score_snapshots.py
                table["variants"][v]["snapshots"] = snapshot_aggregate(json.loads(snaps.read_text()), per_seed)
    for c, make in (("waypoint", WaypointController), ("apf", APFController), ("random", RandomPolicy)):
        table["controllers"][c] = evaluate_cached(c, make, "controller", args.episodes)
    # The PER claim: episodes to the reward plateau, with and without PER.
    per_claim = {}
    for v in ("full", "full_snapshots", "full_beta1", "full_lr_quarter", "no_per"):
        if v in logs:
            per_claim[v] = {s: plateau_episode(lg) for s, lg in logs[v].items()}
    table["per_plateau_episodes"] = per_claim
    table["per_episodes_to_80pct_success"] = {v: {s: first_episode_at(lg) for s, lg in logs[v].items()}
                                              for v in per_claim}
    table["training_phases"] = {v: {s: phase_summary(lg) for s, lg in logs[v].items()} for v in logs
                                if _group(v) == PAPER_GROUP}

    RESULTS.mkdir(exist_ok=True)
    table["wall_s"] = round(time.time() - t_start, 1)  # this call, its evaluations included
    table["evaluated_this_call"] = len(EVALUATED)  # 0 when every policy's evaluation was cached
    (RESULTS / "table2.json").write_text(json.dumps(table, indent=1) + "\n")
    (RESULTS / "table2.md").write_text(render_markdown(table))
    draw_figures(table, logs)
    print((RESULTS / "table2.md").read_text())


def reported_variants(runs: Path, only: list[str] | None = None) -> list[str]:
    """The variants (folders of `runs`) the tables report, in row order (`ROW_ORDER`, then the rest by name);
    `only` keeps those named. Platoon leaders solve another task (N followers, its own success mode):
    results/platoon/ scores them."""
    if not runs.is_dir():
        return []
    folders = {p.name for p in runs.glob("*") if p.is_dir()}
    variants = [v for v in ROW_ORDER if v in folders] + sorted(folders - set(ROW_ORDER))
    return [v for v in variants if (only is None or v in only) and _num_followers(runs / v) == 1]


@functools.cache
def variant_meta(name: str) -> tuple[str, str]:
    """(label, group) of a variant: `label` (empty: `name`) and `group` of its shipped config, the YAML of that
    name (`lfjax.config.config_dirs`: `$LFJAX_CONFIGS` first); else those of the run folder's `variant.yaml`
    (a row trained from another config with a command-line flag, e.g. `--snapshot-every`). A run's saved
    config.yaml is not read: runs saved before the fields existed lack them. Neither: `UNCONFIGURED`."""
    from lfjax.config import available_configs, load_config

    if name in available_configs():
        config = load_config(name)
        return config.run.label or config.run.name, config.run.group
    described = RESULTS / "runs" / name / "variant.yaml"
    if described.is_file():
        meta = yaml.safe_load(described.read_text())
        return meta.get("label") or name, meta.get("group", "")
    return UNCONFIGURED[0].format(name=name), UNCONFIGURED[1]


def _label(v: str) -> str:
    return variant_meta(v)[0]


def _group(v: str) -> str:
    return variant_meta(v)[1]


def _num_followers(run: Path) -> int:
    """env.num_followers of the run's resolved config (1 without a config)."""
    import yaml

    cfg = run / "config.yaml"
    return int((yaml.safe_load(cfg.read_text()) or {}).get("env", {}).get("num_followers", 1)) if cfg.is_file() else 1


def _pct(x, ci=None) -> str:
    if x is None:
        return "–"
    s = f"{100 * x:.1f}"
    if ci:
        s += f" [{100 * ci[0]:.1f}, {100 * ci[1]:.1f}]"
    return s


def _phase_cell(p: dict | None) -> str:
    if p is None:
        return "–"
    q = "–" if p["median_q"] is None else f"{p['median_q']:.0f}"
    return f"{_pct(p['best_success_window'])}% (ep {p['best_at_episode'] / 1000:.1f}k), Q {q}"


def render_markdown(table: dict) -> str:
    lines = ["# Table 2, reproduced", "",
             f"Generated by `{table['command']}` at commit `{table['git_commit'][:10]}` on {table['date']} "
             f"({table['cpu'].split(';')[0]}): every committed policy re-evaluated in today's world (each row's "
             "policies were trained at the commits in the last section). "
             f"{table['episodes']} greedy episodes per seed and geometry, fixed evaluation key, d_coll = 0.50. "
             "Ours: mean across seeds [rliable's stratified-bootstrap 95% interval across seeds]. Paper: as printed.", "",
             "## Hard (the paper's Table 2)", "",
             "| variant | seeds | ours: success % | ours: collision % | ours: time s | ours: final m "
             "| paper: success % | paper: collision % | paper: time s | paper: final m |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for v, d in table["variants"].items():
        a = d["aggregate"]["hard"]
        p = table["paper"].get(v, {})
        t = "–" if a["time_to_goal_mean"] is None else f"{a['time_to_goal_mean']:.1f}"
        lines.append(f"| {_label(v)} | {a['seeds']} | {_pct(a['success_rate'], a['success_rate_ci95_seeds'])} | "
                     f"{_pct(a['collision_rate'], a['collision_rate_ci95_seeds'])} | {t} | "
                     f"{a['final_distance_mean']:.2f} | {p.get('success', '–')} | {p.get('collision', '–')} | "
                     f"{p.get('time', '–')} | {p.get('final', '–')} |")
    for c, m in table["controllers"].items():
        h = m["hard"]
        t = "–" if h["time_to_goal_mean"] is None else f"{h['time_to_goal_mean']:.1f} ± {h['time_to_goal_std']:.1f}"
        lines.append(f"| {c} (controller) | – | {_pct(h['success_rate'], h['success_ci95'])} | "
                     f"{_pct(h['collision_rate'], h['collision_ci95'])} | {t} | {h['final_distance_mean']:.2f} | "
                     f"{table['paper'].get(c, {}).get('success', '–')} | – | – | – |")
    lines += ["", "## Success % per geometry (Fig. 3)", "",
              "| variant | easy | medium | hard | generalization | global |", "|---|---|---|---|---|---|"]
    for v, d in table["variants"].items():
        a = d["aggregate"]
        lines.append(f"| {_label(v)} | " + " | ".join(_pct(a[g]["success_rate"], a[g]["success_rate_ci95_seeds"])
                                             for g in GEOMETRIES) + f" | {_pct(a['global_success_rate'])} |")
    for c, m in table["controllers"].items():
        lines.append(f"| {c} (controller) | " + " | ".join(_pct(m[g]["success_rate"], m[g]["success_ci95"])
                                                           for g in GEOMETRIES)
                     + f" | {_pct(np.mean([m[g]['success_rate'] for g in GEOMETRIES]))} |")
    lines += ["", "Paper: Full generalization 74%; vanilla DQN 68% Easy, ≈34% global; APF 0% on passage configs.",
              "(ours): our own variants aimed at generalization (configs/<name>.yaml), not rows of the "
              "paper. Controllers: 95% Wilson interval over episodes."]
    lines += [f"(diagnostic) {v}: {why}" for v, why in DIAGNOSTIC.items() if v in table["variants"]]
    lines += [f"{v}: {why}" for v, why in REDRAWN.items() if v in table["variants"]] + [""]
    lines += ["## Interquartile mean across seeds (rliable)", "",
              "Success %: IQM over seeds [stratified-bootstrap 95% interval] (`lfjax.analysis.iqm_ci`, rliable); "
              "global: the four geometries as tasks. The IQM drops the best and worst quarter of seeds, so one "
              "lucky or unlucky seed moves it less than the mean (scipy's trim of 25%: with 3 seeds it trims nothing "
              "and equals the mean; with 5 it is the mean of the middle three).", "",
              "| variant | seeds | hard | generalization | global |", "|---|---|---|---|---|"]
    for v, d in table["variants"].items():
        a = d["aggregate"]
        lines.append(f"| {_label(v)} | {a['hard']['seeds']} | "
                     f"{_pct(a['hard']['success_rate_iqm'], a['hard']['success_rate_iqm_ci95'])} | "
                     f"{_pct(a['generalization']['success_rate_iqm'], a['generalization']['success_rate_iqm_ci95'])} | "
                     f"{_pct(a['global_success_iqm'], a['global_success_iqm_ci95'])} |")
    lines.append("")
    snap_rows = [v for v, d in table["variants"].items() if "snapshots" in d]
    if snap_rows:
        lines += ["## Final policies against their last snapshots", "",
                  "Success %, IQM over seeds [rliable's stratified-bootstrap 95% interval]. Final: each seed's final "
                  "policy (the rows above). Last snapshots: each seed's mean over its policy snapshots in its last "
                  "training episodes (`runs/<variant>/snapshots_eval.json`, `scripts/score_snapshots.py`, the "
                  "evaluation key), so one lucky or unlucky last checkpoint cannot decide the row. Rows trained "
                  "without snapshots are not listed; where only some seeds have them, both columns are over those "
                  "seeds (the seeds column: 5 of 8), so final and snapshots pair seed for seed; the tables above "
                  "give the final policies of every seed.", "",
                  "| variant | seeds | window: episodes (snapshots per seed) | hard: final | hard: last snapshots "
                  "| generalization: final | generalization: last snapshots |", "|---|---|---|---|---|---|---|"]
        for v in snap_rows:
            sn = table["variants"][v]["snapshots"]
            a = sn["final_same_seeds"]  # the final policies of the seeds with snapshots
            lo, hi = min(sn["snapshots_per_seed"].values()), max(sn["snapshots_per_seed"].values())
            n, n_snap = table["variants"][v]["aggregate"]["hard"]["seeds"], sn["hard"]["seeds"]
            seeds = n if n == n_snap else f"{n_snap} of {n}"  # seeds trained before snapshots existed have none
            lines.append(f"| {_label(v)} | {seeds} | last {sn['last_episodes']} "
                         f"({lo if lo == hi else f'{lo}–{hi}'}) | "
                         + " | ".join(f"{_pct(x[g]['success_rate_iqm'], x[g]['success_rate_iqm_ci95'])}"
                                      for g in ("hard", "generalization") for x in (a, sn)) + " |")
        lines.append("")
    pqn_rows = [v for v in table["variants"] if _group(v) == PQN_GROUP]
    if pqn_rows:
        lines += ["## Under PQN: the paper's ablations with the second learner", "",
                  "configs/pqn.yaml (parallel Q(λ), 3M env steps per seed, no curriculum) and one change each. "
                  "Success %, mean across seeds [rliable's stratified-bootstrap 95% interval]; per seed in table2.json.", "",
                  "| variant | changes | seeds | easy | medium | hard | generalization | hard: collision % |",
                  "|---|---|---|---|---|---|---|---|"]
        for v in pqn_rows:
            a = table["variants"][v]["aggregate"]
            lines.append(f"| {v} | {PQN_ABLATES.get(v, '')} | {a['hard']['seeds']} | "
                         + " | ".join(_pct(a[g]["success_rate"], a[g]["success_rate_ci95_seeds"]) for g in GEOMETRIES)
                         + f" | {_pct(a['hard']['collision_rate'])} |")
        lines.append("")
    if table.get("per_plateau_episodes"):
        lines += ["## PER: episodes to 95% of the final return plateau (return of the first chunk → mean of the last 10%)", ""]
        for v, d in table["per_plateau_episodes"].items():
            lines.append(f"- {v}: " + ", ".join(
                f"{s}: {e['episode']} (return {e['start_return']} → {e['plateau_return']})" for s, e in d.items() if e))
        lines += ["", "Episodes until the training success over the last 100 episodes first reaches 80% (– = never):", ""]
        for v, d in table["per_episodes_to_80pct_success"].items():
            lines.append(f"- {v}: " + ", ".join(f"{s}: {'–' if e is None else e}" for s, e in d.items()))
        lines.append("")
    if table.get("training_phases"):
        lines += ["## Training per curriculum phase (paper-protocol runs)", "",
                  "Per seed and phase, from `seed<k>/log.jsonl.gz`: the best training success window (last 100 "
                  "episodes) with the episode count where it occurred, and the median over the phase of the mean "
                  "replayed Q per chunk. Final: the last window. First 80%: the episode count of the first window at 80% or "
                  "more.", "",
                  "| variant | seed | phase 1 | phase 2 | phase 3 | final window | first 80% |", "|---|---|---|---|---|---|---|"]
        for v, d in table["training_phases"].items():
            for s, ps in d.items():
                cells = [_phase_cell(ps["phases"].get(phase)) for phase in ("1", "2", "3")]
                first = ps["first_80pct_episode"]
                lines.append(f"| {_label(v)} | {s} | " + " | ".join(cells) + f" | {_pct(ps['final_success_window'])}% | "
                             + ("never" if first is None else f"{first / 1000:.1f}k") + " |")
        lines.append("")
    lines += ["## Where each row's policies were trained", "",
              "From each run's records (`results/runs/<variant>/run*.json`): the commits and CPUs of its training "
              "legs. The evaluation above is today's, of these same policy files.", "",
              "| variant | trained at | CPU |", "|---|---|---|"]
    for v, d in table["variants"].items():
        t = d.get("trained_at", {})
        lines.append(f"| {_label(v)} | {', '.join(f'`{c}`' for c in t.get('git_commits', [])) or '–'} | "
                     f"{', '.join(t.get('cpus', [])) or 'not recorded'} |")
    lines.append("")
    return "\n".join(lines)


def draw_performance_profile(table: dict, path: Path) -> None:
    """Fraction of (seed, geometry) runs with greedy success > τ, per row, with rliable's bootstrap bands."""
    import matplotlib.pyplot as plt

    rows = {v: np.array([[m[g]["success_rate"] for g in GEOMETRIES] for m in d["per_seed"].values()])
            for v, d in table["variants"].items() if len(d["per_seed"]) >= 2}
    if not rows:
        return
    taus = np.linspace(0.0, 1.0, 51)
    profiles, bands = performance_profiles(rows, taus)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2), sharey=True)
    for ax, title, keep in ((axes[0], "the paper's protocol (DQN)", lambda v: _group(v) == PAPER_GROUP),
                            (axes[1], "ours (DQN variants, PQN rows)", lambda v: _group(v) != PAPER_GROUP)):
        for v in [v for v in rows if keep(v)]:
            line, = ax.plot(100 * taus, profiles[v], lw=1.4, label=f"{_label(v)} ({len(rows[v])})")
            ax.fill_between(100 * taus, bands[v][0], bands[v][1], color=line.get_color(), alpha=0.12)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("greedy success τ (%)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6.5, loc="lower left")
    axes[0].set_ylabel("fraction of (seed, geometry) runs with success > τ")
    fig.suptitle("Performance profiles over the four evaluation geometries (rliable; bands: 95% bootstrap)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def draw_figures(table: dict, logs: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = RESULTS / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    names = [_label(v) for v in table["variants"]] + [f"{c} (ctrl)" for c in table["controllers"]]
    # One row per policy (horizontal bars), so every label is readable and the figure stays under 2000 px.
    fig, ax = plt.subplots(figsize=(8.5, 1.2 + 0.36 * len(names)))
    height = 0.8 / len(GEOMETRIES)
    colours = plt.get_cmap("tab10")
    for j, g in enumerate(GEOMETRIES):
        means, lo, hi = [], [], []
        for d in table["variants"].values():
            a = d["aggregate"][g]
            ci = a["success_rate_ci95_seeds"] or [a["success_rate"]] * 2
            means.append(a["success_rate"])
            lo.append(a["success_rate"] - ci[0])
            hi.append(ci[1] - a["success_rate"])
        for m in table["controllers"].values():
            means.append(m[g]["success_rate"])
            lo.append(m[g]["success_rate"] - m[g]["success_ci95"][0])
            hi.append(m[g]["success_ci95"][1] - m[g]["success_rate"])
        y = np.arange(len(names)) + (j - 1.5) * height
        xerr = np.clip(100 * np.array([lo, hi]), 0.0, None)  # a rounding-level negative would be rejected
        ax.barh(y, 100 * np.array(means), height, xerr=xerr, capsize=1.5, label=g, color=colours(j),
                error_kw={"lw": 0.6})
    ax.set_yticks(np.arange(len(names)), names, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("greedy success % (mean over seeds; whiskers: 95% interval)")
    ax.set_xlim(0, 105)
    ax.grid(axis="x", alpha=0.3)
    ax.legend(ncol=4, fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
    fig.tight_layout()
    fig.savefig(figs / "fig3_success.png", dpi=110)
    plt.close(fig)

    draw_performance_profile(table, figs / "performance_profile.png")

    groups = [(title, {v: lg for v, lg in logs.items() if (_group(v) == PAPER_GROUP) == paper})
              for title, paper in (("the paper's protocol", True), ("ours", False))]
    groups = [(title, g) for title, g in groups if g]
    if groups:
        # One row per group, so the paper-protocol rows are not drawn over by our variants' curves.
        fig, rows = plt.subplots(len(groups), 2, figsize=(15, 3.8 * len(groups)), squeeze=False)
        for (title, group), axes in zip(groups, rows):
            palette = plt.get_cmap("tab20" if len(group) > 10 else "tab10")
            for k, (v, seeds) in enumerate(group.items()):
                grid = np.linspace(0, max(max(r["episodes"] for r in lg) for lg in seeds.values()), 200)
                for ax, key in zip(axes, ("success_window", "return_window")):
                    ys = np.array([np.interp(grid, [r["episodes"] for r in lg], [r[key] for r in lg])
                                   for lg in seeds.values()])
                    line, = ax.plot(grid, ys.mean(0), label=f"{v} ({len(seeds)} seeds)", color=palette(k % palette.N))
                    ax.fill_between(grid, ys.min(0), ys.max(0), color=line.get_color(), alpha=0.12)
            for ax, lab in zip(axes, ("success (last 100 episodes)", "return (last 100 episodes)")):
                _mark_phases(ax, group)
                ax.set(xlabel="episodes", ylabel=lab, title=title)
            axes[1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)  # off the data
        fig.suptitle("Learning curves (mean over seeds, band: min–max); dotted: the paper curriculum's phase boundaries,\n"
                     "drawn for the paper-protocol rows (variants without a curriculum train on phase 3 throughout)",
                     fontsize=9)
        fig.tight_layout()
        fig.savefig(figs / "learning_curves.png", dpi=110)
        plt.close(fig)
        plot_q_values(groups, figs / "q_values.png")


def _mark_phases(ax, group: dict) -> None:
    """Dotted lines at the paper curriculum's phase boundaries, on a plot of paper-protocol rows only."""
    from lfjax.config import load_config

    if any(_group(v) == PAPER_GROUP for v in group):
        curriculum = load_config(ROOT / "configs" / "paper.yaml").curriculum
        for boundary in (curriculum.phase1_end, curriculum.phase2_end):
            ax.axvline(boundary, color="k", lw=0.8, ls=":")


def plot_q_values(groups: list, path: Path) -> None:
    """Mean replayed Q per chunk (median over seeds, band: min–max) against the best training return any of
    these runs reached, so a value function above every reachable return shows as what it is."""
    import matplotlib.pyplot as plt

    best = max(r["return_window"] for _, g in groups for seeds in g.values() for lg in seeds.values() for r in lg)
    fig, axes = plt.subplots(1, len(groups), figsize=(6 * len(groups), 3.6), squeeze=False)
    for (title, group), ax in zip(groups, axes[0]):
        for v, seeds in group.items():
            grid = np.linspace(0, max(max(r["episodes"] for r in lg) for lg in seeds.values()), 200)
            learned = [[r for r in lg if r["updated"]] for lg in seeds.values()]  # Q exists once updates start
            ys = np.array([np.interp(grid, [r["episodes"] for r in lg], [r["q_mean"] for r in lg])
                           for lg in learned if lg])
            if not ys.size:
                continue
            line, = ax.plot(grid, np.median(ys, 0), label=f"{v} ({len(seeds)} seeds)")
            ax.fill_between(grid, ys.min(0), ys.max(0), color=line.get_color(), alpha=0.15)
        ax.axhline(best, color="k", lw=0.8, ls="--", label=f"best training return window ({best:.0f})")
        _mark_phases(ax, group)
        ax.set(xlabel="episodes", ylabel="mean Q over replayed batches", title=title)
        ax.legend(fontsize=7)
    fig.suptitle("Value estimates (median over seeds, band: min–max); a return above the dashed line was never "
                 "reached in training; dotted: the curriculum's phase boundaries", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
