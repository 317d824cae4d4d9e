"""`lfjax rollout`: one episode of a trained policy or a controller, drawn the way the evaluator draws it, as a
GIF (`lfjax.viz.animation`) and/or an MCAP ROS 2 bag (`lfjax.recording`). `scripts/rollout.py` is its door.

    lfjax rollout --policy results/runs/pqn/seed0 --geometry hard --mcap runs/pqn_hard.mcap
    lfjax rollout --followers 8 --topology leader --packet-loss 0.3 --burst-length 5 --out runs/platoon.gif
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

from lfjax.cli import GEOMETRIES


def rollout_parser(prog: str = "lfjax rollout") -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=prog, description="One episode of a trained policy or a controller, drawn "
                                 "the way the evaluator draws it: a GIF (--out), and/or a ROS 2 bag (--mcap).")
    ap.add_argument("--policy", default="waypoint", help="waypoint, or a policy.msgpack (or a folder with one)")
    ap.add_argument("--geometry", default="hard", choices=GEOMETRIES)
    ap.add_argument("--seed", type=int, default=0, help="PRNG seed of the geometry / start-jitter sample")
    ap.add_argument("--out", default=None, help="a GIF (default without --mcap: docs/figures/waypoint_<geometry>.gif)")
    ap.add_argument("--mcap", default=None, metavar="PATH",
                    help="write the episode as an MCAP ROS 2 bag: /tf, /<robot>/odom, /leader/scan, /leader/cmd_vel, "
                         "/leader/action, /world/markers (lfjax.recording)")
    ap.add_argument("--every", type=int, default=2, help="one GIF frame every N env steps (default 2)")
    ap.add_argument("--fps", type=float, default=10.0)
    ap.add_argument("--dpi", type=int, default=80)
    ap.add_argument("--hold", type=float, default=1.5, help="seconds to hold the last frame")
    ap.add_argument("--followers", type=int, default=None, help="number of followers (world.md §17)")
    ap.add_argument("--topology", default=None, choices=("predecessor", "leader"))
    ap.add_argument("--success-mode", default=None, choices=("leader", "platoon"))
    ap.add_argument("--follower-law", default=None, choices=("pd", "pd_predict", "cacc", "dcacc"), help="world.md §17")
    ap.add_argument("--packet-loss", type=float, default=0.0, help="each link's loss rate, in [0, 1] (1: every message lost)")
    ap.add_argument("--burst-length", type=float, default=0.0,
                    help="mean length of a loss burst in messages (Gilbert–Elliott; 0: independent losses)")
    return ap


def main(argv: list[str] | None = None, prog: str = "lfjax rollout") -> int:
    """`lfjax rollout`: one episode (a policy's own env config is the base; the platoon flags change it only when
    given) → a GIF and/or an MCAP bag."""
    ap = rollout_parser(prog)
    args = ap.parse_args(argv)
    for name, ok, allowed in (("--every", args.every >= 1, "an int in [1, inf)"), ("--fps", args.fps > 0, "in (0, inf)"),
                              ("--packet-loss", 0.0 <= args.packet_loss <= 1.0, "in [0, 1]"),
                              ("--burst-length", args.burst_length >= 0.0, "in [0, inf)")):
        if not ok:
            ap.error(f"{name} must be {allowed}, got {getattr(args, name[2:].replace('-', '_'))}")
    import jax
    import numpy as np

    from lfjax import load_policy
    from lfjax.baselines.waypoint import WaypointController
    from lfjax.env.config import EnvConfig
    from lfjax.env.env import LeaderFollowerEnv
    from lfjax.evaluation.evaluator import episode_distribution
    from lfjax.viz.trajectory import make_rollout

    t0 = time.perf_counter()
    policy = WaypointController() if args.policy == "waypoint" else load_policy(args.policy)
    base = getattr(policy, "env_config", None) or EnvConfig()
    given = {"num_followers": args.followers, "follower_topology": args.topology, "success_mode": args.success_mode,
             "follower_law": args.follower_law}
    config = dataclasses.replace(base, **{k: v for k, v in given.items() if v is not None},
                                 bursts=base.bursts or args.burst_length > 0)
    params = episode_distribution(args.geometry).sample(jax.random.PRNGKey(args.seed))
    params = params.replace(packet_loss=np.float32(args.packet_loss), burst_length=np.float32(args.burst_length))
    traj = make_rollout(LeaderFollowerEnv(config), policy)(params)
    t_sim = time.perf_counter() - t0
    from lfjax.viz.animation import describe

    print("\n".join(describe(traj, params, f"{args.geometry} (seed {args.seed})")))
    if args.mcap:
        from lfjax.provenance import git_commit, host_cpu
        from lfjax.recording import write_episode

        command = " ".join(["lfjax rollout", *(argv if argv is not None else sys.argv[1:])])
        counts = write_episode(traj, params, config, args.mcap, {"command": command, "git_commit": git_commit(),
                                                                 "cpu": host_cpu(), "outcome": traj.outcome})
        print(f"wrote {args.mcap}: {sum(counts.values())} messages on {len(counts)} topics "
              f"({traj.steps + 1} steps of {traj.dt:g} s)")
    if args.out or not args.mcap:
        _rollout_gif(args, traj, params, config, t_sim)
    return 0


def _rollout_gif(args: argparse.Namespace, traj: Any, params: Any, config: Any, t_sim: float) -> None:
    import matplotlib

    matplotlib.use("Agg")  # off screen
    from lfjax.resources import repository_root
    from lfjax.viz.animation import animate

    n = traj.followers.shape[1]
    lossy = f", {args.packet_loss:.0%} loss" + (f" in bursts of {args.burst_length:g}" if args.burst_length else "")
    law = "" if config.law == "pd" else f", {config.law}"
    platoon = (f", {n} followers ({config.topology}{law}{lossy if args.packet_loss else ''})" if n > 1
               else " geometry")
    who = "Waypoint controller" if args.policy == "waypoint" else "/".join(Path(args.policy).parts[-2:])
    title = f"{who}, {args.geometry}{platoon} (seed {args.seed})"
    print(title)
    out = Path(args.out) if args.out else (repository_root() or Path.cwd()) / "docs" / "figures" / \
        f"waypoint_{args.geometry}.gif"
    frames = animate(traj, params, config, title, out, every=args.every, fps=args.fps, dpi=args.dpi, hold=args.hold)
    print(f"wrote {out}: {frames['frames']} frames ({frames['distinct']} distinct, every {args.every} steps, "
          f"{args.fps:g} fps), {out.stat().st_size / 1024:.0f} KB; rollout {t_sim:.1f} s")
