"""docs/pqn.md's tables of the default learner's solves: the validated default seed by seed (`results/pqn_solve.json`)
beside the recipe before the search (`results/pqn_budget_solve*.json`), that recipe's own table, its snapshots'
time to solve (`results/time_to_solve.json`) and the recipe search (`results/recipe_search.json`), and the run times
docs/training.md quotes. `lfjax.tools.doc_numbers` merges FILES, VALUES and BLOCKS."""

from __future__ import annotations

import statistics
from collections.abc import Callable

from lfjax.tools import time_to_solve as tts
from lfjax.tools.blocks import Block, load
from lfjax.tools.doc_format import pct, pct1, seconds, span, table

FILES = {"time_to_solve": "results/time_to_solve.json", "recipe_search": "results/recipe_search.json",
         "bench_pqn": "results/bench_pqn.json"}
HELDOUT = "results/pqn_solve_seeds100-107.json"  # seeds no search saw
UNCONFIRMED = "results/attempts/pqn_validated_unconfirmed_solve.json"  # validation without the confirmation set
SOLVE = "results/pqn_solve.json"
BUDGET = ("results/pqn_budget_solve.json", "results/pqn_budget_solve_seeds8-19.json")  # seeds 0..7, 8..19


def seeds(*paths: str) -> dict[str, dict]:
    """Seed → its record, over the files of one solve benchmark."""
    return {k: r for p in paths for k, r in load(p)["per_seed"].items()}


def _passed(r: dict) -> str:
    solved = r["validation"]["solved"]
    return f"{solved['env_steps'] / 1e6:.2f}M" if solved else f"never (budget: {r['env_steps'] / 1e6:.2f}M)"


def _kept(r: dict) -> str:
    best = r["validation"]["best"]["success"]
    return f"{pct1(best['hard'])}% / {pct1(best['generalization'])}%"


def solve_table() -> str:
    """The validated default per seed: time, validation, evaluation, solved, and its twin before the search."""
    before = seeds(*BUDGET)
    out = [[k.removeprefix("seed"), f"{r['time_to_solve_s']:.1f}", f"{r['training_loop_wall_s']}", r["compile_cache"],
            _passed(r), _kept(r), f"{pct1(r['hard']['success_rate'])}%", f"{pct1(r['generalization']['success_rate'])}%",
            "yes" if r["solved"] else "**no**", f"{pct1(before[k]['generalization']['success_rate'])}%"]
           for k, r in seeds(SOLVE).items()]
    return table(["seed", "time to solve s", "training loop s", "compile cache", "validation passed at (env steps)",
                  "kept policy's validation: Hard / fresh", "evaluation: Hard", "fresh", "solved",
                  "before the search: fresh (its last step)"], out)


def _ci(m: dict) -> str:
    lo, hi = m["success_ci95"]
    return f"{pct1(m['success_rate'])}% [{pct1(lo)}, {pct1(hi)}]"


def budget_table() -> str:
    """The recipe before the search, seeds 0..7, each alone: time, episodes, Hard and fresh with Wilson intervals."""
    out = [[k.removeprefix("seed"), f"{r['time_to_solve_s']:.1f}", f"{r['training_loop_wall_s']}", r["compile_cache"],
            f"{r['episodes']:,}", _ci(r["hard"]), _ci(r["generalization"])] for k, r in seeds(BUDGET[0]).items()]
    return table(["seed", "time to solve s", "training loop s", "compile cache", "episodes", "Hard",
                  "fresh geometries"], out)


# -- time to solve: PQN's snapshots against the training clock ---------------------------------------------------------
def curves() -> dict[str, list[dict]]:
    """Seed → its snapshots' points (training wall clock, env steps, Hard and fresh success)."""
    return {k: v["points"] for k, v in load(FILES["time_to_solve"])["runs"]["pqn"].items()}


def _target() -> float:
    return load(FILES["time_to_solve"])["target"]


def time_to_solve() -> str:
    """Per seed: the first solved snapshot, the share of later ones solved, when it stays solved, the last one."""
    out = []
    for k, points in curves().items():
        first = tts.first_solved(points, _target())
        held = tts.held_from(points, _target())
        share = tts.share_solved_after(points, _target(), first)
        last = points[-1]
        out.append([k.removeprefix("seed"), f"{first['wall_s']:.0f} s, {first['env_steps'] / 1e6:.2f}M",
                    f"{share:.2f}", "never (the last snapshot misses)" if held is None else f"{held['wall_s']:.0f} s",
                    f"{pct1(last['hard'])}% / {pct1(last['generalization'])}%"])
    return table(["seed", "first solved snapshot", "share of later snapshots solved", "solved for good from",
                  "last snapshot: Hard / fresh"], out)


