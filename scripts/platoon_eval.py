#!/usr/bin/env python
"""Evaluate policies on platoons (world.md §17): N followers × packet loss × topology × success mode, on Hard
and fresh generalization geometries; write one JSON row per cell (with the command and git commit).

    python scripts/platoon_eval.py --policy waypoint --policy results/runs/full/seed0 --episodes 200 \\
        --out results/platoon/grid.json
    python scripts/platoon_eval.py --policy waypoint --followers 1 2 --packet-loss 0 --episodes 4 --out runs/g.json
    python scripts/platoon_eval.py render GRID.json [MORE.json ...] --table T.md --figure F.png [--pool-seeds]

A --policy is `waypoint`, `apf`, `random`, a `policy.msgpack` file or a directory holding one (e.g.
results/runs/<variant>/seed<k>). Defaults: the full grid N = 1..6 × loss {0, 0.1, 0.3} × both topologies ×
both success modes × {hard, generalization}.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path

from lfjax.tools.platoon_eval import _load, figure, law_figure, law_table, pool_seeds, table


def main(argv: list[str] | None = None) -> int:
    if argv is None:
        argv = sys.argv[1:]
    if argv and argv[0] == "render":  # platoon_eval.py render GRID.json [GRID2.json ...] --table T.md --figure F.png
        rp = argparse.ArgumentParser(prog="platoon_eval.py render")
        rp.add_argument("grid", nargs="+", help="one or more grid JSONs (their rows are rendered together)")
        rp.add_argument("--table", required=True)
        rp.add_argument("--figure", required=True)
        rp.add_argument("--pool-seeds", action="store_true", help="one row per variant: the mean over its seeds")
        rp.add_argument("--by-law", action="store_true",
                        help="the table by leader × follower law × N (platoon mode; seeds pooled; `law_table`)")
        ra = rp.parse_args(argv[1:])
        rows = [r for g in ra.grid for r in json.loads(Path(g).read_text())["rows"]]
        if ra.by_law:
            Path(ra.table).write_text(law_table(rows))
            law_figure(rows, Path(ra.figure))
        else:
            rows = pool_seeds(rows) if ra.pool_seeds else rows
            Path(ra.table).write_text(table(rows))
            figure(rows, Path(ra.figure))
        print(f"wrote {ra.table} and {ra.figure}")
        return 0
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", action="append", required=True, help="waypoint | apf | random | path (repeatable)")
    ap.add_argument("--geometry", nargs="+", default=["hard", "generalization"])
    ap.add_argument("--followers", nargs="+", type=int, default=list(range(1, 7)))
    ap.add_argument("--packet-loss", nargs="+", type=float, default=[0.0, 0.1, 0.3])
    ap.add_argument("--follower-law", nargs="+", default=["pd"], help="EnvConfig.follower_law: pd | pd_predict | cacc | dcacc")
    ap.add_argument("--burst-length", nargs="+", type=float, default=[0.0],
                    help="mean loss-burst lengths, messages (0: independent losses; Gilbert–Elliott, world.md §17)")
    ap.add_argument("--topology", nargs="+", default=["predecessor", "leader"])
    ap.add_argument("--success-mode", nargs="+", default=["leader", "platoon"])
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--key", "--seed", dest="seed", type=int, default=None,
                    help="evaluation key (default: lfjax.evaluation.EVAL_KEY)")
    ap.add_argument("--out", required=True, help="the JSON to write")
    args = ap.parse_args(argv)

    import jax

    from lfjax.evaluation.platoon import platoon_grid
    from lfjax.provenance import git_commit, host_cpu

    try:
        policies = dict(_load(p) for p in args.policy)
        t0 = time.time()
        key = None if args.seed is None else jax.random.PRNGKey(args.seed)
        rows = platoon_grid(policies, args.geometry, args.followers, args.packet_loss, args.topology,
                            args.success_mode, args.episodes, key, burst_lengths=args.burst_length,
                            follower_laws=args.follower_law,
                            progress=lambda r: print(f"{r['policy']:>16} {r['geometry']:>14} N={r['num_followers']} "
                                                     f"loss={r['packet_loss']:.2f} burst={r['burst_length']:g} "
                                                     f"{r['topology']:>11} "
                                                     f"{r['success_mode']:>7}: success {r['success_rate']:.3f}",
                                                     flush=True))
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    out = {"command": "python scripts/platoon_eval.py " + " ".join(shlex.quote(a) for a in (argv or sys.argv[1:])),
           "git_commit": git_commit(), "cpu": host_cpu(), "episodes": args.episodes, "wall_s": round(time.time() - t0, 1),
           "rows": rows}
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {path} ({len(rows)} rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
