"""docs/findings.md's tables of our DQN variant: its attempts seed by seed (each run's `eval_all.json`, and the
second test draw `eval_generalization_key1_1000.json`) and the chain of runs from Full to `robust_lr_val` (the
means Table 2's, `results/table2.json`). `lfjax.tools.doc_numbers` merges FILES, VALUES and BLOCKS."""

from __future__ import annotations

from collections.abc import Callable

from lfjax.tools.blocks import Block, load
from lfjax.tools.doc_format import pct, pct0, pct1, span, table

FILES = {"attempts": "results/attempts"}  # a folder; the runs are `doc_table2`'s `runs`, Table 2 `doc_numbers`' `table2`
TABLE2 = "results/table2.json"
GEOMETRIES = ("easy", "medium", "hard", "generalization")


def run(v: str, name: str = "eval_all") -> dict[str, dict]:
    """Seed → geometry → metrics of one committed run's evaluation file."""
    return load(f"results/runs/{v}/{name}.json")["results"]


def seeds(v: str, g: str, fmt: Callable[[float], str] = pct) -> str:
    """`100 / 100 / 15.8`: each seed's success on one geometry."""
    return " / ".join(fmt(m[g]["success_rate"]) for m in run(v).values())


def seed_mean(v: str, g: str) -> float:
    """The mean of a run's seeds on one geometry, from its own evaluation file."""
    rates = [m[g]["success_rate"] for m in run(v).values()]
    return sum(rates) / len(rates)


def key1(v: str) -> list[float]:
    """Each seed's success on the second test draw: 1,000 fresh geometries, key 1."""
    return [m["generalization"]["success_rate"] for m in run(v, "eval_generalization_key1_1000").values()]


ATTEMPTS = (("2", "`robust` (uniform replay, no curriculum, 20k episodes, ε over 2k)", "robust", False),
            ("3", "`robust_huber` (attempt 2 + Huber δ = 100)", "robust_huber", False),
            ("4, final", "`robust_select`: attempt 3's training, a policy snapshot every 5 chunks", "robust_select", False),
            ("4, selected", "**`robust_select_val`**: each seed's snapshot chosen by validation (`scripts/select_policy.py`, "
             "200 episodes of Hard + Generalization with the validation key)", "robust_select_val", True),
            ("5, final", "`robust_lr`: attempt 4 with Adam lr 1e-4 instead of 5e-4", "robust_lr", False),
            ("5, selected", "**`robust_lr_val`**: its snapshots chosen by the same validation rule", "robust_lr_val", True))


def attempts() -> str:
    """Our DQN variant's attempts, per seed and geometry, the fresh geometries' mean beside them; selected rows bold."""
    out = [["1", "`robust_short_curriculum` (uniform replay, phase 1 for 1k episodes, phase 3 from 3k)", "–", "–", "–", "–"]]
    for attempt, config, v, bold in ATTEMPTS:
        cells = [seeds(v, g) for g in GEOMETRIES[:3]]
        cells.append(f"{seeds(v, 'generalization')} (mean {pct1(seed_mean(v, 'generalization'))})")
        out.append([attempt, config, *(f"**{c}**" if bold else c for c in cells)])
    return table(["attempt", "config", "Easy", "Medium", "Hard", "Generalization"], out)


CHAIN = (("Full, the paper's protocol ({n} seeds)", "full"),
         ("1. uniform replay instead of PER ({n} seeds)", "no_per"),
         ("2.+3. no curriculum (every episode at full strength, Hard widths, d_coll 0.50: the test distribution) and 20k "
          "episodes, ε over 2k (instead of 40k / 10k)", "robust"),
         ("4. Huber δ 100 instead of 1 (≈ a squared loss)", "robust_huber"),
         ("4. trained again at a later commit (the run-to-run spread)", "robust_select"),
         ("6. + each seed's snapshot chosen on the validation key", "robust_select_val"),
         ("5. Adam lr 1e-4 instead of 5e-4 (on 4.), final policies", "robust_lr"),
         ("6. + snapshot chosen on the validation key = **`robust_lr_val`**", "robust_lr_val"))


def _mean(v: str, g: str) -> float:
    return load(TABLE2)["variants"][v]["aggregate"][g]["success_rate"]


