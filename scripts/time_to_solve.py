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

from lfjax.tools.time_to_solve import ROOT, first_solved, held_from, plot, seed_curve, seed_dirs, share_solved_after


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", "--run", dest="run", action="append", default=[], help="LABEL=DIR (repeatable)")
    ap.add_argument("--merge", action="append", default=[],
                    help="an earlier output JSON whose scored seeds are kept (repeatable; same episodes and key)")
    ap.add_argument("--episodes", type=int, default=None, help="per snapshot and geometry (default: solved's 500)")
    ap.add_argument("--target", type=float, default=None, help="success both must reach (default: solved's 0.99)")
    ap.add_argument("--key", type=int, default=None, help="PRNG key (default: lfjax.evaluation.EVAL_KEY)")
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

    from lfjax.evaluation.evaluator import EVAL_KEY, SOLVED_EPISODES, SOLVED_SUCCESS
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
