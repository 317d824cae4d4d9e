#!/usr/bin/env python
"""When and where platoon robots touch: per leader folder and follower law, every robot–robot collision of N
followers on a geometry under a channel, with its time and the pair of robots (`lfjax.evaluation.platoon.robot_contacts`),
and a count by second and by the pair's rear follower.

    python scripts/platoon_contacts.py --policy results/runs/platoon8_cacc_val/seed0:cacc \
        --policy results/runs/platoon8_val/seed0:dcacc --packet-loss 0.3 --burst-length 5 --episodes 1000 \
        --out results/platoon/contacts.json
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import shlex
import sys
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", action="append", required=True, help="FOLDER:LAW (repeatable)")
    ap.add_argument("--geometry", default="hard")
    ap.add_argument("--followers", type=int, default=8)
    ap.add_argument("--packet-loss", type=float, default=0.3)
    ap.add_argument("--burst-length", type=float, default=5.0)
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--key", type=int, default=0, help="episode k runs on fold_in(PRNGKey(key), k)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    if any(":" not in p for p in args.policy):
        ap.error(f"--policy must be FOLDER:LAW, got {args.policy}")
    import jax

    from lfjax import load_policy
    from lfjax.evaluation.platoon import robot_contacts
    from lfjax.provenance import git_commit, host_cpu

    t0, rows = time.time(), []
    for spec in args.policy:
        folder, law = spec.rsplit(":", 1)
        policy = load_policy(folder)
        cfg = dataclasses.replace(policy.env_config, num_followers=args.followers, follower_law=law,
                                  bursts=args.burst_length > 0)
        hits = robot_contacts(policy, args.geometry, cfg, args.packet_loss, args.burst_length, args.episodes,
                              jax.random.PRNGKey(args.key))
        rows.append({"policy": folder, "follower_law": law, "contacts": hits, "count": len(hits),
                     "by_second": dict(sorted(collections.Counter(int(h["t_s"]) for h in hits).items())),
                     "by_rear_follower": dict(sorted(collections.Counter(h["pair"][1] for h in hits).items()))})
        print(f"{folder} {law}: {len(hits)} robot–robot collisions in {args.episodes} episodes; by second "
              f"{rows[-1]['by_second']}, by rear follower {rows[-1]['by_rear_follower']}", flush=True)
    out = {"command": "python scripts/platoon_contacts.py " + " ".join(shlex.quote(a) for a in (argv or sys.argv[1:])),
           "git_commit": git_commit(), "cpu": host_cpu(), "geometry": args.geometry, "num_followers": args.followers,
           "packet_loss": args.packet_loss, "burst_length": args.burst_length, "episodes": args.episodes,
           "wall_s": round(time.time() - t0, 1), "rows": rows}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
