#!/usr/bin/env python
"""Evaluate a trained run (every seed) or a baseline controller; print a table and write JSON.

    python scripts/evaluate.py --run runs/full --geometry hard --episodes 500
    python scripts/evaluate.py --controller waypoint --geometry all --episodes 500
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

GEOMETRIES = ("easy", "medium", "hard", "generalization")


def _policies(args):
    import lfjax
    from lfjax.baselines import APFController, RandomPolicy, WaypointController

    if args.controller:
        make = {"waypoint": WaypointController, "apf": APFController, "random": RandomPolicy}
        if args.controller not in make:
            raise ValueError(f"--controller must be one of {sorted(make)}, got {args.controller!r}")
        return {args.controller: make[args.controller]()}
    run = Path(args.run)
    seeds = sorted(p for p in run.glob("seed*") if (p / "policy.msgpack").is_file())
    if not seeds:
        raise ValueError(f"--run {str(run)!r} holds no seed*/policy.msgpack")
    return {p.name: lfjax.load_policy(p) for p in seeds}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--run", help="a run directory (every seed<k>/policy.msgpack in it is evaluated)")
    src.add_argument("--controller", help="waypoint | apf | random")
    ap.add_argument("--geometry", default="hard", help="easy | medium | hard | generalization | all")
    ap.add_argument("--episodes", type=int, default=500)
    ap.add_argument("--key", type=int, default=None, help="evaluation PRNG key (default: lfjax.evaluate.EVAL_KEY)")
    ap.add_argument("--out", default=None, help="JSON output (default: <run>/eval_<geometry>.json or results/)")
    args = ap.parse_args(argv)
    try:
        geoms = GEOMETRIES if args.geometry == "all" else (args.geometry,)
        for g in geoms:
            if g not in GEOMETRIES:
                raise ValueError(f"--geometry must be one of {list(GEOMETRIES) + ['all']}, got {g!r}")
        if args.episodes < 1:
            raise ValueError(f"--episodes must be an int in [1, inf), got {args.episodes}")
        policies = _policies(args)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2

    import jax

    import lfjax
    from lfjax.evaluate import EVAL_KEY
    from lfjax.provenance import git_commit

    key = jax.random.PRNGKey(EVAL_KEY if args.key is None else args.key)
    results = {}
    print(f"{'policy':<12} {'geometry':<15} {'success':>8} {'collision':>9} {'timeout':>8} {'time s':>12} {'final m':>12}")
    for name, policy in policies.items():
        for g in geoms:
            t = time.time()
            m = lfjax.evaluate(policy, g, num_episodes=args.episodes, key=key)
            m["eval_wall_s"] = round(time.time() - t, 2)
            results.setdefault(name, {})[g] = m
            ttg = "–" if m["time_to_goal_mean"] is None else f"{m['time_to_goal_mean']:.1f}±{m['time_to_goal_std']:.1f}"
            print(f"{name:<12} {g:<15} {100 * m['success_rate']:>7.1f}% {100 * m['collision_rate']:>8.1f}% "
                  f"{100 * m['timeout_rate']:>7.1f}% {ttg:>12} "
                  f"{m['final_distance_mean']:>6.2f}±{m['final_distance_std']:.2f}")
    out = Path(args.out) if args.out else (
        Path(args.run) / f"eval_{args.geometry}.json" if args.run else
        Path("results") / f"eval_{args.controller}_{args.geometry}.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    payload = {"command": "python scripts/evaluate.py " + " ".join(argv or sys.argv[1:]), "git_commit": git_commit(),
               "episodes": args.episodes, "key": EVAL_KEY if args.key is None else args.key, "results": results}
    out.write_text(json.dumps(payload, indent=1) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
