#!/usr/bin/env python
"""Evaluate policies on platoons (world.md §17): N followers × packet loss × topology × success mode, on Hard
and fresh generalization geometries; write one JSON row per cell (with the command and git commit).

    python scripts/platoon_eval.py --policy waypoint --policy results/runs/full/seed0 --episodes 200 \\
        --out results/platoon/grid.json
    python scripts/platoon_eval.py --policy waypoint --followers 1 2 --packet-loss 0 --episodes 4 --out /tmp/g.json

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

ROOT = Path(__file__).resolve().parents[1]


def _load(spec: str):
    import lfjax
    from lfjax.baselines import APFController, RandomPolicy, WaypointController

    make = {"waypoint": WaypointController, "apf": APFController, "random": RandomPolicy}
    if spec in make:
        return spec, make[spec]()
    path = Path(spec)
    file = path / "policy.msgpack" if path.is_dir() else path
    if not file.is_file():
        raise ValueError(f"--policy {spec!r} is neither one of {sorted(make)} nor a policy.msgpack (or a folder with one)")
    name = "/".join(file.parent.parts[-2:]) if path.is_dir() or file.name == "policy.msgpack" else file.stem
    return name, lfjax.load_policy(file)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", action="append", required=True, help="waypoint | apf | random | path (repeatable)")
    ap.add_argument("--geometry", nargs="+", default=["hard", "generalization"])
    ap.add_argument("--followers", nargs="+", type=int, default=list(range(1, 7)))
    ap.add_argument("--packet-loss", nargs="+", type=float, default=[0.0, 0.1, 0.3])
    ap.add_argument("--topology", nargs="+", default=["predecessor", "leader"])
    ap.add_argument("--success-mode", nargs="+", default=["leader", "platoon"])
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--seed", type=int, default=None, help="evaluation key (default: lfjax.evaluate.EVAL_KEY)")
    ap.add_argument("--out", required=True, help="the JSON to write")
    args = ap.parse_args(argv)

    import jax

    from lfjax.platoon import platoon_grid
    from lfjax.provenance import git_commit

    try:
        policies = dict(_load(p) for p in args.policy)
        t0 = time.time()
        key = None if args.seed is None else jax.random.PRNGKey(args.seed)
        rows = platoon_grid(policies, args.geometry, args.followers, args.packet_loss, args.topology,
                            args.success_mode, args.episodes, key,
                            progress=lambda r: print(f"{r['policy']:>16} {r['geometry']:>14} N={r['num_followers']} "
                                                     f"loss={r['packet_loss']:.2f} {r['topology']:>11} "
                                                     f"{r['success_mode']:>7}: success {r['success_rate']:.3f}",
                                                     flush=True))
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    out = {"command": "python scripts/platoon_eval.py " + " ".join(shlex.quote(a) for a in (argv or sys.argv[1:])),
           "git_commit": git_commit(), "episodes": args.episodes, "wall_s": round(time.time() - t0, 1), "rows": rows}
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {path} ({len(rows)} rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
