"""What `scripts/robustness.py` runs; the script parses the flags and calls these. The script's own text:

Robustness to real-sensor faults: greedy success of committed policies with each fault alone, over a grid
of levels (world.md §16), on Hard and fresh geometries → JSON and a figure "success vs fault level".
"""

from __future__ import annotations

from pathlib import Path

# Each fault alone: name → (the levels it sets at x, the grid of x, the unit). Beam dropout has two modes.
GRID = {
    "lidar_noise": (lambda x: {"lidar_noise": x}, (0.01, 0.03, 0.05, 0.1, 0.2), "σ, m"),
    "dropout_max_range": (lambda x: {"beam_dropout": x}, (0.05, 0.1, 0.2, 0.4), "probability"),
    "dropout_zero": (lambda x: {"beam_dropout": x, "dropout_zero": 1.0}, (0.05, 0.1, 0.2, 0.4), "probability"),
    "scan_offset": (lambda x: {"scan_offset": x}, (0.02, 0.05, 0.1, 0.2), "rad"),
    "v_noise": (lambda x: {"v_noise": x}, (0.02, 0.05, 0.1, 0.2), "σ, m/s"),
    "omega_noise": (lambda x: {"omega_noise": x}, (0.05, 0.1, 0.2, 0.4), "σ, rad/s"),
    "slip": (lambda x: {"slip": x}, (0.1, 0.2, 0.3, 0.5), "fraction of v lost"),
    "latency": (lambda x: {"latency": int(x)}, (1, 2, 3), "steps"),
    "odom_drift": (lambda x: {"odom_drift": x}, (0.001, 0.002, 0.005, 0.01), "σ per step, m and rad"),
}
QUICK = {"lidar_noise": (GRID["lidar_noise"][0], (0.1,), "σ, m"), "latency": (GRID["latency"][0], (2,), "steps")}
GEOMETRIES = ("hard", "generalization")


def _runs(items: list[str]) -> dict[str, Path]:
    runs = {}
    for item in items:
        label, sep, path = item.partition("=")
        run = Path(path)
        if not sep or not label or not sorted(run.glob("seed*/policy.msgpack")):
            raise ValueError(f"--run must be LABEL=DIR with seed*/policy.msgpack under DIR, got {item!r}")
        runs[label] = run
    return runs


def measure(runs: dict[str, Path], grid: dict, episodes: int, key: int) -> dict:
    """{label: {fault: {"levels": [...], geometry: [[success per seed] per level]}}}, level 0 first."""
    import jax

    import lfjax
    from lfjax.evaluation.evaluator import evaluate_many

    def success(policies: list, geometry: str, faults: dict) -> list[float]:  # one program for all seeds
        return [m["success_rate"] for m in evaluate_many(policies, geometry, episodes, jax.random.PRNGKey(key),
                                                         faults=faults)]

    out: dict = {}
    for label, run in runs.items():
        seeds = sorted(run.glob("seed*/policy.msgpack"))
        policies = [lfjax.load_policy(p.parent) for p in seeds]
        nominal = {g: success(policies, g, {}) for g in GEOMETRIES}
        res: dict = {"seeds": [p.parent.name for p in seeds]}
        for fault, (levels_at, xs, unit) in grid.items():
            rows = {g: [nominal[g]] for g in GEOMETRIES}
            for x in xs:
                for g in GEOMETRIES:
                    rows[g].append(success(policies, g, levels_at(x)))
            res[fault] = {"levels": [0.0, *xs], "unit": unit, **rows}
            print(f"{label:>14} {fault:>18}: hard " + " ".join(f"{sum(r) / len(r):.2f}" for r in rows["hard"])
                  + " | fresh " + " ".join(f"{sum(r) / len(r):.2f}" for r in rows["generalization"]), flush=True)
        out[label] = res
    return out


def figure(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    faults = [f for f in next(iter(results.values())) if f != "seeds"]
    cols = 3
    rows = -(-len(faults) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False)
    for ax, fault in zip(axes.flat, faults):
        for i, (label, res) in enumerate(results.items()):
            levels = res[fault]["levels"]
            for g, style in (("hard", "-"), ("generalization", "--")):
                s = np.asarray(res[fault][g]) * 100  # [levels, seeds]
                ax.plot(levels, s.mean(1), style, color=f"C{i}", marker="o", ms=3,
                        label=f"{label} ({'Hard' if g == 'hard' else 'fresh'})")
                ax.fill_between(levels, s.min(1), s.max(1), color=f"C{i}", alpha=0.08)
        ax.set_title(fault, fontsize=10)
        ax.set_xlabel(res[fault]["unit"], fontsize=8)
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(faults):]:
        ax.axis("off")
    axes[0, 0].set_ylabel("greedy success, % (mean, min–max band)", fontsize=8)
    axes[0, 0].legend(fontsize=6, loc="lower left")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


def table(results: dict) -> str:
    """Markdown: one row per fault and level, per run the mean Hard / fresh success over seeds (%)."""
    labels = list(results)
    head = "| fault | level | " + " | ".join(f"{k} Hard / fresh %" for k in labels) + " |"
    lines = [head, "|" + "---|" * (2 + len(labels))]
    faults = [f for f in results[labels[0]] if f != "seeds"]
    mean = lambda r: 100 * sum(r) / len(r)  # noqa: E731
    for i, fault in enumerate(faults):
        for j, x in enumerate(results[labels[0]][fault]["levels"]):
            if j == 0 and i > 0:
                continue  # the nominal row once, at the top
            cells = [f"{mean(results[k][fault]['hard'][j]):.1f} / {mean(results[k][fault]['generalization'][j]):.1f}"
                     for k in labels]
            unit = results[labels[0]][fault]["unit"]
            lines.append(f"| {'none' if j == 0 else fault} | {'–' if j == 0 else f'{x:g} ({unit})'} | "
                         + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
