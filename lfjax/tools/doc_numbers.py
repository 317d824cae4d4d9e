"""The numbers the README and the docs state, each read from its result file (`lfjax.tools.blocks` renders them).

A value's name is `<file key>.<what>`, the key one of `FILES`; a value over two files (the 20 seeds of a solve
benchmark that ran in two legs) is named by the first. This module holds the README's and docs/performance.md's
numbers and merges the pages' own modules (`PAGES`: `doc_platoons`, `doc_deploying`, …, each with its FILES,
VALUES and BLOCKS) into one FILES, VALUES and BLOCKS.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable

from lfjax.tools import (
    doc_deploying,
    doc_dynamics,
    doc_evaluation,
    doc_findings,
    doc_platoon8,
    doc_platoons,
    doc_pqn,
    doc_pqn_rows,
    doc_table2,
    headline,
)
from lfjax.tools.blocks import Block, load
from lfjax.tools.doc_format import joined, pct, reader, seconds, span

FILES = {
    "pqn_solve": "results/pqn_solve.json",
    "pqn_solve_heldout": "results/pqn_solve_seeds100-107.json",
    "pqn_budget_solve": "results/pqn_budget_solve.json",
    "pqn_budget_solve_rest": "results/pqn_budget_solve_seeds8-19.json",
    "command_times": "results/command_times.json",
    "run_times": "results/run_times.json",
    "table2": "results/table2.json",
    "headline_seeds": "results/headline_seeds.json",
    "bench_env": "results/bench_env.json",
    "sim2sim": "results/sim2sim",  # a folder: one file per policy and robot class
    "pqn_dynamics_solve": "results/pqn_dynamics_solve.json",
    "bench_train": "results/bench_train.json",
}


f = reader(FILES)
PAGES = (doc_platoons, doc_platoon8, doc_deploying, doc_dynamics, doc_table2, doc_evaluation, doc_findings, doc_pqn,
         doc_pqn_rows)  # the modules of the pages' own numbers, merged below


def cpu(key: str) -> str:
    """A file's CPU, its model name only."""
    return f(key)["cpu"].split(";")[0]


# -- the default trained from scratch, seed by seed (scripts/bench_solve.py) ------------------------------------
def _seeds(*keys: str) -> dict:
    return {k: v for key in keys for k, v in f(key)["per_seed"].items()}


def _solved(*keys: str) -> str:
    rows = _seeds(*keys).values()
    return f"{sum(r['solved'] for r in rows)} of {len(rows)}"


def _median_s(*keys: str) -> str:
    return seconds(statistics.median(r["time_to_solve_s"] for r in _seeds(*keys).values()))


def _unsolved(key: str) -> list[str]:
    return [k.removeprefix("seed") for k, r in _seeds(key).items() if not r["solved"]]


def _both(key: str, seed: str) -> str:
    r = _seeds(key)[seed]
    return f"{pct(r['hard']['success_rate'])}% / {pct(r['generalization']['success_rate'])}%"


SOLVE = {
    "pqn_solve.solved": lambda: _solved("pqn_solve"),
    "pqn_solve.median_s": lambda: _median_s("pqn_solve"),
    "pqn_solve.first_s": lambda: seconds(next(iter(_seeds("pqn_solve").values()))["time_to_solve_s"]),
    "pqn_solve.range_s": lambda: span([r["time_to_solve_s"] for r in _seeds("pqn_solve").values()], " s", "{:.0f}".format),
    "pqn_solve.eval_s": lambda: span([r["eval_s"] for r in _seeds("pqn_solve").values()], " s", "{:g}".format),
    "pqn_solve.seeds": lambda: "..".join(k.removeprefix("seed") for k in (list(_seeds("pqn_solve"))[i] for i in (0, -1))),
    "pqn_solve.unsolved": lambda: joined(_unsolved("pqn_solve")),
    "pqn_solve.max_s": lambda: seconds(max(r["time_to_solve_s"] for r in _seeds("pqn_solve").values())),
    "pqn_solve.unsolved_fresh_and": lambda: joined([f"{pct(_seeds('pqn_solve')['seed' + s]['generalization']['success_rate'])}%"
                                                    for s in _unsolved("pqn_solve")]),
    "pqn_solve.unsolved_fresh": lambda: ", ".join(f"{pct(_seeds('pqn_solve')['seed' + s]['generalization']['success_rate'])}%"
                                                  for s in _unsolved("pqn_solve")),
    "pqn_solve.seed15": lambda: _both("pqn_solve", "seed15"),
    "pqn_solve.cpu": lambda: cpu("pqn_solve"),
    "pqn_solve_heldout.solved": lambda: _solved("pqn_solve_heldout"),
    "pqn_solve_heldout.median_s": lambda: _median_s("pqn_solve_heldout"),
    "pqn_budget_solve.solved": lambda: _solved("pqn_budget_solve", "pqn_budget_solve_rest"),
    "pqn_budget_solve.median_s": lambda: _median_s("pqn_budget_solve", "pqn_budget_solve_rest"),
    "pqn_budget_solve.seed15": lambda: _both("pqn_budget_solve_rest", "seed15"),
}

