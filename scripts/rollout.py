#!/usr/bin/env python
"""Animate one episode of the privileged waypoint controller (or a trained leader: --policy) as a GIF.

    python scripts/rollout.py                                   # Hard geometry → docs/figures/waypoint_hard.gif
    python scripts/rollout.py --geometry generalization --seed 4 --out runs/gen.gif
    python scripts/rollout.py --followers 8 --topology leader --success-mode platoon --follower-law pd_predict \
        --packet-loss 0.3 --burst-length 5 --out docs/figures/platoon8_bursts.gif   # 8 robots, bursty loss
    python scripts/rollout.py --policy results/runs/platoon8/seed0 --followers 8 --packet-loss 0.3 \
        --burst-length 5 --out docs/figures/platoon8_trained.gif   # the trained leader, its own platoon settings

A --policy's own env config is the base: --followers, --topology, --success-mode and --follower-law change it
only when given (the waypoint controller's base is the default world).

The geometry is drawn the way the evaluator draws it (`lfjax.evaluate.episode_distribution`): a named fixed
geometry with the world.md §12 start jitter (`GeometryDistribution(eval_params(name), 0.0).sample(key)`), or for
`generalization` a full-strength randomised Hard geometry. The episode runs to success, collision or the
time limit; every `--every`-th step becomes a frame (leader, follower, virtual target, LiDAR rays, trails).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
GEOMETRIES = ("easy", "medium", "hard", "generalization")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--geometry", default="hard", choices=GEOMETRIES)
    ap.add_argument("--seed", type=int, default=0, help="PRNG seed of the geometry / start-jitter sample")
    ap.add_argument("--out", default=None, help="output GIF (default: docs/figures/waypoint_<geometry>.gif)")
    ap.add_argument("--every", type=int, default=2, help="one frame every N env steps (default 2)")
    ap.add_argument("--fps", type=float, default=10.0)
    ap.add_argument("--dpi", type=int, default=80)
    ap.add_argument("--hold", type=float, default=1.5, help="seconds to hold the last frame")
    ap.add_argument("--policy", default="waypoint", help="waypoint, or a policy.msgpack (or a folder with one)")
    ap.add_argument("--followers", type=int, default=None, help="number of followers (world.md §17)")
    ap.add_argument("--topology", default=None, choices=("predecessor", "leader"))
    ap.add_argument("--success-mode", default=None, choices=("leader", "platoon"))
    ap.add_argument("--follower-law", default=None, choices=("pd", "pd_predict", "cacc"), help="world.md §17")
    ap.add_argument("--packet-loss", type=float, default=0.0, help="each link's loss rate, in [0, 1)")
    ap.add_argument("--burst-length", type=float, default=0.0,
                    help="mean length of a loss burst in messages (Gilbert–Elliott; 0: independent losses)")
    args = ap.parse_args(argv)
    if args.every < 1:
        ap.error(f"--every must be an int in [1, inf), got {args.every}")
    if args.fps <= 0:
        ap.error(f"--fps must be in (0, inf), got {args.fps}")
    if not 0.0 <= args.packet_loss < 1.0:
        ap.error(f"--packet-loss must be in [0, 1), got {args.packet_loss}")

    import jax
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.animation import FuncAnimation, PillowWriter

    from lfjax import load_policy
    from lfjax.baselines.waypoint import WaypointController
    from lfjax.env.config import EnvConfig
    from lfjax.env.env import LeaderFollowerEnv
    from lfjax.evaluate import episode_distribution
    from lfjax.viz import COLORS, draw_scene, draw_world, make_rollout, param_floats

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
    p = param_floats(params)
    print(f"{args.geometry} (seed {args.seed}): gap {p['gap_width']:.2f} at x={p['gap_x']:.2f}, "
          f"wall y={p['wall_y']:.2f}, door {p['door_width']:.2f} at y={p['door_y']:.2f}, d_coll {p['d_coll']:.2f}, "
          f"start ({p['start_x']:.3f}, {p['start_y']:.3f}, {p['start_theta']:.3f})")
    print(f"outcome: {traj.outcome} after {traj.steps} steps ({traj.time:.1f} s simulated), "
          f"min LiDAR {traj.lidar_min[1:].min():.3f} m, min follower-wall clearance "
          f"{traj.follower_clearance.min():.3f} m, min leader-follower distance "
          f"{np.hypot(*(traj.leader[:, :2] - traj.follower[:, :2]).T).min():.3f} m (follower 1), "
          f"final goal distance {traj.final_goal_distance:.3f} m")

    fig, ax = plt.subplots(figsize=(4.6, 4.3))
    draw_world(ax, params, fontsize=6.5, ticks=False)
    (trail_l,) = ax.plot([], [], ls=(0, (4, 2)), lw=1.2, color=COLORS["leader"], zorder=4)
    n = traj.followers.shape[1]
    trails_f = [ax.plot([], [], ls=(0, (1, 1.5)), lw=1.2, color=COLORS["follower"], zorder=4)[0] for _ in range(n)]
    art = draw_scene(ax, traj, 0, params, config, d_coll=False, fontsize=6.5)
    clock = ax.text(0.25, 7.75, "", fontsize=7, va="top", ha="left", family="monospace", zorder=12,
                    bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.8", "alpha": 0.9})
    lossy = f", {args.packet_loss:.0%} loss" + (f" in bursts of {args.burst_length:g}" if args.burst_length else "")
    law = "" if config.follower_law == "pd" else f", {config.follower_law}"
    platoon = (f", {n} followers ({config.follower_topology}{law}{lossy if args.packet_loss else ''})" if n > 1
               else " geometry")
    who = "Waypoint controller" if args.policy == "waypoint" else "/".join(Path(args.policy).parts[-2:])
    title = f"{who}, {args.geometry}{platoon} (seed {args.seed})"
    print(title)
    long = len(title) > 64  # the platoon's channel in the title: a smaller font fits it
    ax.set_title(title.replace("Waypoint controller", "Waypoint") if long else title, fontsize=7 if long else 8)
    fig.tight_layout(pad=0.3)

    frames = list(range(0, traj.steps + 1, args.every))
    if frames[-1] != traj.steps:
        frames.append(traj.steps)
    frames += [traj.steps] * int(round(args.hold * args.fps))

    def draw(t: int) -> list:
        trail_l.set_data(traj.leader[: t + 1, 0], traj.leader[: t + 1, 1])
        for k, trail in enumerate(trails_f):
            trail.set_data(traj.followers[: t + 1, k, 0], traj.followers[: t + 1, k, 1])
        artists = art["leader"].update(traj.leader[t]) + art["follower"].update(traj.follower[t])
        for k in range(1, n):
            artists += art[f"follower{k + 1}"].update(traj.followers[t, k])
            art[f"target{k + 1}"].set_data([traj.targets[t, k, 0]], [traj.targets[t, k, 1]])
            artists.append(art[f"target{k + 1}"])
        artists += art["lidar"].update(traj.leader[t], traj.ranges[t])
        art["target"].set_data([traj.target[t, 0]], [traj.target[t, 1]])
        status = traj.outcome.replace("_", " ") if t == traj.steps else "running"
        clock.set_text(f"t = {t * traj.dt:4.1f} s  step {t:3d}\nmin LiDAR {traj.lidar_min[t]:.2f} m\n{status}")
        return [*artists, trail_l, *trails_f, art["target"], clock]

    out = Path(args.out) if args.out else ROOT / "docs" / "figures" / f"waypoint_{args.geometry}.gif"
    out.parent.mkdir(parents=True, exist_ok=True)
    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    anim.save(out, writer=PillowWriter(fps=args.fps), dpi=args.dpi)
    plt.close(fig)
    size_kb = out.stat().st_size / 1024
    n_unique = len(np.unique(frames))
    print(f"wrote {out}: {len(frames)} frames ({n_unique} distinct, every {args.every} steps, {args.fps:g} fps), "
          f"{size_kb:.0f} KB; rollout {t_sim:.1f} s, total {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
