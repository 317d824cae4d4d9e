"""What `scripts/time_to_solve.py` runs; the script parses the flags and calls these. The script's own text:

Time to solve: greedy Hard and fresh-geometry success of a run's policy snapshots against the wall-clock
seconds (and env steps) of training at which each was taken. Prints a table, writes JSON and a figure.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
GEOMS = ("hard", "generalization")


def seed_dirs(run: Path) -> list[Path]:
    """Every seed<k>/ with snapshots under `run` (directly, or inside per-seed runs `seed<k>_run/`)."""
    found = sorted(run.glob("seed*/snapshots")) + sorted(run.glob("seed*_run/seed*/snapshots"))
    return [p.parent for p in found]


def seed_curve(seed_dir: Path, episodes: int, key) -> list[dict]:
    """One point per snapshot: wall_s, env_steps, episodes and greedy success on GEOMS."""
    import lfjax
    from lfjax.monitor import read_log

    log = {r["episodes"]: r for r in read_log(seed_dir)}
    points = []
    for snap in sorted((seed_dir / "snapshots").glob("ep*.msgpack")):
        row = log[int(snap.stem[2:])]
        policy = lfjax.load_policy(snap)
        p = {"wall_s": row["wall_s"], "env_steps": row["env_steps"], "episodes": row["episodes"]}
        for g in GEOMS:
            p[g] = lfjax.evaluate(policy, g, num_episodes=episodes, key=key)["success_rate"]
        points.append(p)
    return points


def _solved(p: dict, target: float) -> bool:
    return all(p[g] >= target for g in GEOMS)


def first_solved(points: list[dict], target: float) -> dict | None:
    """The first snapshot with every geometry at ≥ target (None: never)."""
    for p in points:
        if _solved(p, target):
            return {k: p[k] for k in ("wall_s", "env_steps", "episodes")}
    return None


def held_from(points: list[dict], target: float) -> dict | None:
    """The first snapshot from which every later one also has every geometry at ≥ target (None: the last
    snapshot misses it): when the run is solved and stays solved."""
    held = None
    for p in reversed(points):
        if not _solved(p, target):
            break
        held = {k: p[k] for k in ("wall_s", "env_steps", "episodes")}
    return held


def share_solved_after(points: list[dict], target: float, start: dict | None) -> float | None:
    """Of the snapshots after `start` (the first solved one), the share that are solved too (None: no start)."""
    if start is None:
        return None
    later = [p for p in points if p["episodes"] > start["episodes"]]
    return sum(_solved(p, target) for p in later) / len(later) if later else None


def plot(data: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    colors = plt.get_cmap("tab10").colors
    one_run = len(data["runs"]) == 1  # then a colour per seed, else a colour per run
    for ax, g in zip(axes, GEOMS):
        for i, (label, seeds) in enumerate(data["runs"].items()):
            for j, (name, d) in enumerate(seeds.items()):
                t = [p["wall_s"] for p in d["points"]]
                colour = colors[(j if one_run else i) % len(colors)]
                ax.plot(t, [100 * p[g] for p in d["points"]], color=colour, alpha=0.8, lw=1.2, marker=".", ms=3,
                        label=f"{label} {name}" if one_run else (label if j == 0 else None))
        ax.set_xscale("log")
        ax.set_xlabel("wall-clock seconds of training (2 CPU cores)")
        ax.set_title(f"{g}: greedy success ({data['episodes']} episodes per point)", fontsize=9)
        ax.axhline(100 * data["target"], color="grey", lw=0.8, ls="--")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("success %")
    axes[0].legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
