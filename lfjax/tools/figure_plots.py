"""The figures of Table 2 (results/figures/): success per row and geometry (Fig. 3), the performance profiles, the
learning curves and the value estimates, drawn from the table and training logs `lfjax.tools.figures` gathers
(scripts/make_figures.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lfjax.analysis import GEOMETRIES, performance_profiles
from lfjax.tools.table_rows import PAPER_GROUP, ROOT, _group, _label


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


def draw_figures(table: dict, logs: dict, figs: Path) -> None:
    """Every figure into the folder `figs`: fig3_success, performance_profile, learning_curves, q_values."""
    import matplotlib

    matplotlib.use("Agg")

    figs.mkdir(parents=True, exist_ok=True)
    draw_success_bars(table, figs / "fig3_success.png")
    draw_performance_profile(table, figs / "performance_profile.png")
    groups = [(title, {v: lg for v, lg in logs.items() if (_group(v) == PAPER_GROUP) == paper})
              for title, paper in (("the paper's protocol", True), ("ours", False))]
    groups = [(title, g) for title, g in groups if g]
    if groups:
        draw_learning_curves(groups, figs / "learning_curves.png")
        plot_q_values(groups, figs / "q_values.png")


def draw_success_bars(table: dict, path: Path) -> None:
    """Fig. 3: greedy success per row and geometry, mean over seeds with the 95% interval (controllers: Wilson)."""
    import matplotlib.pyplot as plt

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
    fig.savefig(path, dpi=110)
    plt.close(fig)


def draw_learning_curves(groups: list, path: Path) -> None:
    """Training success and return (last 100 episodes) per row, mean over seeds with the min–max band; one row of
    panels per group, so the paper-protocol rows are not drawn over by our variants' curves."""
    import matplotlib.pyplot as plt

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
    fig.savefig(path, dpi=110)
    plt.close(fig)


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
