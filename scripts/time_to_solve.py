#!/usr/bin/env python
"""Time to solve: greedy Hard and fresh-geometry success of a run's policy snapshots against the wall-clock
seconds (and env steps) of training at which each was taken. Prints a table, writes JSON and a figure.

    python scripts/bench_solve.py --config configs/pqn.yaml --set run.snapshot_every=2 --seed 0..4 \\
        --out $LFJAX_RUNS/tts/solve.json --runs $LFJAX_RUNS/tts/pqn      # seeds trained alone, with snapshots
    python scripts/time_to_solve.py --run pqn=$LFJAX_RUNS/tts/pqn \\
        --out results/time_to_solve.json --figure results/figures/time_to_solve.png

`--run LABEL=DIR` (repeatable) names a run whose seeds kept snapshots (`snapshot_every`); DIR may also hold
one run per seed as `DIR/seed<k>_run/` (seeds trained alone). A snapshot's time is the `wall_s` of the log
line of the chunk that wrote it: seconds since that process's training loop started, the first chunk's
compile included (`run.json` says whether seeds were trained alone or vmapped together). `--merge JSON`
(repeatable) keeps the seeds an earlier call scored (same episodes, key and target), so seeds can be scored as
their runs finish.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", "--run", dest="run", action="append", default=[], help="LABEL=DIR (repeatable)")
    ap.add_argument("--merge", action="append", default=[],
                    help="an earlier output JSON whose scored seeds are kept (repeatable; same episodes and key)")
    ap.add_argument("--episodes", type=int, default=None, help="per snapshot and geometry (default: solved's 500)")
    ap.add_argument("--target", type=float, default=None, help="success both must reach (default: solved's 0.99)")
    ap.add_argument("--key", type=int, default=None, help="PRNG key (default: lfjax.evaluate.EVAL_KEY)")
    ap.add_argument("--out", default=str(ROOT / "results" / "time_to_solve.json"))
    ap.add_argument("--figure", default=str(ROOT / "results" / "figures" / "time_to_solve.png"))
    ap.add_argument("--replot", default=None, help="only redraw --figure from this output JSON")
    args = ap.parse_args(argv)
    if args.replot:
        plot(json.loads(Path(args.replot).read_text()), Path(args.figure))
        return 0
    if not args.run and not args.merge:
        ap.error("give at least one --run LABEL=DIR or --merge JSON")
    runs = {}
    for item in args.run:
        label, sep, d = item.partition("=")
        if not sep or not seed_dirs(Path(d)):
            print(f"error: --run must be LABEL=DIR with seed*/snapshots under DIR, got {item!r}", file=sys.stderr)
            return 2
        runs[label] = Path(d)

    import jax

    from lfjax.evaluate import EVAL_KEY, SOLVED_EPISODES, SOLVED_SUCCESS
    from lfjax.provenance import command_line, stamp

    args.episodes = SOLVED_EPISODES if args.episodes is None else args.episodes
    args.target = SOLVED_SUCCESS if args.target is None else args.target
    key = jax.random.PRNGKey(EVAL_KEY if args.key is None else args.key)
    data = {**stamp(command_line("python scripts/time_to_solve.py", argv)), "episodes": args.episodes,
            "target": args.target, "key": EVAL_KEY if args.key is None else args.key,
            "runs": {}, "summary": {}, "merged": []}
    for path in args.merge:  # seeds scored by an earlier call (e.g. while another run was still training)
        old = json.loads(Path(path).read_text())
        if (old["episodes"], old["key"], old["target"]) != (data["episodes"], data["key"], data["target"]):
            print(f"error: --merge {path}: episodes, key and target must match this call's", file=sys.stderr)
            return 2
        for label, seeds in old["runs"].items():
            data["runs"].setdefault(label, {}).update(seeds)
        data["merged"].append({"file": path, "command": old["command"], "git_commit": old["git_commit"]})
    for label, run in runs.items():
        seeds = data["runs"].setdefault(label, {})
        for sd in seed_dirs(run):
            points = seed_curve(sd, args.episodes, key)
            seeds[sd.name] = {"points": points}
            print(f"{label} {sd.name}: {len(points)} snapshots, solved at {first_solved(points, args.target)}")
    for label, seeds in data["runs"].items():
        for d in seeds.values():  # merged seeds too: every summary field from the points themselves
            d["solved_at"] = first_solved(d["points"], args.target)
            d["held_from"] = held_from(d["points"], args.target)
            d["share_solved_after"] = share_solved_after(d["points"], args.target, d["solved_at"])
        solved = [d["solved_at"] for d in seeds.values() if d["solved_at"]]
        data["summary"][label] = {
            "seeds": len(seeds), "solved": len(solved),
            "wall_s_to_solve": sorted(x["wall_s"] for x in solved),
            "env_steps_to_solve": sorted(x["env_steps"] for x in solved),
            "median_env_steps_to_solve": float(np.median([x["env_steps"] for x in solved])) if solved else None,
            "held_from_wall_s": [d["held_from"]["wall_s"] if d["held_from"] else None for d in seeds.values()],
            "share_solved_after": [d["share_solved_after"] for d in seeds.values()],
        }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(data, indent=1) + "\n")
    plot(data, Path(args.figure))
    print(json.dumps(data["summary"], indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
