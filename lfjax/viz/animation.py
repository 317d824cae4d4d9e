"""One recorded episode (`Trajectory`) as a GIF: the world, the robots with their trails and virtual targets,
the leader's LiDAR, a clock; and the lines `lfjax rollout` prints about it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from lfjax.env.config import EnvConfig
from lfjax.env.params import EnvParams
from lfjax.viz.draw import COLORS, draw_scene, draw_world, param_floats
from lfjax.viz.trajectory import Trajectory


def describe(traj: Trajectory, params: EnvParams, label: str) -> list[str]:
    """The geometry and the outcome of an episode, as two lines."""
    p = param_floats(params)
    gap = np.hypot(*(traj.leader[:, :2] - traj.follower[:, :2]).T).min()
    return [f"{label}: gap {p['gap_width']:.2f} at x={p['gap_x']:.2f}, wall y={p['wall_y']:.2f}, door "
            f"{p['door_width']:.2f} at y={p['door_y']:.2f}, d_coll {p['d_coll']:.2f}, start ({p['start_x']:.3f}, "
            f"{p['start_y']:.3f}, {p['start_theta']:.3f})",
            f"outcome: {traj.outcome} after {traj.steps} steps ({traj.time:.1f} s simulated), min LiDAR "
            f"{traj.lidar_min[1:].min():.3f} m, min follower-wall clearance {traj.follower_clearance.min():.3f} m, "
            f"min leader-follower distance {gap:.3f} m (follower 1), final goal distance "
            f"{traj.final_goal_distance:.3f} m"]


def animate(traj: Trajectory, params: EnvParams, config: EnvConfig, title: str, out: Path, *, every: int = 2,
            fps: float = 10.0, dpi: int = 80, hold: float = 1.5) -> dict[str, Any]:
    """Write the episode as a GIF, one frame every `every` steps, the last held `hold` s → frame counts (the
    caller picks the matplotlib backend: `Agg` off screen)."""
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    fig, ax = plt.subplots(figsize=(4.6, 4.3))
    draw_world(ax, params, fontsize=6.5, ticks=False)
    (trail_l,) = ax.plot([], [], ls=(0, (4, 2)), lw=1.2, color=COLORS["leader"], zorder=4)
    n = traj.followers.shape[1]
    trails_f = [ax.plot([], [], ls=(0, (1, 1.5)), lw=1.2, color=COLORS["follower"], zorder=4)[0] for _ in range(n)]
    art = draw_scene(ax, traj, 0, params, config, d_coll=False, fontsize=6.5)
    clock = ax.text(0.25, 7.75, "", fontsize=7, va="top", ha="left", family="monospace", zorder=12,
                    bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.8", "alpha": 0.9})
    long = len(title) > 64  # the platoon's channel in the title: a smaller font fits it
    ax.set_title(title.replace("Waypoint controller", "Waypoint") if long else title, fontsize=7 if long else 8)
    fig.tight_layout(pad=0.3)

    frames = list(range(0, traj.steps + 1, every))
    if frames[-1] != traj.steps:
        frames.append(traj.steps)
    frames += [traj.steps] * int(round(hold * fps))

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

    out.parent.mkdir(parents=True, exist_ok=True)
    FuncAnimation(fig, draw, frames=frames, blit=False).save(out, writer=PillowWriter(fps=fps), dpi=dpi)
    plt.close(fig)
    return {"frames": len(frames), "distinct": len(np.unique(frames))}