# -- how long the README's commands take (scripts/time_commands.py, scripts/run_times.py) -------------------------
def _timing(name: str) -> dict:
    return f("command_times")["timings"][name]


def _legs(run: str) -> list[dict]:
    return f("run_times")["runs"][run]


def _compiles() -> dict:
    """The cold test run's XLA compiles summed over its processes (`tests/support/compile_profile.py`)."""
    return _timing("tests")["compiles"]


def _compile_share() -> str:
    """Compiling and tracing, in CPU-seconds and as a share of the two cores over the run's wall clock."""
    s = _compiles()["seconds"]
    cpu_s = s["compile"] + s.get("trace", 0) + s.get("lower", 0)
    return f"{cpu_s:,.0f} CPU-seconds, {100 * cpu_s / (2 * _timing('tests')['wall_s']):.0f}%"


def _cold_room() -> str:
    """What a 10-minute cold run would leave the two cores for compiling, over the warm run's floor."""
    room = max(0.0, 2 * (600 - _timing("tests_warm")["wall_s"]))
    cold = _compiles()["seconds"]["compile"]
    return f"about {room:,.0f} CPU-seconds for compiles that took {cold:,.0f} in the cold run ({100 * room / cold:.0f}%)"


TIMES = {
    "command_times.tests_compile_share": _compile_share,
    "command_times.tests_compiles": lambda: f"{_compiles()['compiles']:,}",
    "command_times.tests_big_compiles": lambda: (f"{_compiles()['compiles_over_5s']['count']} took 5 s or more, "
                                                 f"{_compiles()['compiles_over_5s']['seconds']:,.0f} s"),
    "command_times.tests_compile_files": lambda: ", ".join(
        f"`{k.removeprefix('tests/')}` {v:.0f} s" for k, v in list(_compiles()["compile_seconds_by_file"].items())[:4]),
    "command_times.install_s": lambda: seconds(_timing("install")["wall_s"]),
    "command_times.tests_min": lambda: f"{_timing('tests')['minutes']} min",
    "command_times.tests_commit": lambda: f"`{_timing('tests')['git_commit'][:7]}`",
    "command_times.tests_summary": lambda: _timing("tests")["summary"].split(" in ")[0],
    "command_times.tests_warm_min": lambda: f"{_timing('tests_warm')['minutes']} min",
    "command_times.tests_warm_commit": lambda: f"`{_timing('tests_warm')['git_commit'][:7]}`",
    "command_times.tests_cold_room": _cold_room,
    "command_times.tests_warm_compile_s": lambda: f"{_timing('tests_warm')['compiles']['seconds']['compile']:,.0f}",
    "command_times.tests_before": lambda: (f"{_timing('tests_before')['minutes']} min at "
                                           f"`{_timing('tests_before')['git_commit'][:7]}`"),
    "command_times.install_commit": lambda: f"`{_timing('install')['git_commit'][:7]}`",
    "command_times.evaluate_s": lambda: seconds(_timing("evaluate")["wall_s"]),
    "command_times.print_config_s": lambda: f"{_timing('print-config')['wall_s']:.1f} s",
    "run_times.pqn_snapshots_min": lambda: f"{_legs('runs/pqn_snapshots')[0]['minutes']} min",
    "run_times.quick_min": lambda: f"{_legs('quick')[0]['minutes']} min",
    "run_times.full_legs_min": lambda: span([leg["minutes_per_seed"] for leg in _legs("runs/full_snapshots")], " min",
                                            "{:.0f}".format),
    "run_times.pqn_platoon_long_min": lambda: f"{_legs('runs/pqn_platoon_long')[0]['minutes']} min",
    "run_times.full_h": lambda: f"{_legs('runs/full')[0]['minutes'] / 60:.0f} h",
    "table2.wall_s": lambda: seconds(f("table2")["wall_s"]),
    "table2.evaluated": lambda: str(f("table2")["evaluated_this_call"]),
}

# -- results -------------------------------------------------------------------------------------------------
def _hard(variant: str) -> float:
    return f("table2")["variants"][variant]["aggregate"]["hard"]["success_rate"]


def _summary(g: str) -> dict:
    return f("headline_seeds")["row"]["summary"][g]


