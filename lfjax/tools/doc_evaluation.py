"""docs/evaluation.md's numbers, and the baselines and clean re-test other pages quote: the no-learning controllers
(`results/eval_*_all.json`, `scripts/evaluate.py --controller`), the clean re-test of the headline rows
(`results/clean_test/`) and the DQN's small run (`results/quick/`). `lfjax.tools.doc_numbers` merges FILES, VALUES
and BLOCKS."""

from __future__ import annotations

from collections.abc import Callable

from lfjax.tools.blocks import Block, load
from lfjax.tools.doc_format import pct, pct0, pctg, reader, span, table

FILES = {
    "eval_waypoint": "results/eval_waypoint_all.json",
    "eval_apf": "results/eval_apf_all.json",
    "eval_apf_goal_target": "results/eval_apf_goal_target_all.json",
    "eval_random": "results/eval_random_all.json",
    "clean_test": "results/clean_test",  # a folder: `<row>_hard.json`, `<row>_generalization_1000.json`
    "quick": "results/quick/eval_all.json",
    "quick_summary": "results/quick/summary.json",
}
f = reader(FILES)
GEOMETRIES = ("easy", "medium", "hard", "generalization")


def controller(key: str) -> dict:
    """A controller's results per geometry (its file holds one controller)."""
    (results,) = f(key)["results"].values()
    return results


def _rate(key: str, g: str) -> str:
    return f"{pct(controller(key)[g]['success_rate'])}%"


def _robots(key: str, g: str) -> str:
    r = controller(key)[g]
    n = round(r["collision_robots_rate"] * r["num_episodes"])
    return f" ({n} robot–robot collisions)"


BASELINES = (("waypoint (privileged)", "eval_waypoint", lambda: _robots("eval_waypoint", "generalization")),
             ("APF chasing the milestones (world.md §11)", "eval_apf", lambda: " (the rest time out)"),
             ("APF chasing the final goal (`target_mode: goal`)", "eval_apf_goal_target", None),
             ("random", "eval_random", None))


def baselines() -> str:
    """The no-learning controllers on the four evaluation geometries, with what the fresh-geometry cell misses."""
    out = []
    for label, key, note in BASELINES:
        cells = [_rate(key, g) for g in GEOMETRIES]
        if note is not None:
            cells[-1] += note()
        out.append([label, *cells])
    return table(["controller", *GEOMETRIES], out)


def clean(row: str, g: str) -> dict[str, float]:
    """Seed → success on the clean key (Hard: 500 episodes, fresh geometries: a new draw of 1,000)."""
    name = f"{row}_hard" if g == "hard" else f"{row}_generalization_1000"
    return {s: m[g]["success_rate"] for s, m in load(f"{FILES['clean_test']}/{name}.json")["results"].items()}


def _clean_lowest(row: str) -> str:
    by = clean(row, "generalization")
    low = min(by, key=by.get)
    return f"seed {low.removeprefix('seed')}"


def _quick(g: str) -> dict:
    (m,) = f("quick")["results"].values()
    return m[g]


VALUES: dict[str, Callable[[], str]] = {
    **{f"{key}.{g}": (lambda key=key, g=g: _rate(key, g)) for _, key, _ in BASELINES for g in GEOMETRIES},
    **{f"clean_test.{row}_{g}": (lambda row=row, g=g: span(clean(row, g).values(), "%", pctg))
       for row in ("pqn", "robust_lr_val") for g in ("hard", "generalization")},
    "clean_test.robust_lr_val_seeds": lambda: " / ".join(pctg(x) for x in clean("robust_lr_val", "generalization").values())
                                              + "%",
    "clean_test.pqn_lowest_seed": lambda: _clean_lowest("pqn"),
    "clean_test.pqn_lowest": lambda: f"{pctg(min(clean('pqn', 'generalization').values()))}%",
    "clean_test.pqn_others": lambda: f"{pctg(sorted(clean('pqn', 'generalization').values())[1])}%",
    "clean_test.pqn_under_99": lambda: str(sum(x < 0.99 for x in clean("pqn", "generalization").values())),
    "quick_summary.episodes": lambda: f"{f('quick_summary')['episodes']:,}",
    "quick_summary.env_steps": lambda: f"{f('quick_summary')['env_steps'] / 1e3:.0f}k",
    **{f"quick.{g}": (lambda g=g: f"{pct(_quick(g)['success_rate'])}%") for g in GEOMETRIES},
    "quick.medium_time": lambda: f"{_quick('medium')['time_to_goal_mean']:.1f} ± {_quick('medium')['time_to_goal_std']:.1f} s",
    "quick.generalization_whole": lambda: f"{pct0(_quick('generalization')['success_rate'])}%",
}
BLOCKS = {"evaluation_baselines": Block(tuple(FILES[k] for _, k, _ in BASELINES), baselines)}