def _firsts() -> list[dict]:
    return [tts.first_solved(p, _target()) for p in curves().values()]


# -- the recipe search -----------------------------------------------------------------------------------------------
SEARCH = {"small2x128": ("2 × 128 network (head 64)", "256 at 99% (every chunk, no gate)"),
          "e1m16": ("1 epoch × 16 minibatches of 512", "256 at 99%"),
          "e1m16_2M": ("1 epoch × 16, budget 2M", "256 at 99%"),
          "e1m16_2x256": ("1 epoch × 16, 2 × 256 network", "256 at 99%"),
          "e1m16_v512": ("1 epoch × 16", "512 at 99.5%")}  # what each candidate changed and how it validated


def _m(x: float | None) -> str:
    return "–" if x is None else f"{x / 1e6:.2f}M"


def _s(x: float | None) -> str:
    return "–" if x is None else f"{x:.1f}"


def recipe_search() -> str:
    """Each candidate of the search (seeds 0..7 vmapped, validated inside training) and the default beside them."""
    d = load(FILES["recipe_search"])
    out = [[f"`{c['name']}`", *SEARCH[c["name"]], f"{c['solved']} of {len(c['seeds'])}",
            f"{_m(c['env_steps_to_solved_median'])}, {_m(c['env_steps_to_solved_max'])}", f"{c['env_steps_per_s']:,}",
            f"{_s(c['train_s_to_solved_median'])}, {_s(c['train_s_to_solved_max'])}"] for c in d["candidates"]]
    m = d["measured"]
    out.append(["the default, each seed alone (`results/pqn_solve.json`)", "none (validated, stopped when confirmed)",
                "512 at 99.6%, confirmed on 512 more", f"{m['solved']} of {len(m['seeds'])}", "–",
                f"{load(FILES['bench_pqn'])['pqn_env_steps_per_s_1seed']:,} (`results/bench_pqn.json`)",
                f"{m['train_s_to_solved_median']} measured (the training loop, validation included)"])
    return table(["candidate", "change from the recipe before the search", "validation: episodes, pass rate",
                  "seeds validated solved", "env steps to solved: median, max", "env steps/s, one seed",
                  "training s to solved: median, max (estimated)"], out)


def _candidate(name: str) -> dict:
    (c,) = [c for c in load(FILES["recipe_search"])["candidates"] if c["name"] == name]
    return c


# -- run times (docs/training.md) -------------------------------------------------------------------------------------
def _legs(run: str, amd_only: bool = True) -> list[float]:
    """Minutes per seed of a run's legs (on the AMD EPYC alone: the CPU the table names)."""
    return [leg["minutes_per_seed"] for leg in load("results/run_times.json")["runs"][run]
            if not amd_only or leg["cpu"] == ["AMD EPYC"]]


PROTOCOL_ROWS = ("runs/full_snapshots", "runs/no_per", "runs/full_beta1", "runs/full_lr_quarter")


def _solve(key: str, *paths: str) -> list[float]:
    return [r[key] for r in seeds(*paths).values()]