def _interval(lo_hi: list[float]) -> str:
    return f"[{100 * lo_hi[0]:.1f}, {100 * lo_hi[1]:.1f}]"


def _poi_ci() -> list[float]:
    return f("headline_seeds")["probability_of_improvement_ci95"]


def _physical(name: str) -> float:
    """The MuJoCo proving ground's success rate of one `results/sim2sim/<name>.json`."""
    return load(f"{FILES['sim2sim']}/{name}.json")["summary"]["success"]["rate"]


RESULTS = {
    "sim2sim.headline_sluggish": lambda: " and ".join(f"{pct(_physical(f'{p}_seed0_sluggish'))}%"
                                                      for p in ("pqn", "robust_lr_val")),
    "sim2sim.dynamics_sluggish": lambda: span([_physical(f"pqn_dynamics_seed{k}_sluggish") for k in range(3)]),
    "sim2sim.dynamics_path": lambda: span([_physical(f"pqn_dynamics_seed{k}_sluggish_path") for k in range(3)]),
    "pqn_dynamics_solve.solved": lambda: _solved("pqn_dynamics_solve"),
    "table2.dqn_fixes_hard": lambda: span([_hard(v) for v in ("no_per", "full_beta1", "full_lr_quarter")]),
    "headline_seeds.hard_iqm": lambda: f"{pct(_summary('hard')['iqm'])}%",
    "headline_seeds.fresh_iqm": lambda: (f"{pct(_summary('generalization')['iqm'])}% "
                                         f"{_interval(_summary('generalization')['iqm_ci95'])}"),
    "headline_seeds.solved": lambda: f"{f('headline_seeds')['row']['summary']['seeds_solving_both']} of "
                                     f"{f('headline_seeds')['row']['summary']['seeds']}",
    "headline_seeds.lowest": lambda: f"{pct(min(_summary(g)['min'] for g in ('hard', 'generalization')))}%",
    "headline_seeds.improvement": lambda: f"{float(f('headline_seeds')['probability_of_improvement']):.2f} "
                                          f"[{', '.join(f'{x:.2f}' for x in _poi_ci())}]",
}

# -- docs/performance.md: the benchmarks (scripts/bench_env.py, scripts/bench_train.py) -----------------------------
def _env(n: int) -> dict:
    return next(r for r in f("bench_env")["env"] if r["num_envs"] == n)


def _us(part: str) -> float:
    return f("bench_env")["breakdown"]["us_per_batched_step"][part]


def _scan() -> float:
    return f("bench_env")["lidar"]["us_per_batched_scan"]


def _trig(part: str) -> float:
    return f("bench_env")["trig_free_bound"]["us_per_batched_step"][part]["trig_free_us"]


def _pqn_iteration() -> str:
    pqn, dqn = _bt("pqn_env_steps_per_s_1seed"), _bt("env_steps_per_s_1seed")
    return (f"{_bt('pqn_iteration_ms'):.1f} ms, i.e. **{pqn / 1e3:.1f}k env-steps/s** (target ≥ 30k {_mark(pqn >= 30e3)}; "
            f"the DQN loop in the same run: {dqn / 1e3:.1f}k, so {pqn / dqn:.1f}×)")


def _mark(met: bool) -> str:
    return "✓" if met else "✗"


def _bt(k: str) -> float:
    return f("bench_train")[k]


