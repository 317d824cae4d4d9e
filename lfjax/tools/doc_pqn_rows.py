"""docs/pqn.md's tables of the paper's ablations under PQN, from Table 2's evaluation (`results/table2.json`): the
five rows beside the recipe they change, and each row against its retrain with snapshots (and the retrain's own
`results/runs/<row>_snapshots/eval_all.json`). `lfjax.tools.doc_numbers` merges FILES, VALUES and BLOCKS."""

from __future__ import annotations

from collections.abc import Callable

from lfjax.tools.blocks import Block, load
from lfjax.tools.doc_format import pct, pct1, span, table

FILES: dict[str, str] = {}  # Table 2 is `doc_numbers`' `table2`, the runs `doc_table2`'s `runs`
TABLE2 = "results/table2.json"
BUDGET = "results/pqn_budget_solve.json"  # the `pqn` row's first draw: seeds 0..7 of the recipe before the search
PQN_ABLATIONS = (("pqn_budget", "– (the recipe the rows change: trained to its budget, the last step kept)"),
                 ("pqn_no_stacking", "one frame instead of three (the paper's No Stacking)"),
                 ("pqn_uniform_actions", "the uniform 5 × 8 table (No Golden Ratio)"),
                 ("pqn_plain_head", "a plain Q head (No Dueling)"),
                 ("pqn_no_layernorm", "no LayerNorm in the torso"),
                 ("pqn_curriculum", "the paper's curriculum, boundaries at 3.5k / 10.5k episodes (25% / 75% of ≈ 14k)"))


def variant(v: str) -> dict:
    """One row of Table 2."""
    return load(TABLE2)["variants"][v]


def _per_seed(v: str, g: str) -> str:
    """The mean in bold, then each seed's rate (five or fewer) or their range (more)."""
    d = variant(v)
    rates = [s[g]["success_rate"] for s in d["per_seed"].values()]
    if min(rates) == 1:
        return "**100%** on every seed"
    each = " / ".join(pct(r) for r in rates) if len(rates) <= 5 else f"{span(rates, '')}, {len(rates)} seeds"
    return f"**{pct(d['aggregate'][g]['success_rate'])}%** ({each})"


def pqn_ablations() -> str:
    """The paper's ablations under PQN, each row beside the recipe it changes."""
    out = []
    for v, change in PQN_ABLATIONS:
        agg = variant(v)["aggregate"]
        out.append([f"`{v}`", change, _per_seed(v, "hard"), _per_seed(v, "generalization"),
                    f"{pct(agg['easy']['success_rate'])} / {pct(agg['medium']['success_rate'])}%"])
    return table(["row", "change", "Hard (per seed)", "fresh geometries (per seed)", "Easy / Medium"], out)


# -- each row against its retrain with snapshots ---------------------------------------------------------------------
RETRAINS = (("`pqn` (`pqn_snapshots`)", "pqn", "pqn_snapshots"),
            ("`pqn_no_stacking`", "pqn_no_stacking", "pqn_no_stacking_snapshots"),
            ("`pqn_uniform_actions`", "pqn_uniform_actions", "pqn_uniform_actions_snapshots"),
            ("`pqn_plain_head`", "pqn_plain_head", "pqn_plain_head_snapshots"),
            ("`pqn_no_layernorm`", "pqn_no_layernorm", "pqn_no_layernorm_snapshots"),
            ("`pqn_curriculum`", "pqn_curriculum", "pqn_curriculum_snapshots"),
            ("`pqn_faults` (nominal task; [Deploying](deploying.md#a-fault-robust-leader))", "pqn_faults",
             "pqn_faults_snapshots"))


def _first_draw(row: str, g: str) -> tuple[float, int]:
    """A row's first draw: its Table 2 mean and seeds (`pqn`: the recipe's seeds 0..7, trained alone)."""
    if row == "pqn":
        rates = [r[g]["success_rate"] for r in load(BUDGET)["per_seed"].values()]
        return sum(rates) / len(rates), len(rates)
    agg = variant(row)["aggregate"][g]
    return agg["success_rate"], agg["seeds"]


def _final(retrain: str) -> str:
    rates = [m["hard"]["success_rate"] for m in load(f"results/runs/{retrain}/eval_all.json")["results"].values()]
    mean = variant(retrain)["aggregate"]["hard"]["success_rate"]
    if min(rates) == 1:
        return "**100%** on every seed"
    return f"**{pct1(mean)}%** ({' / '.join(pct(x) for x in rates)})"


def _snapshots(retrain: str) -> str:
    seeds = load(f"results/runs/{retrain}/snapshots_eval.json")["seeds"].values()
    return (f"**{pct1(variant(retrain)['snapshots']['hard']['success_rate'])}%** "
            f"({' / '.join(pct(s['hard_mean']) for s in seeds)})")


def retrains() -> str:
    """Hard and fresh geometries of each row's first draw against its retrain: final policies and last snapshots."""
    out = []
    for label, row, retrain in RETRAINS:
        hard, n = _first_draw(row, "hard")
        first = f"{pct1(hard) if hard < 1 else pct(hard)}%" + (f" ({n} seeds)" if row == "pqn" else "")
        fresh = [_first_draw(row, "generalization")[0], variant(retrain)["aggregate"]["generalization"]["success_rate"],
                 variant(retrain)["snapshots"]["generalization"]["success_rate"]]
        out.append([label, first, _final(retrain), _snapshots(retrain), " / ".join(pct1(x) for x in fresh) + "%"])
    return table(["row", "Hard, first draw", "Hard, retrain: final (per seed)",
                  "Hard, retrain: last snapshots (per seed)",
                  "fresh geometries: first draw / retrain final / retrain snapshots"], out)


VALUES: dict[str, Callable[[], str]] = {}
BLOCKS = {
    "pqn_ablations": Block((TABLE2,), pqn_ablations),
    "pqn_retrains": Block((TABLE2, BUDGET, *(f"results/runs/{r}/{f}" for _, _, r in RETRAINS
                                             for f in ("eval_all.json", "snapshots_eval.json"))), retrains),
}
