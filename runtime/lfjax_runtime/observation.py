"""Rebuild lfjax's observation (docs/world.md §7) from what a robot has: a laser scan, odometry, the follower's
relative pose and the mission geometry. Pure functions of numpy arrays; `LeaderPolicy.act` chains them.

One frame, 36 entries (with 21 beams), in the leader frame (x ahead, y to the left):

    0 e_x / 8   1 e_y / 8   2 d_target / 8        target offset and distance (target = current milestone)
    3 d_LF / 2                                     leader–follower distance
    4 sin θ_L   5 cos θ_L                          leader heading in the mission (world) frame
    6 sin ψ     7 cos ψ                            bearing of the target, (0, 1) at zero distance
    8 gap_passed   9 door_passed                   the milestone latches
    10 v_prev / 0.5   11 ω_prev / 1.0              the previous command
    12 sin β    13 cos β                           bearing of the follower, (0, 1) at zero distance
    14 min(d_F / 3, 1)                             follower clearance to the nearest wall
    15..35 ranges / 3                              the 21 beams, −60° first, in [0, 1]

Scales and beam layout come from the exported `policy.json` (`ObservationConfig`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

HEAD_DIM = 15  # entries before the LiDAR readings
FRAME_LAYOUT = ("e_x", "e_y", "d_target", "d_lf", "sin_theta", "cos_theta", "sin_psi", "cos_psi", "gap_passed",
                "door_passed", "v_prev", "omega_prev", "sin_beta", "cos_beta", "follower_clearance")
VELOCITY_LAYOUT = ("v_meas", "omega_meas")  # after the head when `velocity`: odometry's (v, ω) / the prev scales


@dataclasses.dataclass(frozen=True)
class ObservationConfig:
    """What fixes one frame: beam layout, range and scales (the `observation` block of `policy.json`)."""

    num_beams: int = 21
    fov: float = 2 * math.pi / 3
    max_range: float = 3.0
    obs_pos_scale: float = 8.0
    obs_dlf_scale: float = 2.0
    v_prev_scale: float = 0.5
    omega_prev_scale: float = 1.0
    target_mode: str = "milestones"
    velocity: bool = False  # the frame carries the leader's measured (v, ω) (lfjax's EnvConfig.velocity_obs)

    @property
    def frame_dim(self) -> int:
        return HEAD_DIM + len(VELOCITY_LAYOUT) * self.velocity + self.num_beams

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> ObservationConfig:
        fields = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in fields})


def beam_angles(num_beams: int, fov: float) -> np.ndarray:
    """The trained beam angles relative to the heading, evenly over [−fov/2, +fov/2] inclusive → [num_beams]."""
    if num_beams == 1:
        return np.zeros(1)
    return np.linspace(-fov / 2, fov / 2, num_beams)


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Angle wrapped to [−π, π)."""
    return (np.asarray(a, np.float64) + np.pi) % (2 * np.pi) - np.pi


def clean_ranges(ranges: Sequence[float] | np.ndarray, range_max: float, max_range: float) -> np.ndarray:
    """A LaserScan's ranges [N] as the policy reads them → [N] in [0, max_range].

    No return (nan, +inf, or a reading beyond the sensor's `range_max`) becomes `max_range` (the policy's
    "nothing within range"); −inf (REP 117: too close to measure) becomes 0; the rest are clipped to
    [0, max_range]."""
    r = np.asarray(ranges, np.float64)
    no_return = np.isnan(r) | (r == np.inf) | (r > range_max)
    r = np.where(r == -np.inf, 0.0, r)
    return np.where(no_return, max_range, np.clip(r, 0.0, max_range))


