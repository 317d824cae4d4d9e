"""A recorded episode (an MCAP ROS 2 bag, `lfjax.recording.read_episode`) drawn from what the bag holds alone:
the walls and the goal from its markers, every robot's odometry path, the leader's scan at a few steps, and
its commands over time."""

from __future__ import annotations

from typing import Any

from matplotlib.collections import LineCollection

from lfjax.viz.draw import COLORS, beam_segments, setup_axes


def draw_recording(ax_world: Any, ax_cmd: Any, rec: dict[str, Any], scans_at: tuple[float, ...] = (0.25, 0.5, 0.75)) -> None:
    """World panel: walls, goal, paths, the scan at the given fractions of the episode; command panel: v and ω."""
    ax_world.add_collection(LineCollection(rec["walls"], colors=COLORS["wall"], linewidths=3.0, zorder=3))
    ax_world.plot(*rec["goal"], marker="*", ms=11, color=COLORS["goal"], mec="k", mew=0.5, ls="none", zorder=6)
    for name, poses in rec["poses"].items():
        leader = name == "leader"
        ax_world.plot(poses[:, 0], poses[:, 1], lw=1.3, ls="-" if leader else ":", zorder=4,
                      color=COLORS["leader" if leader else "follower"], label=f"/{name}/odom")
    lead, fov = rec["poses"]["leader"], float(rec["scan_angles"][-1] - rec["scan_angles"][0])  # symmetric beams
    for frac in scans_at:
        t = int(round(frac * (len(rec["ranges"]) - 1)))
        ax_world.add_collection(LineCollection(beam_segments(lead[t], rec["ranges"][t], fov), colors=COLORS["beam"],
                                               linewidths=0.6, alpha=0.7, zorder=2))
    ax_world.legend(fontsize=6.5, loc="lower right")
    setup_axes(ax_world)
    t = rec["times"][: len(rec["cmd"])]
    ax_cmd.step(t, rec["cmd"][:, 0], where="post", lw=1.0, label="linear.x (m/s)")
    ax_cmd.step(t, rec["cmd"][:, 1], where="post", lw=1.0, label="angular.z (rad/s)")
    ax_cmd.set_xlabel("time (s)", fontsize=8)
    ax_cmd.set_title("/leader/cmd_vel", fontsize=8)
    ax_cmd.legend(fontsize=6.5)
    ax_cmd.tick_params(labelsize=7)
