"""Top-down drawing of the world, the robots, the LiDAR and the paths on a matplotlib `Axes` (concrete
arrays in, artists out; nothing here is traced)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.patches import Arc, Circle, Polygon

from lfjax.env import geometry as geo
from lfjax.env.config import EnvConfig
from lfjax.env.lidar import beam_offsets
from lfjax.env.params import EnvParams
from lfjax.viz.trajectory import Trajectory

COLORS = {
    "wall": "#222222",
    "leader": "#1f77b4",
    "follower": "#ff7f0e",
    "goal": "#2ca02c",
    "beam": "#d62728",
    "d_coll": "#8b0000",
    "target": "#9467bd",
    "dim": "#555555",
}


# --------------------------------------------------------------------------------------------------------
# Geometry


def param_floats(params: EnvParams) -> dict[str, float]:
    """An unbatched `EnvParams`'s scalar fields as plain floats (the nested fault levels left out)."""
    return {k: float(np.asarray(v)) for k, v in params.__dict__.items() if k != "faults"}


def world_segments(params: EnvParams) -> np.ndarray:
    """The wall segments as a numpy array [7, 2, 2] of ((x0, y0), (x1, y1))."""
    return np.asarray(geo.wall_segments(params)).reshape(-1, 2, 2)


def save_figure(fig, path: Path, axes: Iterable[Axes] = (), dpi: int = 120) -> None:
    """Light grids on `axes`, a tight layout, then `fig` written to `path` (its folder made if missing): how the
    results scripts finish every chart."""
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)


def setup_axes(ax: Axes, *, margin: float = 0.3, ticks: bool = True) -> None:
    """Equal aspect, the world plus the goal outside the door in view."""
    ax.set_xlim(-margin, geo.WORLD_SIZE + geo.GOAL_OFFSET + 0.45)
    ax.set_ylim(-margin, geo.WORLD_SIZE + margin)
    ax.set_aspect("equal")
    if ticks:
        ax.set_xticks(range(0, 9, 2))
        ax.set_yticks(range(0, 9, 2))
        ax.tick_params(labelsize=7, length=2)
    else:
        ax.set_xticks([])
        ax.set_yticks([])


def _dimension(ax: Axes, p0: tuple[float, float], p1: tuple[float, float], color: str, lw: float = 1.0) -> None:
    ax.annotate("", xy=p1, xytext=p0, zorder=4, annotation_clip=True,
                arrowprops={"arrowstyle": "<|-|>", "color": color, "lw": lw, "shrinkA": 0, "shrinkB": 0,
                            "mutation_scale": 7})