def resample_scan(
    ranges: Sequence[float] | np.ndarray,
    angle_min: float,
    angle_increment: float,
    range_max: float,
    num_beams: int = 21,
    fov: float = 2 * math.pi / 3,
    max_range: float = 3.0,
    mode: str = "nearest",
) -> np.ndarray:
    """Resample a ROS LaserScan (any beam count, field of view or direction) to the trained beams → [num_beams].

    Ray i of the scan points at angle_min + i·angle_increment (radians, counter-clockwise = to the left, the
    REP 103 convention lfjax shares; a negative increment and scans that wrap past ±π are handled).
    `mode="nearest"` (default) takes, for each trained beam, the ray nearest to it in angle: lfjax casts one
    exact ray per beam, and the nearest ray is that ray to within half an increment (a wall edge stays an edge;
    interpolating between rays would blur it). `mode="min"` takes the minimum over the rays within each trained
    beam's angular cell (± half the beam spacing), which sees thin obstacles between beams but reads oblique
    walls short. Raises `ValueError` if some trained beam has no scan ray within half an increment (the scan
    does not cover ±fov/2) or angle_min is not finite."""
    r = np.asarray(ranges, np.float64)
    if r.ndim != 1 or r.size == 0:
        raise ValueError(f"scan ranges must be a non-empty 1-D sequence, got shape {r.shape}")
    if not math.isfinite(angle_min):  # NaN ray angles would pass the coverage check below
        raise ValueError(f"scan angle_min must be finite, got {angle_min!r}")
    if not (math.isfinite(angle_increment) and angle_increment != 0) and r.size > 1:
        raise ValueError(f"scan angle_increment must be finite and non-zero, got {angle_increment!r}")
    if mode not in ("nearest", "min"):
        raise ValueError(f"mode must be 'nearest' or 'min', got {mode!r}")
    r = clean_ranges(r, range_max, max_range)  # [N]
    rays = angle_min + angle_increment * np.arange(r.size)  # [N]
    beams = beam_angles(num_beams, fov)  # [K]
    gap = np.abs(wrap_angle(rays[None, :] - beams[:, None]))  # [K, N] angular distance
    tol = abs(angle_increment) / 2 + 1e-6
    uncovered = gap.min(1) > tol
    if np.any(uncovered):
        deg = np.degrees(beams[uncovered])
        lo, hi = math.degrees(angle_min), math.degrees(angle_min + angle_increment * (r.size - 1))
        raise ValueError(f"the scan ({r.size} rays from {lo:.2f}° to {hi:.2f}°, increment "
                         f"{math.degrees(angle_increment):.3f}°) does not cover the trained beams at "
                         f"{np.round(deg, 2).tolist()}°: the policy needs ±{math.degrees(fov / 2):.1f}°")
    if mode == "nearest":
        return r[np.argmin(gap, 1)]
    half_cell = (fov / (num_beams - 1) / 2 if num_beams > 1 else 0.0) + 1e-9
    in_cell = (gap <= half_cell) | (gap == gap.min(1, keepdims=True))  # at least the nearest ray
    return np.where(in_cell, r[None, :], np.inf).min(1)