BENCH = {
    "bench_env.steps_4096": lambda: f"{_env(4096)['steps_per_s'] / 1e6:.2f} M",
    "bench_env.steps_12": lambda: f"{_env(12)['steps_per_s'] / 1e6:.2f} M",
    "bench_env.us_12": lambda: f"{_env(12)['us_per_batched_step']:.1f} µs",
    "bench_env.over_lidar": lambda: f"{f('bench_env')['env_step_over_lidar']:.1f}×",
    "bench_env.bare_over_lidar": lambda: f"{_us('bare_env_step') / _scan():.1f}×",
    "bench_env.us_full": lambda: f"{_us('full_stack'):,.0f}",
    "bench_env.us_no_reset": lambda: f"{_us('without_autoreset_reset'):,.0f}",
    "bench_env.us_no_stack": lambda: f"{_us('without_frame_stack'):,.0f}",
    "bench_env.us_bare": lambda: f"{_us('bare_env_step'):,.0f}",
    "bench_env.commit": lambda: f"`{f('bench_env')['git_commit'][:7]}`",
    "bench_env.trig_bare": lambda: f"{_trig('bare_env_step') / _scan():.1f}×",
    "bench_env.trig_full": lambda: f"{_trig('full_stack') / _scan():.1f}×",
    "bench_env.reset_share": lambda: (f"≈ {(_us('full_stack') - _us('without_autoreset_reset')) / 1e3:.1f} ms of "
                                      f"{_us('full_stack') / 1e3:.1f}"),
    "bench_env.no_reset_over_lidar": lambda: f"{_us('without_autoreset_reset') / _scan():.1f}×",
    "bench_train.compile": lambda: (f"{_bt('compile_s'):.1f} s (5 seeds: {_bt('compile_s_5seeds'):.1f} s; "
                                    f"PQN: {_bt('pqn_compile_s'):.1f} s)"),
    "bench_train.fused": lambda: (f"{_bt('fused_over_bare'):.2f}× ({_bt('fused_step_ms'):.2f} vs {_bt('bare_update_ms'):.2f} ms; "
                                  f"per round {span(list(_bt('fused_over_bare_per_round').values()), '', '{:.2f}'.format)})"),
    "bench_train.minutes_l150": lambda: f"{_bt('minutes_per_seed_40k_episodes')['L150']} min",
    "bench_train.pqn": lambda: (f"{_bt('pqn_env_steps_per_s_1seed') / 1e3:.1f}k (the DQN loop in the same run: "
                                f"{_bt('env_steps_per_s_1seed') / 1e3:.1f}k); " + ", ".join(
                                    f"{k} {100 * v:.0f}%" for k, v in _bt('pqn_split_fraction').items())),
    "bench_train.commit": lambda: f"`{f('bench_train')['git_commit'][:7]}`",
    "bench_train.bare_ms": lambda: f"{_bt('bare_update_ms'):.2f} ms",
    "bench_train.fused_ms": lambda: f"{_bt('fused_step_ms'):.2f} ms",
    "bench_train.five_seeds_ms": lambda: f"{_bt('fused_step_ms_5seeds'):.1f} ms",
    "bench_train.per_overhead": lambda: f"+{100 * _bt('per_overhead'):.0f}%",
    "bench_train.one_pass": lambda: (f"{100 * _bt('one_online_pass_change'):.0f}% slower "
                                     f"({_bt('bare_update_ms_one_online_pass'):.2f} vs {_bt('bare_update_ms'):.2f} ms"),
    "bench_train.pqn_iteration": lambda: _pqn_iteration(),
    "bench_train.pqn_parts": lambda: f"{_bt('pqn_parts_over_iteration'):.2f}×",
    **{f"bench_train.pqn_{part}_ms": (lambda part=part: f"{_bt('pqn_split_ms')[part]:.1f}")
       for part in ("acting", "targets", "updates")},
    **{f"bench_train.pqn_{part}_share": (lambda part=part: f"{100 * _bt('pqn_split_fraction')[part]:.0f}%")
       for part in ("acting", "targets", "updates")},
    # the targets table's marks, from the same numbers
    "bench_env.steps_mark": lambda: _mark(_env(4096)["steps_per_s"] >= 0.5e6),
    "bench_env.over_lidar_mark": lambda: _mark(f("bench_env")["env_step_over_lidar"] <= 3),
    "bench_train.compile_mark": lambda: _mark(_bt("compile_s") <= 30),
    "bench_train.fused_mark": lambda: _mark(_bt("fused_over_bare") <= 1.2),
    "bench_train.pqn_mark": lambda: _mark(_bt("pqn_env_steps_per_s_1seed") >= 30e3),
    "run_times.full_min_per_seed": lambda: f"{_legs('runs/full')[0]['minutes_per_seed']} min",
    "run_times.full_min": lambda: f"{_legs('runs/full')[0]['minutes']} min",
    "pqn_solve.median_max": lambda: (f"median {f('pqn_solve')['summary']['time_to_solve_s_median']:.1f} s, max "
                                     f"{f('pqn_solve')['summary']['time_to_solve_s_max']:.1f} s"),
    "pqn_budget_solve.median_max": lambda: (f"median {f('pqn_budget_solve')['summary']['time_to_solve_s_median']:.1f} s, max "
                                            f"{f('pqn_budget_solve')['summary']['time_to_solve_s_max']:.1f} s"),
}


VALUES: dict[str, Callable[[], str]] = {**SOLVE, **TIMES, **RESULTS, **BENCH}
BLOCKS = {"headline": Block((FILES["table2"], FILES["pqn_solve"]), headline.render)}
for _page in PAGES:  # each page module's files, values and blocks; a name in two of them is an error
    for _ours, _theirs in ((FILES, _page.FILES), (VALUES, _page.VALUES), (BLOCKS, _page.BLOCKS)):
        if _ours.keys() & _theirs.keys():
            raise ValueError(f"{_page.__name__} repeats {sorted(_ours.keys() & _theirs.keys())}")
        _ours.update(_theirs)