def draw_world(ax: Axes, params: EnvParams, *, annotate: bool = True, wall_lw: float = 4.0,
               goal_radius: float = 0.30, fontsize: float = 7.5, ticks: bool = True) -> None:
    """Walls as thick lines, the gap and door widths (dimension arrows + labels), the goal and its radius."""
    p = param_floats(params)
    ax.add_collection(LineCollection(world_segments(params), colors=COLORS["wall"], linewidths=wall_lw,
                                     capstyle="projecting", zorder=3))
    goal = (geo.WORLD_SIZE + geo.GOAL_OFFSET, p["door_y"])
    ax.add_patch(Circle(goal, goal_radius, fc=COLORS["goal"], ec="none", alpha=0.2, zorder=2))
    ax.plot(*goal, marker="*", ms=11, color=COLORS["goal"], mec="k", mew=0.5, zorder=6, ls="none")
    if annotate:
        box = {"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85}
        lo, hi = p["gap_x"] - p["gap_width"] / 2, p["gap_x"] + p["gap_width"] / 2
        y = p["wall_y"]
        _dimension(ax, (lo, y), (hi, y), COLORS["dim"])
        # Right of the gap, just above the wall: clear of the path that climbs through the gap centre.
        gx, ha = (hi + 0.12, "left") if hi < geo.WORLD_SIZE - 2.0 else (lo - 0.12, "right")
        ax.text(gx, y + 0.12, f"gap {p['gap_width']:.2f} m", fontsize=fontsize, ha=ha, va="bottom",
                color=COLORS["dim"], bbox=box, zorder=7, clip_on=True)
        dlo, dhi = p["door_y"] - p["door_width"] / 2, p["door_y"] + p["door_width"] / 2
        _dimension(ax, (geo.WORLD_SIZE, dlo), (geo.WORLD_SIZE, dhi), COLORS["dim"])
        ax.text(geo.WORLD_SIZE - 0.12, dlo - 0.1, f"door {p['door_width']:.2f} m", fontsize=fontsize,
                ha="right", va="top", color=COLORS["dim"], bbox=box, zorder=7, clip_on=True)
        ax.text(goal[0], goal[1] + 0.32, "goal", fontsize=fontsize, ha="center", va="bottom",
                color=COLORS["goal"], zorder=7, clip_on=True)
    setup_axes(ax, ticks=ticks)

# --------------------------------------------------------------------------------------------------------
# Robots, LiDAR, trajectories


def arrow_polygon(pose: np.ndarray, length: float, width: float) -> np.ndarray:
    """A heading arrow from the pose's centre: shaft + head as a closed polygon [7, 2]."""
    x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
    head_l, head_w, shaft_w = 0.4 * length, width, 0.35 * width
    pts = np.array([
        [0.0, shaft_w / 2], [length - head_l, shaft_w / 2], [length - head_l, head_w / 2], [length, 0.0],
        [length - head_l, -head_w / 2], [length - head_l, -shaft_w / 2], [0.0, -shaft_w / 2],
    ])
    c, s = math.cos(th), math.sin(th)
    return pts @ np.array([[c, s], [-s, c]]) + np.array([x, y])


class RobotArtist:
    """A disc of `radius`, a heading arrow and a label; `update(pose)` moves it (for animations).

    The label sits outside the disc, back-left of the heading (`label_inside=True`: in the disc's rear half),
    clear of the forward LiDAR fan and of a marker drawn at the disc's centre."""

    def __init__(self, ax: Axes, pose: np.ndarray, radius: float, color: str, label: str, *,
                 fontsize: float = 9.0, zorder: int = 8, label_inside: bool = False):
        self.radius = radius
        self.label_inside = label_inside
        self.disc = Circle(tuple(pose[:2]), radius, fc=color, ec="k", lw=0.8, alpha=0.9, zorder=zorder)
        ax.add_patch(self.disc)
        self.arrow = Polygon(arrow_polygon(pose, 1.9 * radius, 0.55 * radius), closed=True, fc="k", ec="none",
                             zorder=zorder + 1)
        ax.add_patch(self.arrow)
        self.text = ax.text(0, 0, label, fontsize=fontsize, fontweight="bold", ha="center", va="center",
                            color="white" if label_inside else color, zorder=zorder + 2, clip_on=True,
                            bbox=None if label_inside else {"boxstyle": "square,pad=0.05", "fc": "white",
                                                            "ec": "none", "alpha": 0.75})
        self.update(pose)

    def update(self, pose: np.ndarray) -> list[Any]:
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        self.disc.set_center((x, y))
        self.arrow.set_xy(arrow_polygon(pose, 1.9 * self.radius, 0.55 * self.radius))
        if self.label_inside:
            dist, ang = 0.45 * self.radius, th + math.pi
        else:
            dist, ang = 1.75 * self.radius, th + 0.75 * math.pi
        self.text.set_position((x + dist * math.cos(ang), y + dist * math.sin(ang)))
        return [self.disc, self.arrow, self.text]


def beam_segments(pose: np.ndarray, ranges: np.ndarray, fov: float) -> np.ndarray:
    """LiDAR rays from the pose to their hit (or max-range) points → [N, 2, 2]."""
    offsets = np.asarray(beam_offsets(len(ranges), fov), np.float64)
    ang = float(pose[2]) + offsets
    start = np.broadcast_to(np.asarray(pose[:2], np.float64), (len(ranges), 2))
    end = start + np.asarray(ranges, np.float64)[:, None] * np.stack([np.cos(ang), np.sin(ang)], -1)
    return np.stack([start, end], 1)


class LidarArtist:
    """The beams as rays, hits (range < max_range) as dots; `update(pose, ranges)` for animations."""

    def __init__(self, ax: Axes, pose: np.ndarray, ranges: np.ndarray, fov: float, max_range: float, *,
                 color: str = COLORS["beam"], lw: float = 0.7, alpha: float = 0.6, zorder: int = 5):
        self.fov, self.max_range = fov, max_range
        self.rays = LineCollection(np.zeros((len(ranges), 2, 2)), colors=color, linewidths=lw, alpha=alpha,
                                   zorder=zorder)
        ax.add_collection(self.rays)
        (self.hits,) = ax.plot([], [], ls="none", marker="o", ms=2.0, color=color, zorder=zorder)
        self.update(pose, ranges)

    def update(self, pose: np.ndarray, ranges: np.ndarray) -> list[Any]:
        segs = beam_segments(pose, ranges, self.fov)
        self.rays.set_segments(segs)
        hit = np.asarray(ranges) < self.max_range - 1e-4
        self.hits.set_data(segs[hit, 1, 0], segs[hit, 1, 1])
        return [self.rays, self.hits]


def draw_d_coll(ax: Axes, pose: np.ndarray, d_coll: float, fov: float, *, color: str = COLORS["d_coll"],
                label: bool = True, fontsize: float = 7.0) -> Arc:
    """The collision margin: a dashed arc of radius d_coll over the LiDAR field of view."""
    th = math.degrees(float(pose[2]))
    half = math.degrees(fov / 2)
    arc = Arc(tuple(pose[:2]), 2 * d_coll, 2 * d_coll, theta1=th - half, theta2=th + half, color=color, lw=1.6,
              ls=(0, (2, 1.2)), zorder=9)
    ax.add_patch(arc)
    if label:
        # Beside the arc's right end (the −60° beam), pointing at it.
        ang = float(pose[2]) - fov / 2
        tip = (pose[0] + d_coll * math.cos(ang), pose[1] + d_coll * math.sin(ang))
        ax.annotate(f"$d_{{coll}}$ = {d_coll:.2f} m", xy=tip, xytext=(tip[0] + 0.55, tip[1] - 0.05),
                    fontsize=fontsize, color=color, va="center", ha="left", zorder=10,
                    arrowprops={"arrowstyle": "-", "color": color, "lw": 0.6, "shrinkA": 1, "shrinkB": 1})
    return arc


def draw_trajectory(ax: Axes, traj: Trajectory, *, follower: bool = True, lw: float = 1.4,
                    leader_label: str | None = "leader path (waypoint)",
                    follower_label: str | None = "follower path") -> None:
    """The leader's path dashed, every follower's dotted (one legend entry for all)."""
    ax.plot(traj.leader[:, 0], traj.leader[:, 1], ls=(0, (4, 2)), lw=lw, color=COLORS["leader"], zorder=4,
            label=leader_label)
    if follower:
        for k in range(traj.followers.shape[1]):
            ax.plot(traj.followers[:, k, 0], traj.followers[:, k, 1], ls=(0, (1, 1.5)), lw=lw,
                    color=COLORS["follower"], zorder=4, label=follower_label if k == 0 else None)


def draw_scene(ax: Axes, traj: Trajectory, t: int, params: EnvParams, config: EnvConfig, *,
               lidar: bool = True, d_coll: bool = True, target: bool = True, d_des: bool = False,
               fontsize: float = 7.0) -> dict[str, Any]:
    """Leader (L) and followers (F, or F1 … FN) at step `t` of `traj`, the LiDAR rays, the d_coll arc and
    the virtual targets; `d_des` adds a dimension line between the leader and follower 1. Returns the artists
    (for animations; "follower" is follower 1, "follower2" … the others, "target" follower 1's target,
    "target2" … the others')."""
    out: dict[str, Any] = {}
    lp, fp = traj.leader[t], traj.follower[t]
    if lidar:
        out["lidar"] = LidarArtist(ax, lp, traj.ranges[t], config.fov, config.max_range)
    if d_coll:
        out["d_coll"] = draw_d_coll(ax, lp, param_floats(params)["d_coll"], config.fov, fontsize=fontsize)
    out["leader"] = RobotArtist(ax, lp, config.body_radius, COLORS["leader"], "L")
    n = traj.followers.shape[1]
    out["follower"] = RobotArtist(ax, fp, config.body_radius, COLORS["follower"], "F" if n == 1 else "F1")
    for k in range(1, n):
        out[f"follower{k + 1}"] = RobotArtist(ax, traj.followers[t, k], config.body_radius, COLORS["follower"],
                                              f"F{k + 1}")
    if target:
        (out["target"],) = ax.plot(*traj.target[t], marker="x", ms=6, mew=1.6, color=COLORS["target"], zorder=12,
                                   ls="none", label="follower's virtual target")
        for k in range(1, n):
            (out[f"target{k + 1}"],) = ax.plot(*traj.targets[t, k], marker="x", ms=6, mew=1.6, color=COLORS["target"],
                                               zorder=12, ls="none")
    if d_des:
        # Right of the robots (the labels are on their left), a dimension line L ↔ F.
        nx, ny = math.sin(lp[2]), -math.cos(lp[2])
        off = 1.7 * config.body_radius
        a = (lp[0] + off * nx, lp[1] + off * ny)
        b = (fp[0] + off * nx, fp[1] + off * ny)
        _dimension(ax, b, a, COLORS["dim"], lw=0.8)
        mid = ((a[0] + b[0]) / 2 + 0.12 * nx, (a[1] + b[1]) / 2 + 0.12 * ny)
        dist = float(np.hypot(*(lp[:2] - fp[:2])))
        ax.text(*mid, f"$d_{{des}}$ = {config.d_des:.2f} m" if abs(dist - config.d_des) < 1e-3 else f"{dist:.2f} m",
                fontsize=fontsize, color=COLORS["dim"], ha="right" if nx < 0 else "left", va="center",
                rotation=0, zorder=10)
    return out
