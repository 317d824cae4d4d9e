"""Every row's numbers of Table 2 as values, for the pages that quote them in tables and prose (docs/paper_vs_ours.md,
docs/findings.md, docs/pqn.md, docs/evaluation.md): read from `results/table2.json` (`scripts/make_figures.py`, every
committed policy re-evaluated) and each run's own `results/runs/<row>/eval_all.json` and `snapshots_eval.json`.

A value is `table2.<row>.<what>` or `runs.<row>.<what>`; `<what>` is a geometry (`easy`, `medium`, `hard`,
`generalization`) or `global`, with `_ci` (the interval across seeds), `_iqm`, `_iqm_ci`; `snap_<geometry>…` over the
last snapshots; `final_<geometry>` of the same seeds' final policies; `seeds`, `time`, `distance`, `first_80`.
`lfjax.tools.doc_numbers` merges FILES and VALUES."""

from __future__ import annotations

from collections.abc import Callable

from lfjax.tools.blocks import ROOT, load
from lfjax.tools.doc_format import pct, pct1, pctg, span

FILES = {"runs": "results/runs"}  # a folder, one per row; `table2` is `lfjax.tools.doc_numbers`' key
TABLE2 = "results/table2.json"
GEOMETRIES = ("easy", "medium", "hard", "generalization")


def interval(lo_hi: list[float] | None) -> str:
    """`[0, 71.4]`: an interval of rates in %."""
    return "–" if lo_hi is None else f"[{pct(lo_hi[0])}, {pct(lo_hi[1])}]"


def rate(x: float | None) -> str:
    """`31.4%`, or `–` where there is none."""
    return "–" if x is None else f"{pct(x)}%"


def _aggregate_values(v: str, agg: dict, prefix: str = "") -> dict[str, Callable[[], str]]:
    """One block of aggregates (a row's final policies or its last snapshots): mean, interval, IQM, IQM interval."""
    out = {}
    for g in GEOMETRIES:
        if g not in agg:
            continue
        a = agg[g]
        out |= {f"table2.{v}.{prefix}{g}": lambda a=a: rate(a["success_rate"]),
                f"table2.{v}.{prefix}{g}_ci": lambda a=a: interval(a["success_rate_ci95_seeds"]),
                f"table2.{v}.{prefix}{g}_iqm": lambda a=a: rate(a.get("success_rate_iqm")),
                f"table2.{v}.{prefix}{g}_iqm_ci": lambda a=a: interval(a.get("success_rate_iqm_ci95"))}
    return out


def _together(*rates: float) -> str:
    """`100%` where the rates agree, else `99.9 / 97.3%`."""
    return rate(rates[0]) if len(set(rates)) == 1 else " / ".join(pct(x) for x in rates) + "%"


def _first_80(v: str) -> list[int | None]:
    return [s["first_80pct_episode"] for s in load(TABLE2)["training_phases"][v].values()]


def thousands(x: int | None) -> str:
    """Episodes in thousands (`38.7k`), or `never`."""
    return "never" if x is None else f"{x / 1000:.1f}k"


def _phases(v: str) -> list[dict]:
    return list(load(TABLE2)["training_phases"][v].values())


def phase_values(v: str) -> dict[str, Callable[[], str]]:
    """A DQN row's training per curriculum phase (from its logs): median replayed Q and best training-success
    window per seed, and the final window."""
    out = {f"table2.{v}.final_window": lambda: " / ".join(f"{100 * s['final_success_window']:.0f}" for s in _phases(v)),
           f"table2.{v}.final_window_span": lambda: span([s["final_success_window"] for s in _phases(v)], "%",
                                                         lambda x: f"{100 * x:.0f}")}
    for k in ("1", "2", "3"):
        out |= {f"table2.{v}.q{k}": lambda k=k: span([s["phases"][k]["median_q"] for s in _phases(v)], "",
                                                     "{:.0f}".format),
                f"table2.{v}.best{k}": lambda k=k: " / ".join(f"{100 * s['phases'][k]['best_success_window']:.0f}"
                                                              for s in _phases(v)),
                f"table2.{v}.best{k}_span": lambda k=k: span([s["phases"][k]["best_success_window"] for s in _phases(v)],
                                                             "%", lambda x: f"{100 * x:.0f}")}
    return out


def row_values(v: str) -> dict[str, Callable[[], str]]:
    """Every value of one row of `results/table2.json`."""
    d = load(TABLE2)["variants"][v]
    agg = d["aggregate"]
    out = _aggregate_values(v, agg)
    out |= {f"table2.{v}.seeds": lambda: str(agg["hard"]["seeds"]),
            f"table2.{v}.easy_medium": lambda: _together(agg["easy"]["success_rate"], agg["medium"]["success_rate"]),
            f"table2.{v}.max_seed": lambda: rate(max(m[g]["success_rate"] for m in d["per_seed"].values() for g in GEOMETRIES)),
            f"table2.{v}.global": lambda: rate(agg["global_success_rate"]),
            f"table2.{v}.global_iqm": lambda: rate(agg["global_success_iqm"]),
            f"table2.{v}.time": lambda: f"{agg['hard']['time_to_goal_mean']:.1f} s",
            f"table2.{v}.distance": lambda: f"{agg['hard']['final_distance_mean']:.2f} m"}
    if "snapshots" in d:
        out |= _aggregate_values(v, d["snapshots"], "snap_")
        out |= _aggregate_values(v, d["snapshots"]["final_same_seeds"], "final_")
    if v in load(TABLE2)["training_phases"]:
        if all(set(s["phases"]) == {"1", "2", "3"} for s in _phases(v)):  # a row without the curriculum has none
            out |= phase_values(v)
        out |= {f"table2.{v}.first_80": lambda: " / ".join(thousands(x) for x in _first_80(v)),
                f"table2.{v}.first_80_span": lambda: span([x for x in _first_80(v) if x], "k",
                                                          lambda x: f"{x / 1000:.1f}")}
    return out


