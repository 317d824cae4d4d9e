#!/usr/bin/env python
"""Robustness to real-sensor faults: greedy success of committed policies with each fault alone, over a grid
of levels (world.md §16), on Hard and fresh geometries → JSON and a figure "success vs fault level".

    python scripts/robustness.py --run pqn=results/runs/pqn --run robust_lr_val=results/runs/robust_lr_val \
        --run pqn_faults=results/runs/pqn_faults --episodes 200 \
        --out results/robustness/robustness.json --figure results/figures/robustness.png
    python scripts/robustness.py --merge a.json --merge b.json --out both.json --figure both.png

Every point is `lfjax.evaluate(policy, geometry, episodes, key, faults={level: x})` for each seed (all seeds
of a run in one vmapped program, `lfjax.evaluation.evaluate_many`), with the fixed evaluation key (the same
episodes and start poses for every level, policy and seed); the level-0 point
is the nominal world. All levels of a policy architecture share one compiled rollout (the levels are traced).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

# Each fault alone: name → (the levels it sets at x, the grid of x, the unit). Beam dropout has two modes.
from lfjax.tools.robustness import GRID, QUICK, _runs, figure, measure, table


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", "--run", dest="run", action="append", default=[], help="LABEL=DIR (repeatable)")
    ap.add_argument("--merge", action="append", default=[],
                    help="an earlier robustness JSON whose runs join this one's (repeatable; no new measurement)")
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--key", type=int, default=None, help="evaluation key (default: lfjax.evaluation.EVAL_KEY)")
    ap.add_argument("--quick", action="store_true", help="a two-point grid (tests)")
    ap.add_argument("--out", default="results/robustness/robustness.json")
    ap.add_argument("--figure", default=None)
    ap.add_argument("--table", default=None, help="also write a Markdown table (mean over seeds per run)")
    args = ap.parse_args(argv)
    try:
        runs = _runs(args.run)
        if not runs and not args.merge:
            raise ValueError("give at least one --run LABEL=DIR or --merge FILE")
        if args.episodes < 1:
            raise ValueError(f"--episodes must be an int in [1, inf), got {args.episodes}")
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    from lfjax.evaluation.evaluator import EVAL_KEY
    from lfjax.provenance import git_commit, host_cpu

    key = EVAL_KEY if args.key is None else args.key
    t0 = time.time()
    results = measure(runs, QUICK if args.quick else GRID, args.episodes, key) if runs else {}
    merged = [json.loads(Path(f).read_text()) for f in args.merge]
    for m in merged:
        results.update(m["results"])
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    record = {"command": "python scripts/robustness.py " + " ".join(argv if argv is not None else sys.argv[1:]),
              "git_commit": git_commit(), "cpu": host_cpu(), "episodes": args.episodes, "key": key,
              "runs": {k: str(v) for k, v in runs.items()}, "wall_s": round(time.time() - t0, 1),
              "merged": [{"file": f, "command": m["command"], "git_commit": m["git_commit"]}
                         for f, m in zip(args.merge, merged)],
              "results": results}
    out.write_text(json.dumps(record, indent=1))
    if args.figure:
        figure(results, Path(args.figure))
    if args.table:
        Path(args.table).write_text(table(results))
    print(f"wrote {out}" + (f" and {args.figure}" if args.figure else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