def chain() -> str:
    """From Full to `robust_lr_val` one change at a time: Table 2's mean and each seed's own evaluation."""
    out = [[label.format(n=len(run(v))), f"`{v}`", f"{pct(_mean(v, 'hard'))} ({seeds(v, 'hard')})",
            f"{pct(_mean(v, 'generalization'))} ({seeds(v, 'generalization', pct1)})"] for label, v in CHAIN]
    return table(["step (cumulative)", "run", "Hard %, mean (seeds)", "fresh geometries %, mean (seeds)"], out)


def _gain(a: tuple[str, str], b: tuple[str, str]) -> float:
    """Table 2's mean of (row, geometry) b less a's."""
    return _mean(*b) - _mean(*a)


def mean_gap() -> float:
    """The largest difference, in points as shown (one decimal), between a chain row's Table 2 mean and the mean of
    its seeds' own files."""
    return max(abs(round(100 * _mean(v, g), 1) - round(100 * seed_mean(v, g), 1)) for _, v in CHAIN
               for g in ("hard", "generalization"))


def attempt(name: str, g: str) -> float:
    """The success of a development attempt (`results/attempts/<name>/`, one seed) on one geometry."""
    (m,) = load(f"{FILES['attempts']}/{name}/eval_all.json")["results"].values()
    return m[g]["success_rate"]


PQN_DRAWS = ("pqn_no_stacking", "pqn_uniform_actions", "pqn_plain_head", "pqn_no_layernorm", "pqn_curriculum")


def draws(row: str) -> list[float]:
    """Hard per seed over both draws of a PQN ablation row (Table 2's re-evaluation of it and of its retrain)."""
    t = load(TABLE2)["variants"]
    return [m["hard"]["success_rate"] for v in (row, f"{row}_snapshots") for m in t[v]["per_seed"].values()]


def _solved_of(rows: tuple[str, ...], at: float = 0.99) -> str:
    rates = [x for r in rows for x in draws(r)]
    return f"{sum(x >= at for x in rates)} of {len(rates)}"


VALUES: dict[str, Callable[[], str]] = {
    **{f"attempts.phase3_uniform.{g}": (lambda g=g: f"{pct(attempt('phase3_uniform', g))}%") for g in GEOMETRIES},
    "table2.pqn_draws_free_lowest": lambda: f"{pct(min(x for r in PQN_DRAWS[:2] for x in draws(r)))}%",
    "table2.pqn_draws_no_layernorm": lambda: _solved_of(("pqn_no_layernorm",), 0.5),  # learns Hard; the rest end at 0%
    "table2.pqn_draws_plain_head": lambda: _solved_of(("pqn_plain_head",)),
    **{f"runs.{v}.key1": (lambda v=v: " / ".join(pct1(x) for x in key1(v)))
       for v in ("robust_select_val", "robust_lr", "robust_lr_val")},
    **{f"runs.{v}.key1_mean": (lambda v=v: f"{pct1(sum(key1(v)) / len(key1(v)))}%")
       for v in ("robust_select_val", "robust_lr", "robust_lr_val")},
    **{f"table2.repaired_snap_{k}": (lambda g=g, m=m: span([load(TABLE2)["variants"][v]["snapshots"][g][m]
                                                        for v in ("no_per", "full_beta1", "full_lr_quarter")], "%", pct))
       for k, g, m in (("hard", "hard", "success_rate"), ("hard_iqm", "hard", "success_rate_iqm"),
                       ("generalization", "generalization", "success_rate"))},
    "table2.chain_gap": lambda: f"{mean_gap():.1f}",
    "table2.per_gain": lambda: "+" + pct0(_gain(('full', 'hard'), ('no_per', 'hard'))),
    "table2.selection_gain": lambda: pct1(_gain(('robust_lr', 'generalization'), ('robust_lr_val', 'generalization'))),
}
BLOCKS = {
    "findings_attempts": Block(tuple(f"results/runs/{v}/eval_all.json" for _, _, v, _ in ATTEMPTS), attempts),
    "findings_chain": Block((TABLE2, *(f"results/runs/{v}/eval_all.json" for _, v in CHAIN)), chain),
}