def _every(cells: list[str]) -> str:
    """The seeds' common value, or each seed's where they differ."""
    return cells[0] if len(set(cells)) == 1 else " / ".join(cells)


def _run_file(v: str, name: str) -> str:
    return f"{FILES['runs']}/{v}/{name}"


def run_values(v: str) -> dict[str, Callable[[], str]]:
    """Per-seed values of one committed run: its own `eval_all.json` and, where scored, `snapshots_eval.json`."""
    out = {}
    if (ROOT / _run_file(v, "eval_all.json")).is_file():
        results = lambda: list(load(_run_file(v, "eval_all.json"))["results"].values())  # noqa: E731
        for g in GEOMETRIES:
            out[f"runs.{v}.{g}"] = lambda g=g: " / ".join(pct(m[g]["success_rate"]) for m in results())
            out[f"runs.{v}.{g}_collisions"] = lambda g=g: " / ".join(pctg(m[g]["collision_rate"]) for m in results())
            out[f"runs.{v}.{g}_every"] = lambda g=g: _every([pct(m[g]["success_rate"]) for m in results()])
            out[f"runs.{v}.{g}_mean"] = lambda g=g: pct1(sum(m[g]["success_rate"] for m in results()) / len(results()))
            out[f"runs.{v}.{g}_span"] = lambda g=g: span([m[g]["success_rate"] for m in results()])
            for k in load(_run_file(v, "eval_all.json"))["results"]:
                out[f"runs.{v}.{g}_{k}"] = lambda g=g, k=k: rate(
                    load(_run_file(v, "eval_all.json"))["results"][k][g]["success_rate"])
                out[f"runs.{v}.{g}_collisions_{k}"] = lambda g=g, k=k: rate(
                    load(_run_file(v, "eval_all.json"))["results"][k][g]["collision_rate"])
    if (ROOT / _run_file(v, "snapshots_eval.json")).is_file():
        seeds = lambda: load(_run_file(v, "snapshots_eval.json"))["seeds"].values()  # noqa: E731
        for g in ("hard", "generalization"):
            out[f"runs.{v}.snap_{g}"] = lambda g=g: " / ".join(pct1(s[f"{g}_mean"]) for s in seeds())
            out[f"runs.{v}.snap_{g}_range"] = lambda g=g: span([x[g] for s in seeds() for x in s["snapshots"]], "%",
                                                                lambda y: f"{100 * y:.0f}")
            for k in load(_run_file(v, "snapshots_eval.json"))["seeds"]:
                out[f"runs.{v}.snap_{g}_range_{k}"] = lambda g=g, k=k: span(
                    [x[g] for x in load(_run_file(v, "snapshots_eval.json"))["seeds"][k]["snapshots"]], "%",
                    lambda y: f"{100 * y:.0f}")
    return out


def controller_values() -> dict[str, Callable[[], str]]:
    """The no-learning controllers of Table 2: `table2.<controller>.<geometry>`."""
    cs = load(TABLE2)["controllers"]
    return {f"table2.{c}.{g}": (lambda c=c, g=g: rate(cs[c][g]["success_rate"])) for c in cs for g in GEOMETRIES}


PER_SEED_ROWS = ("full", "full_snapshots", "no_per", "full_beta1", "full_lr_quarter", "no_dueling", "no_stacking",
                 "no_golden_ratio", "vanilla_dqn", "vanilla_dqn_no_layernorm", "no_layernorm", "no_curriculum",
                 "full_goal_target")  # docs/paper_vs_ours.md's per-seed table


def re_evaluation_gap(rows: tuple[str, ...] = PER_SEED_ROWS) -> float:
    """The largest difference, in points, between a run's own `eval_all.json` and Table 2's re-evaluation of the
    same seed and geometry."""
    table = load(TABLE2)["variants"]
    return max(100 * abs(m[g]["success_rate"] - table[v]["per_seed"][s][g]["success_rate"])
               for v in rows for s, m in load(_run_file(v, "eval_all.json"))["results"].items() for g in GEOMETRIES)


VALUES: dict[str, Callable[[], str]] = {
    "runs.re_evaluation_gap": lambda: f"{re_evaluation_gap():.1f} points",
    "table2.commit": lambda: f"`{load(TABLE2)['git_commit'][:7]}`",
    **controller_values(),
    **{k: fn for v in load(TABLE2)["variants"] for k, fn in row_values(v).items()},
    **{k: fn for v in sorted(p.name for p in (ROOT / FILES["runs"]).iterdir() if p.is_dir())
       for k, fn in run_values(v).items()},
}
BLOCKS: dict = {}