@dataclasses.dataclass(frozen=True)
class Mission:
    """The mission geometry in the world frame the leader's odometry is expressed in.

    `waypoints` [K, 2]: the milestones in order, the goal last (lfjax: gap centre, door centre, goal).
    `normals` [K − 1, 2]: waypoint k counts as passed (latched) once (p − w_k) · n_k > 0 (lfjax: the gap once
    y > wall_y, n = (0, 1); the door once x > 8, n = (1, 0)); each latch is independent, as in lfjax.
    `walls` [S, 4] of (x0, y0, x1, y1) or None: the segments the follower clearance is measured to (without
    them `LeaderPolicy.act` needs the clearance given).
    `goal_radius`: the leader counts as arrived within this distance of the goal."""

    waypoints: np.ndarray
    normals: np.ndarray
    walls: np.ndarray | None = None
    goal_radius: float = 0.30

    def __post_init__(self) -> None:
        w = np.asarray(self.waypoints, np.float64).reshape(-1, 2)
        n = np.asarray(self.normals, np.float64).reshape(-1, 2)
        if w.shape[0] < 1:
            raise ValueError("a mission needs at least one waypoint (the goal)")
        if n.shape[0] != w.shape[0] - 1:
            raise ValueError(f"a mission of {w.shape[0]} waypoints needs {w.shape[0] - 1} normals, got {n.shape[0]}")
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(n))):
            raise ValueError("mission waypoints and normals must be finite")
        object.__setattr__(self, "waypoints", w)
        object.__setattr__(self, "normals", n)
        if self.walls is not None:
            object.__setattr__(self, "walls", np.asarray(self.walls, np.float64).reshape(-1, 4))

    @classmethod
    def from_waypoints(cls, waypoints: Sequence[Sequence[float]], normals: Sequence[Sequence[float]] | None = None,
                       walls: Sequence[Sequence[float]] | None = None, goal_radius: float = 0.30) -> Mission:
        """A mission through `waypoints`; without `normals`, waypoint k is passed once the leader is beyond the
        line through it perpendicular to the direction towards waypoint k + 1."""
        w = np.asarray(waypoints, np.float64).reshape(-1, 2)
        if normals is None:
            d = w[1:] - w[:-1]  # [K-1, 2]
            length = np.linalg.norm(d, axis=1, keepdims=True)
            if np.any(length == 0):
                raise ValueError("consecutive waypoints must differ (or give the normals)")
            normals = d / length
        return cls(w, np.asarray(normals, np.float64), walls, goal_radius)

    @classmethod
    def from_centres(cls, gap_centre: Sequence[float], door_centre: Sequence[float], goal: Sequence[float] | None = None,
                     gap_width: float = 2.0, door_width: float = 1.0, world_size: float | None = None,
                     goal_offset: float = 0.6, goal_radius: float = 0.30) -> Mission:
        """lfjax's world (docs/world.md §2): a square box [0, world_size]² with a horizontal inner wall through
        the gap centre and the exit door in the right wall (x = door_centre.x = world_size). The goal defaults
        to `goal_offset` beyond the door, the walls are the 7 segments lfjax simulates."""
        gx, gy = (float(v) for v in gap_centre)
        dx, dy = (float(v) for v in door_centre)
        size = dx if world_size is None else float(world_size)
        goal_xy = (dx + goal_offset, dy) if goal is None else tuple(float(v) for v in goal)
        walls = [
            (0.0, 0.0, size, 0.0),  # bottom
            (0.0, 0.0, 0.0, size),  # left
            (0.0, size, size, size),  # top
            (size, 0.0, size, dy - door_width / 2),  # right wall below the door
            (size, dy + door_width / 2, size, size),  # right wall above the door
            (0.0, gy, gx - gap_width / 2, gy),  # inner wall left of the gap
            (gx + gap_width / 2, gy, size, gy),  # inner wall right of the gap
        ]
        return cls(np.array([(gx, gy), (dx, dy), goal_xy]), np.array([(0.0, 1.0), (1.0, 0.0)]), np.array(walls),
                   goal_radius)

    @property
    def goal(self) -> np.ndarray:
        return self.waypoints[-1]


def update_passed(passed: np.ndarray, position: np.ndarray, mission: Mission) -> np.ndarray:
    """Latch each non-final waypoint once the leader position [2] is beyond it → [K − 1] bool."""
    beyond = np.einsum("kd,kd->k", position[None, :] - mission.waypoints[:-1], mission.normals) > 0  # [K-1]
    return np.asarray(passed, bool) | beyond


def current_target(passed: np.ndarray, mission: Mission, target_mode: str = "milestones") -> tuple[np.ndarray, np.ndarray]:
    """(target point [2], the (gap_passed, door_passed) flags [2] float) from the latches [K − 1].

    The target is the waypoint after the last one passed (lfjax: the door once the gap is passed, the goal
    once the door is, whatever the order), or the goal with `target_mode="goal"`. The two flags the network
    reads are the latches of the last two waypoints before the goal (the gap and door of lfjax's mission);
    a mission with fewer waypoints reads 1 for the missing ones ("nothing left to pass"), one with more
    reads 0 until its second-to-last-but-one waypoint is passed."""
    passed = np.asarray(passed, bool)
    k = len(passed)
    last = int(np.flatnonzero(passed).max()) + 1 if passed.any() else 0
    target = mission.goal if target_mode == "goal" else mission.waypoints[last]
    flag = lambda i: 1.0 if i < 0 else float(passed[i])  # noqa: E731
    return target, np.array([flag(k - 2), flag(k - 1)])


def follower_world_position(leader_pose: np.ndarray, follower_rel: np.ndarray) -> np.ndarray:
    """The follower's world position [2] from the leader pose (x, y, θ) and its position in the leader frame."""
    c, s = math.cos(leader_pose[2]), math.sin(leader_pose[2])
    return leader_pose[:2] + np.array([c * follower_rel[0] - s * follower_rel[1], s * follower_rel[0] + c * follower_rel[1]])


