"""The README's headline: its table and paragraph, read from `results/table2.json` (every committed policy
re-evaluated by `scripts/make_figures.py`) and `results/pqn_solve.json` (the default trained from scratch,
`scripts/bench_solve.py`), and its figure (`docs/figures/headline.png`). `scripts/render_blocks.py` writes both."""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# (row label, variant in table2.json): the paper's Full, our best DQN variant, the default learner
ROWS = (("Full: the paper's architecture and protocol", "full"),
        ("best DQN variant (`robust_lr_val`, ours)", "robust_lr_val"),
        ("PQN, the default (`configs/pqn.yaml`)", "pqn"))


def _cell(agg: dict) -> str:
    lo, hi = agg["success_rate_ci95_seeds"] or [agg["success_rate"]] * 2
    return f"{100 * agg['success_rate']:.1f}% [{100 * lo:.1f}, {100 * hi:.1f}]"


def _paper(value: float | None) -> str:
    return "–" if value is None else f"{value:g}%"


def render(results: Path = ROOT / "results") -> str:
    """The markdown block (without the markers)."""
    table = json.loads((results / "table2.json").read_text())
    solve = json.loads((results / "pqn_solve.json").read_text())
    lines = ["| row | paper: Hard | lfjax: Hard | paper: fresh geometries | lfjax: fresh geometries | seeds | trained at |",
             "|---|---|---|---|---|---|---|"]
    for label, v in ROWS:
        d, paper = table["variants"][v], table["paper"].get(v, {})
        commits = [f"`{c[:7]}`" for c in d.get("trained_at", {}).get("git_commits", [])]
        commits = f"{commits[0]} … {commits[-1]} ({len(commits)} commits)" if len(commits) > 2 else ", ".join(commits) or "–"
        lines.append(f"| {label} | {_paper(paper.get('success'))} | {_cell(d['aggregate']['hard'])} | "
                     f"{_paper(paper.get('generalization'))} | {_cell(d['aggregate']['generalization'])} | "
                     f"{d['aggregate']['hard']['seeds']} | {commits} |")
    s = solve["summary"]
    cpu = solve["cpu"].split(";")[0]
    lines += ["", f"Evaluated by `{table['command']}` at `{table['git_commit'][:7]}` on {table['cpu'].split(';')[0]} "
              f"({table['episodes']} greedy episodes per seed and geometry, the evaluation key; mean over seeds "
              "[95% stratified-bootstrap interval]). The default from scratch (`results/pqn_solve.json`, "
              f"`{solve['git_commit'][:7]}`, {cpu}): **{s['solved']} of {s['seeds']} seeds solved** (Hard and fresh "
              f"geometries both ≥ 99%); time to solve {s['time_to_solve_s_median']:.0f} s median per seed, "
              f"{s['time_to_solve_s_max']:.0f} s max (the training process: start-up, compile or the compiled "
              "program from JAX's cache, training; each seed alone, the first compiling), "
              f"{s['wall_s_median']:.0f} s with the evaluation; "
              f"lowest seed: Hard {100 * s['hard_min']:.1f}%, fresh {100 * s['generalization_min']:.1f}%."]
    return "\n".join(lines)


FIGURE = ROOT / "docs" / "figures" / "headline.png"


def figure(results: Path = ROOT / "results", path: Path = FIGURE) -> Path:
    """The headline rows as bars: the paper's number (hatched, where it gives one) beside lfjax's mean with its
    95% interval, on Hard and on fresh geometries."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = json.loads((results / "table2.json").read_text())
    fig, axes = plt.subplots(1, 2, figsize=(9.5, 2.6), sharey=True)
    colours = plt.get_cmap("tab10")
    for ax, (g, title, paper_key) in zip(axes, (("hard", "Hard", "success"),
                                                ("generalization", "fresh geometries", "generalization"))):
        for i, (_, v) in enumerate(ROWS):
            agg = table["variants"][v]["aggregate"][g]
            lo, hi = agg["success_rate_ci95_seeds"] or [agg["success_rate"]] * 2
            m = 100 * agg["success_rate"]
            ax.barh(i + 0.2, m, 0.38, xerr=[[m - 100 * lo], [100 * hi - m]], color=colours(i), capsize=3,
                    label="lfjax" if i == 0 else None)
            paper = table["paper"].get(v, {}).get(paper_key)
            if paper is not None:
                ax.barh(i - 0.2, paper, 0.38, color="white", edgecolor=colours(i), hatch="//",
                        label="paper" if i == 0 else None)
        ax.set_title(title, fontsize=10)
        ax.set_xlim(0, 105)
        ax.set_xlabel("greedy success %")
        ax.grid(axis="x", alpha=0.3)
    axes[0].set_yticks(range(len(ROWS)), [label.split(" (")[0].split(":")[0] for label, _ in ROWS], fontsize=9)
    axes[0].invert_yaxis()
    axes[1].legend(loc="lower right", fontsize=8, frameon=True)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
