#!/usr/bin/env python
"""Success map: greedy success over a grid of (gap_x, door_y) at the Hard widths (gap 2.0, door 1.0,
d_coll 0.50, wall at y = 4.0), each cell a fixed geometry with the evaluator's start jitter. The grid spans
every gap and door position the full-strength randomisation can draw with the wall at its default height
(gap_x ∈ [2, 6], door_y ∈ [5.5, 7.0]). One compiled rollout serves every cell and every policy of one
architecture (`lfjax.evaluate`'s cache); the script reports the first call's and the later calls' times.

    python scripts/success_map.py --policy results/runs/pqn/seed0 --name pqn_seed0 --episodes 100
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
GAP_X = np.linspace(2.0, 6.0, 9)
DOOR_Y = np.linspace(5.5, 7.0, 7)


def success_map(policy, episodes: int, key) -> tuple[np.ndarray, list[float]]:
    """[len(DOOR_Y), len(GAP_X)] success rates and the wall time of every evaluate call."""
    import lfjax
    from lfjax.env import geometry as geo

    grid = np.zeros((len(DOOR_Y), len(GAP_X)))
    times = []
    for i, dy in enumerate(DOOR_Y):
        for j, gx in enumerate(GAP_X):
            params = geo.fixed_geometry(gap_x=float(gx), door_y=float(dy), gap_width=2.0, door_width=1.0, d_coll=0.5)
            t = time.perf_counter()
            grid[i, j] = lfjax.evaluate(policy, params, num_episodes=episodes, key=key)["success_rate"]
            times.append(time.perf_counter() - t)
    return grid, times


def plot(grid: np.ndarray, title: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.2, 3.6))
    dx, dy = (GAP_X[1] - GAP_X[0]) / 2, (DOOR_Y[1] - DOOR_Y[0]) / 2
    im = ax.imshow(100 * grid, origin="lower", vmin=0, vmax=100, cmap="viridis", aspect="auto",
                   extent=(GAP_X[0] - dx, GAP_X[-1] + dx, DOOR_Y[0] - dy, DOOR_Y[-1] + dy))
    for i, y in enumerate(DOOR_Y):
        for j, x in enumerate(GAP_X):
            v = 100 * grid[i, j]
            ax.text(x, y, f"{v:.0f}", ha="center", va="center", fontsize=7, color="white" if v < 60 else "black")
    ax.set_xlabel("gap centre x (m)")
    ax.set_ylabel("door centre y (m)")
    ax.set_title(title, fontsize=9)
    fig.colorbar(im, ax=ax, label="greedy success (%)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", action="append", required=True, help="a seed dir or policy file (repeatable)")
    ap.add_argument("--name", action="append", required=True, help="one name per --policy (figure file name)")
    ap.add_argument("--episodes", type=int, default=100, help="episodes per cell")
    ap.add_argument("--key", type=int, default=None, help="PRNG key (default: lfjax.evaluation.EVAL_KEY)")
    ap.add_argument("--figures", default=str(ROOT / "results" / "figures"))
    ap.add_argument("--out", default=str(ROOT / "results" / "success_maps.json"))
    args = ap.parse_args(argv)
    if len(args.name) != len(args.policy):
        print("error: give one --name per --policy", file=sys.stderr)
        return 2
    if args.episodes < 1:
        print(f"error: --episodes must be an int in [1, inf), got {args.episodes}", file=sys.stderr)
        return 2

    import jax

    import lfjax
    from lfjax.evaluation.evaluator import EVAL_KEY
    from lfjax.provenance import git_commit, host_cpu

    key = jax.random.PRNGKey(EVAL_KEY if args.key is None else args.key)
    out_path = Path(args.out)
    data = json.loads(out_path.read_text()) if out_path.is_file() else {"maps": {}}
    for name, path in zip(args.name, args.policy):
        grid, times = success_map(lfjax.load_policy(path), args.episodes, key)
        fig = Path(args.figures) / f"success_map_{name}.png"
        plot(grid, f"{name}: greedy success, Hard widths ({args.episodes} episodes per cell)", fig)
        data["maps"][name] = {
            "policy": str(path), "episodes_per_cell": args.episodes, "key": EVAL_KEY if args.key is None else args.key,
            "gap_x": GAP_X.tolist(), "door_y": DOOR_Y.tolist(), "success": grid.round(4).tolist(),
            "mean": round(float(grid.mean()), 4), "min": round(float(grid.min()), 4),
            "first_call_s": round(times[0], 2), "later_call_s_median": round(float(np.median(times[1:])), 3),
            "figure": str(fig.relative_to(ROOT) if fig.is_relative_to(ROOT) else fig),
            "git_commit": git_commit(), "cpu": host_cpu(),
        }
        print(f"{name}: mean {100 * grid.mean():.1f}%, min {100 * grid.min():.1f}%; first call {times[0]:.2f} s, "
              f"later calls {np.median(times[1:]):.3f} s (median) → {fig}")
    data["command"] = "python scripts/success_map.py " + " ".join(argv or sys.argv[1:])
    out_path.parent.mkdir(parents=True, exist_ok=True)
    out_path.write_text(json.dumps(data, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