def relative_pose(leader_pose: Sequence[float], other_pose: Sequence[float]) -> np.ndarray:
    """A world pose (x, y, θ) in the leader's frame → (x ahead, y left, θ − θ_L wrapped) [3]."""
    lx, ly, lt = (float(v) for v in leader_pose)
    c, s = math.cos(lt), math.sin(lt)
    rx, ry = float(other_pose[0]) - lx, float(other_pose[1]) - ly
    return np.array([c * rx + s * ry, -s * rx + c * ry, float(wrap_angle(float(other_pose[2]) - lt))])


def clearance(point: np.ndarray, walls: np.ndarray) -> float:
    """Distance from point [2] to the nearest segment of walls [S, 4] (projection clamped to the segment)."""
    a, b = walls[:, :2], walls[:, 2:]  # [S, 2]
    e, w = b - a, point[None, :] - a
    u = np.clip(np.einsum("sd,sd->s", w, e) / np.maximum(np.einsum("sd,sd->s", e, e), 1e-12), 0.0, 1.0)  # [S]
    return float(np.sqrt(np.min(np.sum((w - u[:, None] * e) ** 2, 1))))


def _ratio(a: float, d: float, at_zero: float) -> float:
    """a / d clipped to [−1, 1] for a component a of a vector of length d; `at_zero` where d = 0."""
    return min(max(a / d, -1.0), 1.0) if d > 0 else at_zero


def observe_frame(
    cfg: ObservationConfig,
    leader_pose: np.ndarray,
    follower_rel: np.ndarray,
    target: np.ndarray,
    flags: np.ndarray,
    beams: np.ndarray,
    prev_command: tuple[float, float],
    follower_clearance: float,
    velocity: Sequence[float] | None = None,
) -> np.ndarray:
    """One observation frame → [frame_dim] float32, as lfjax's `env._observe` builds it.

    leader_pose (x, y, θ) world; follower_rel (x ahead, y left) in the leader frame; target [2] world;
    flags (gap_passed, door_passed); beams [num_beams] resampled ranges in metres; prev_command (v, ω) of the
    last command sent (0, 0 at the start); follower_clearance in metres; velocity the leader's measured (v, ω)
    (m/s, rad/s), read when `cfg.velocity`."""
    c, s = math.cos(leader_pose[2]), math.sin(leader_pose[2])
    rx, ry = float(target[0]) - leader_pose[0], float(target[1]) - leader_pose[1]
    e_x, e_y = c * rx + s * ry, -s * rx + c * ry
    dist = math.sqrt(e_x * e_x + e_y * e_y)
    f_x, f_y = float(follower_rel[0]), float(follower_rel[1])
    dist_f = math.sqrt(f_x * f_x + f_y * f_y)
    head = [
        e_x / cfg.obs_pos_scale, e_y / cfg.obs_pos_scale, dist / cfg.obs_pos_scale,
        dist_f / cfg.obs_dlf_scale,
        s, c,
        _ratio(e_y, dist, 0.0), _ratio(e_x, dist, 1.0),
        float(flags[0]), float(flags[1]),
        prev_command[0] / cfg.v_prev_scale, prev_command[1] / cfg.omega_prev_scale,
        _ratio(f_y, dist_f, 0.0), _ratio(f_x, dist_f, 1.0),
        min(follower_clearance / cfg.max_range, 1.0),
    ]
    if cfg.velocity:
        if velocity is None:
            raise ValueError("this policy observes the leader's velocity: pass velocity=(v, ω) from odometry")
        head += [float(velocity[0]) / cfg.v_prev_scale, float(velocity[1]) / cfg.omega_prev_scale]
    return np.concatenate([np.array(head), np.asarray(beams, np.float64) / cfg.max_range]).astype(np.float32)


def push_frame(frames: np.ndarray | None, frame: np.ndarray, frame_stack: int) -> np.ndarray:
    """The frame stack after `frame` arrives → [frame_stack, frame_dim], newest first; `frames=None` (after a
    reset) fills every slot with `frame`, as lfjax's FrameStack does at reset."""
    if frames is None:
        return np.tile(frame[None], (frame_stack, 1))
    return np.concatenate([frame[None], frames[:-1]], 0)
