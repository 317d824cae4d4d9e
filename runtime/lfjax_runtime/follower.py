"""The follower's PD law (paper eq. 4, docs/world.md §6) in plain Python: chase a virtual target `d_des`
behind the leader pose it receives.

    T   = (x_L − d_des·cos θ_L,  y_L − d_des·sin θ_L)
    e_x =  cos θ_F·(T_x − x_F) + sin θ_F·(T_y − y_F),   e_y = −sin θ_F·(T_x − x_F) + cos θ_F·(T_y − y_F)
    e_θ = atan2(e_y, e_x), and 0 within 1e-4 m of the target (the dead-band)
    v   = clip(k_vp·e_x + k_vd·(e_x − e_x,prev)/dt, 0, v_max)
    ω   = clip(k_wp·e_θ + k_wd·wrap(e_θ − e_θ,prev)/dt, −ω_max, ω_max)

with (k_vp, k_vd, k_wp, k_wd) = (0.8, 0.1, 1.4, 0.1), d_des = 0.9 m, v_max = 0.45 m/s, ω_max = 1 rad/s,
dt = 0.1 s. The same arithmetic as lfjax's `follower.point_errors` / `pd_command` (tests/test_ros2.py compares).

One difference on a robot: lfjax starts the previous errors at 0 because its follower starts on its target;
here the first step after `reset()` takes the previous errors equal to the current ones (no derivative kick
from a follower that starts, or resumes after a pause, away from its target). For a follower that starts on
its target, as lfjax's does, the two are the same.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

HEADING_DEADBAND = 1e-4  # m, as lfjax.env.follower.HEADING_DEADBAND


def wrap(a: float) -> float:
    """Angle wrapped to [−π, π) (lfjax's `wrap_angle`)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def virtual_target(leader_pose: Sequence[float], d_des: float) -> tuple[float, float]:
    """The point `d_des` behind a pose (x, y, θ) along its heading."""
    x, y, t = (float(v) for v in leader_pose[:3])
    return x - d_des * math.cos(t), y - d_des * math.sin(t)


def point_errors(follower_pose: Sequence[float], target: Sequence[float]) -> tuple[float, float, float]:
    """(e_x, e_y, e_θ) of a target point in the follower's frame; e_θ = 0 within the dead-band."""
    fx, fy, ft = (float(v) for v in follower_pose[:3])
    c, s = math.cos(ft), math.sin(ft)
    rx, ry = float(target[0]) - fx, float(target[1]) - fy
    e_x, e_y = c * rx + s * ry, -s * rx + c * ry
    near = e_x * e_x + e_y * e_y < HEADING_DEADBAND * HEADING_DEADBAND
    return e_x, e_y, 0.0 if near else math.atan2(e_y, e_x)


def clip(x: float, lo: float, hi: float) -> float:
    return min(max(x, lo), hi)


def pd_command(errors: Sequence[float], prev_errors: Sequence[float], dt: float, k_vp: float, k_vd: float,
               k_wp: float, k_wd: float, v_max: float, omega_max: float) -> tuple[float, float]:
    """Eq. 4 → (v, ω): derivatives by backward difference over dt, the angle difference wrapped."""
    de_x = (errors[0] - prev_errors[0]) / dt
    de_theta = wrap(errors[2] - prev_errors[2]) / dt
    v = clip(k_vp * errors[0] + k_vd * de_x, 0.0, v_max)
    omega = clip(k_wp * errors[2] + k_wd * de_theta, -omega_max, omega_max)
    return v, omega


@dataclasses.dataclass
class FollowerLaw:
    """Eq. 4 with its one piece of state, the previous errors."""

    d_des: float = 0.90
    k_vp: float = 0.8
    k_vd: float = 0.1
    k_wp: float = 1.4
    k_wd: float = 0.1
    v_max: float = 0.45
    omega_max: float = 1.0
    dt: float = 0.1

    def __post_init__(self) -> None:
        self.prev_errors: tuple[float, float, float] | None = None
        self.last_errors: tuple[float, float, float] | None = None

    def reset(self) -> None:
        """Forget the previous errors (the next step's derivative terms are 0)."""
        self.prev_errors = None

    def step(self, follower_pose: Sequence[float], leader_pose: Sequence[float]) -> tuple[float, float]:
        """One control step from the follower's pose and the leader pose it received (one frame) → (v, ω)."""
        errors = point_errors(follower_pose, virtual_target(leader_pose, self.d_des))
        prev = errors if self.prev_errors is None else self.prev_errors
        v, omega = pd_command(errors, prev, self.dt, self.k_vp, self.k_vd, self.k_wp, self.k_wd, self.v_max,
                              self.omega_max)
        self.prev_errors = self.last_errors = errors
        return v, omega


# ----------------------------------------------------------------------------------------------------------
# The same law on the leader's path (lfjax's `leader` topology, docs/world.md §17)

TRAIL_SPACING = 0.25  # × d_des between breadcrumbs, as lfjax.env.config.TRAIL_SPACING


def point_along_path(points: Sequence[Sequence[float]], s: float) -> tuple[float, float]:
    """The point at arc length s along the polyline points [M, 2] from points[0]; past its end, on the straight
    extension of the last segment (lfjax's `follower.point_along_path`)."""
    if s <= 0:
        return float(points[0][0]), float(points[0][1])
    start = 0.0
    for k in range(len(points) - 1):
        (ax, ay), (bx, by) = points[k][:2], points[k + 1][:2]
        length = math.hypot(bx - ax, by - ay)
        last = k == len(points) - 2
        if start <= s < start + length or last:
            frac = (s - start) / length if length > 0 else 0.0
            frac = max(frac, 0.0) if last else clip(frac, 0.0, 1.0)
            return ax + frac * (bx - ax), ay + frac * (by - ay)
        start += length
    return float(points[-1][0]), float(points[-1][1])


@dataclasses.dataclass
class PathFollowerLaw(FollowerLaw):
    """Eq. 4 on the point d_des back along the leader's received path instead of d_des behind its heading: the
    received leader positions are kept as breadcrumbs every TRAIL_SPACING·d_des (newest first), as lfjax's
    `leader` topology does for one follower. It does not cut the leader's corners, which matters on a sluggish
    robot (docs/deploying.md). The trail starts on the line from the first received pose through the follower."""

    crumbs: int = 6  # breadcrumbs kept: enough for d_des of path (lfjax: ⌈1 / TRAIL_SPACING⌉ + 2)

    def __post_init__(self) -> None:
        super().__post_init__()
        self.trail: list[tuple[float, float]] | None = None

    def reset(self) -> None:
        super().reset()
        self.trail = None

    def step(self, follower_pose: Sequence[float], leader_pose: Sequence[float]) -> tuple[float, float]:
        """One control step from the follower's pose and the leader pose it received → (v, ω)."""
        spacing = TRAIL_SPACING * self.d_des
        head = (float(leader_pose[0]), float(leader_pose[1]))
        if self.trail is None:  # crumbs along the start chain, leader → follower and on along that line
            chain = [head, (float(follower_pose[0]), float(follower_pose[1]))]
            self.trail = [point_along_path(chain, spacing * k) for k in range(1, self.crumbs + 1)]
        elif math.hypot(head[0] - self.trail[0][0], head[1] - self.trail[0][1]) >= spacing:
            self.trail = [head] + self.trail[:-1]
        target = point_along_path([head] + self.trail, self.d_des)
        errors = point_errors(follower_pose, target)
        prev = errors if self.prev_errors is None else self.prev_errors
        v, omega = pd_command(errors, prev, self.dt, self.k_vp, self.k_vd, self.k_wp, self.k_wd, self.v_max,
                              self.omega_max)
        self.prev_errors = self.last_errors = errors
        return v, omega