VALUES: dict[str, Callable[[], str]] = {
    "pqn_solve.loop_range_s": lambda: span(_solve("training_loop_wall_s", SOLVE), " s", "{:.0f}".format),
    "pqn_solve.loop_median_s": lambda: f"{statistics.median(_solve('training_loop_wall_s', SOLVE)):.0f} s",
    "pqn_solve.median_warm_s": lambda: f"{load(SOLVE)['summary']['time_to_solve_s_median_warm_cache']:.0f} s",
    "pqn_solve_heldout.max_s": lambda: f"{load(HELDOUT)['summary']['time_to_solve_s_max']:.0f} s",
    "pqn_solve_heldout.cold_s": lambda: seconds(next(r["time_to_solve_s"] for r in seeds(HELDOUT).values()
                                                     if r["compile_cache"] == "cold")),
    "pqn_solve_heldout.unsolved_fresh": lambda: ", ".join(f"{pct1(r['generalization']['success_rate'])}%"
                                                          for r in seeds(HELDOUT).values() if not r["solved"]),
    "pqn_solve_heldout.all_seeds": lambda: (f"{len(seeds(SOLVE, HELDOUT))} seeds, "
                                            f"{sum(r['solved'] for r in seeds(SOLVE, HELDOUT).values())} are solved"),
    "attempts.unconfirmed_solved": lambda: f"{load(UNCONFIRMED)['summary']['solved']} of {load(UNCONFIRMED)['summary']['seeds']}",
    "attempts.unconfirmed_seed10": lambda: f"{pct1(seeds(UNCONFIRMED)['seed10']['generalization']['success_rate'])}%",
    "pqn_budget_solve.max_s": lambda: f"{max(_solve('time_to_solve_s', *BUDGET)):.0f} s",
    "pqn_budget_solve.commit": lambda: f"`{load(BUDGET[0])['git_commit'][:7]}`",
    "pqn_budget_solve.first8_solved": lambda: f"{load(BUDGET[0])['summary']['solved']} of {load(BUDGET[0])['summary']['seeds']}",
    "pqn_budget_solve.first8_median_s": lambda: f"{load(BUDGET[0])['summary']['time_to_solve_s_median']:.0f} s",
    "pqn_budget_solve.first8_max_s": lambda: f"{load(BUDGET[0])['summary']['time_to_solve_s_max']:.0f} s",
    "pqn_budget_solve.first8_loop_s": lambda: f"{load(BUDGET[0])['summary']['training_loop_wall_s_median']:.0f} s",
    "pqn_budget_solve.first8_wall_s": lambda: f"{load(BUDGET[0])['summary']['wall_s_median']:.0f} s",
    "pqn_budget_solve.first8_goal_s": lambda: span([r["hard"]["time_to_goal_mean"] for r in seeds(BUDGET[0]).values()],
                                                   " s", "{:.1f}".format),
    "pqn_budget_solve.rest_solved": lambda: (f"{load(BUDGET[1])['summary']['solved']} of "
                                             f"{load(BUDGET[1])['summary']['seeds']}"),
    "pqn_budget_solve.rest_median_s": lambda: f"{load(BUDGET[1])['summary']['time_to_solve_s_median']:.0f} s",
    "pqn_budget_solve.rest_max_s": lambda: f"{load(BUDGET[1])['summary']['time_to_solve_s_max']:.0f} s",
    "pqn_budget_solve.seed9": lambda: (f"Hard {pct(seeds(BUDGET[1])['seed9']['hard']['success_rate'])}%, fresh "
                                       f"{pct1(seeds(BUDGET[1])['seed9']['generalization']['success_rate'])}%"),
    "time_to_solve.first_range": lambda: span([p["wall_s"] for p in _firsts()], " s", "{:.0f}".format),
    "time_to_solve.first_median": lambda: f"{statistics.median(p['wall_s'] for p in _firsts()):.0f} s",
    "time_to_solve.first_steps": lambda: f"{statistics.median(p['env_steps'] for p in _firsts()) / 1e6:.2f}M",
    "time_to_solve.share": lambda: span([tts.share_solved_after(p, _target(), tts.first_solved(p, _target()))
                                        for p in curves().values()], "%", lambda x: f"{100 * x:.0f}"),
    "time_to_solve.commit": lambda: f"`{load(FILES['time_to_solve'])['git_commit'][:7]}`",
    "recipe_search.e1m16_steps": lambda: f"{_candidate('e1m16')['env_steps_per_s'] / 1e3:.1f}k",
    "bench_pqn.steps": lambda: f"{load(FILES['bench_pqn'])['pqn_env_steps_per_s_1seed'] / 1e3:.1f}k",
    "bench_pqn.iteration": lambda: (f"{load(FILES['bench_pqn'])['pqn_iteration_ms']:.1f} ms, "
                                    f"{load(FILES['bench_pqn'])['pqn_env_steps_per_s_1seed'] / 1e3:.1f}k env steps/s"),
    "bench_pqn.split": lambda: ", ".join(f"{k} {100 * v:.0f}%"
                                         for k, v in load(FILES["bench_pqn"])["pqn_split_fraction"].items()),
    "bench_pqn.peak": lambda: f"{100 * load(FILES['bench_pqn'])['pqn_updates_over_matmul_peak']:.0f}%",
    "bench_pqn.validation": lambda: (f"{load(FILES['bench_pqn'])['pqn_validation_ms']['trained'] / 1e3:.2f} s for a solved "
                                     f"policy and {load(FILES['bench_pqn'])['pqn_validation_ms']['untrained'] / 1e3:.2f} s"),
    "run_times.protocol_legs": lambda: span([x for r in PROTOCOL_ROWS for x in _legs(r)], "", "{:.0f}".format),
    **{f"run_times.legs_{r.removeprefix('runs/')}": (lambda r=r: span(_legs(r), "", "{:.0f}".format)) for r in PROTOCOL_ROWS[:3]},
    "run_times.robust_lr_min": lambda: f"{load('results/run_times.json')['runs']['runs/robust_lr'][0]['minutes']} min",
}
BLOCKS = {
    "pqn_solve": Block((SOLVE, *BUDGET), solve_table),
    "pqn_budget_solve": Block((BUDGET[0],), budget_table),
    "pqn_time_to_solve": Block((FILES["time_to_solve"],), time_to_solve),
    "pqn_recipe_search": Block((FILES["recipe_search"], FILES["bench_pqn"]), recipe_search),
}
