"""What both nodes share, without ROS: message fields → plain values, input freshness from header stamps,
frame checks, the enable / pause / reset gate in front of the motors, the safety shield and status reports.

Every function here takes message-like objects (anything with the fields of the ROS message: `header.stamp.sec`,
`header.stamp.nanosec`, `header.frame_id`, `pose.position.x`, ...) and plain numbers, so it runs and is tested
without ROS. Times are seconds on the node's clock (`use_sim_time` included).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

CONTROL_PERIOD = 0.1  # s: the step both robots were simulated with (docs/world.md §3)

# ShieldConfig's fields the nodes rely on; every field of ShieldConfig is a node parameter `shield.<field>`.
SHIELD_FIELDS = ("body_radius", "stop_distance", "slow_distance", "corridor_half_width", "v_max", "omega_max",
                 "accel_v", "accel_omega", "dt", "stale_after")

# What the shield is shown on a robot without a LiDAR (`use_scan: false`): free space over the trained ±60°
# at 1°, so it clips and rate-limits the command and sees nothing to stop for.
FREE_SCAN_RAYS = 121

# An orientation whose squared norm is further from 1 is refused (tf2's tolerance for transforms).
QUATERNION_TOLERANCE = 0.01

# A pose (x, y, θ) of frame `source` in frame `target` from TF, or None: (target, source) → Sample | None.
Lookup = Callable[[str, str], "Sample | None"]


# ----------------------------------------------------------------------------------------------------------
# Message fields → plain values


def stamp_to_sec(stamp: Any) -> float:
    """A builtin_interfaces/Time (sec, nanosec) → seconds."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def yaw_from_quaternion(q: Any) -> float:
    """Heading (rotation about z) of a quaternion with fields x, y, z, w → rad in [−π, π]."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def wrap(a: float) -> float:
    """Angle wrapped to [−π, π) (lfjax's `wrap_angle`)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def pose_of(p: Any) -> np.ndarray:
    """A geometry_msgs/Pose → (x, y, θ) [3]."""
    return np.array([float(p.position.x), float(p.position.y), yaw_from_quaternion(p.orientation)])


def pose_problem(p: Any) -> str | None:
    """Why a geometry_msgs/Pose cannot be used, or None: its x or y or an orientation component is not finite,
    or the orientation is not a unit quaternion (|q|² further than QUATERNION_TOLERANCE from 1, as tf2 refuses
    for transforms: the heading read from it would be wrong; a zero quaternion has none)."""
    q = p.orientation
    values = [float(v) for v in (p.position.x, p.position.y, q.x, q.y, q.z, q.w)]
    if not all(math.isfinite(v) for v in values):
        return "pose is not finite"
    norm2 = sum(v * v for v in values[2:])
    if not abs(norm2 - 1.0) <= QUATERNION_TOLERANCE:
        return f"orientation is not a unit quaternion (|q|² = {norm2:.3g})"
    return None


def pose_of_transform(t: Any) -> np.ndarray:
    """A geometry_msgs/Transform → (x, y, θ) [3] of the child frame in the parent frame."""
    return np.array([float(t.translation.x), float(t.translation.y), yaw_from_quaternion(t.rotation)])


def compose(origin: Sequence[float], pose: Sequence[float]) -> np.ndarray:
    """pose (x, y, θ) given in a frame whose pose is `origin` → the pose in origin's frame [3]."""
    ox, oy, ot = (float(v) for v in origin)
    c, s = math.cos(ot), math.sin(ot)
    x, y, t = (float(v) for v in pose)
    return np.array([ox + c * x - s * y, oy + s * x + c * y, math.atan2(math.sin(ot + t), math.cos(ot + t))])


def relative(frame: Sequence[float], pose: Sequence[float]) -> np.ndarray:
    """A pose (x, y, θ) expressed in the frame of another pose (both in one frame) → [3] (x ahead, y left, θ)."""
    fx, fy, ft = (float(v) for v in frame)
    c, s = math.cos(ft), math.sin(ft)
    rx, ry = float(pose[0]) - fx, float(pose[1]) - fy
    return np.array([c * rx + s * ry, -s * rx + c * ry, wrap(float(pose[2]) - ft)])


def fill_pose(msg: Any, pose: Sequence[float]) -> Any:
    """Write (x, y, θ) into a geometry_msgs/Pose (z = 0, rotation about z only) → the message."""
    msg.position.x, msg.position.y, msg.position.z = float(pose[0]), float(pose[1]), 0.0
    half = 0.5 * float(pose[2])
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = 0.0, 0.0, math.sin(half), math.cos(half)
    return msg


def fill_twist(twist: Any, v: float, omega: float) -> Any:
    """Write (v, ω) into a geometry_msgs/Twist (linear.x, angular.z; every other component 0) → the twist."""
    twist.linear.x, twist.linear.y, twist.linear.z = float(v), 0.0, 0.0
    twist.angular.x, twist.angular.y, twist.angular.z = 0.0, 0.0, float(omega)
    return twist


@dataclasses.dataclass
class Scan:
    """The fields of a sensor_msgs/LaserScan the policy and the shield read (angles already corrected for a
    rotated mount). `angle_max` (None: not known) lets the shield check that the ranges fit the header."""

    ranges: np.ndarray
    angle_min: float
    angle_increment: float
    range_max: float
    range_min: float = 0.0
    angle_max: float | None = None


def scan_of(msg: Any, angle_offset: float = 0.0) -> Scan:
    """A sensor_msgs/LaserScan → `Scan` (angles shifted by `angle_offset`, rad)."""
    angle_max = getattr(msg, "angle_max", None)
    return Scan(np.asarray(msg.ranges, np.float64), float(msg.angle_min) + angle_offset, float(msg.angle_increment),
                float(msg.range_max), float(getattr(msg, "range_min", 0.0)),
                None if angle_max is None else float(angle_max) + angle_offset)


# ----------------------------------------------------------------------------------------------------------
# Stamped inputs


@dataclasses.dataclass
class Sample:
    """One input as the node holds it: its value, its header stamp (s) and frame."""

    value: Any
    stamp: float
    frame_id: str = ""


def freshness(name: str, sample: Sample | None, now: float, timeout: float, future_tolerance: float) -> str | None:
    """Why `sample` cannot be used at `now` (its age is now − its header stamp), or None when it can: missing,
    stamped more than `future_tolerance` s in the future, or older than `timeout` s."""
    if sample is None:
        return f"waiting for {name}"
    age = now - sample.stamp
    if age < -future_tolerance:
        return f"{name} is stamped {-age:.3f} s in the future"
    if not age <= timeout:
        return f"{name} is stale ({age:.2f} s old)"
    return None


class Inputs:
    """The newest accepted message of each input, as `Sample`s, and why the last one of each was refused.

    `offer` checks a message's stamp against the node clock (a stamp more than `future_tolerance` ahead is
    refused: the clocks disagree, and the message would read as fresh for too long), its frame against the
    one expected (empty: any), and takes the caller's verdict on its content (`invalid`, e.g.
    `pose_problem`). A refused message drops the input's previous sample too, so the node stops until a good
    one arrives; `problem` then names the refusal."""

    def __init__(self, timeout: float, future_tolerance: float):
        self.timeout, self.future_tolerance = float(timeout), float(future_tolerance)
        self.samples: dict[str, Sample] = {}
        self.refused: dict[str, str] = {}

    def offer(self, name: str, value: Any, header: Any, now: float, expected_frame: str = "",
              invalid: str | None = None) -> str | None:
        """Accept (→ None) or refuse (→ the reason) one message's value with its header; `invalid`: why its
        content cannot be used (None: it can)."""
        stamp, frame = stamp_to_sec(header.stamp), str(header.frame_id)
        reason = None
        if expected_frame and frame != expected_frame:
            reason = f"{name} frame {frame!r} is not {expected_frame!r}"
        elif now - stamp < -self.future_tolerance:
            reason = f"{name} refused: stamped {stamp - now:.3f} s in the future"
        elif invalid:
            reason = f"{name} refused: {invalid}"
        if reason is None:
            self.samples[name] = Sample(value, stamp, frame)
            self.refused.pop(name, None)
        else:
            self.samples.pop(name, None)
            self.refused[name] = reason
        return reason

    def get(self, name: str) -> Sample | None:
        return self.samples.get(name)

    def problem(self, name: str, now: float, sample: Sample | None = None) -> str | None:
        """Why input `name` (or the given sample of it) cannot be used now, or None."""
        sample = self.samples.get(name) if sample is None else sample
        if sample is None and name in self.refused:
            return self.refused[name]
        return freshness(name, sample, now, self.timeout, self.future_tolerance)


def pose_source(inputs: Inputs, now: float, tf_sample: Sample | None, odom_name: str = "odom") -> tuple[Sample | None, str]:
    """The robot's own pose: TF's when it is fresh, else the odometry topic's (the static fallback) →
    (sample or None, "tf" | "odom" | the reason neither can be used)."""
    if tf_sample is not None and inputs.problem("tf", now, tf_sample) is None:
        return tf_sample, "tf"
    odom = inputs.problem(odom_name, now)
    if odom is None:
        return inputs.get(odom_name), odom_name
    if tf_sample is not None:
        return None, f"{inputs.problem('tf', now, tf_sample)} and {odom}"
    return None, odom


def in_frame(sample: Sample, frame: str, own: Sample | None, own_frame: str, lookup: Lookup | None,
             default_frame: str) -> np.ndarray | str:
    """A pose sample (x, y, θ in its frame) → the pose in `frame`, or the reason it cannot be placed there.

    Frames: the sample's own (empty reads as `default_frame`) equal to `frame` → as it is; equal to
    `own_frame`, the frame of `own` (the robot's pose there) → relative to `own`, i.e. in the robot's base
    frame (so pass `own` only when `frame` is the base frame); otherwise through TF (`lookup(frame, sample
    frame)`, the newest transform: a static one has no stamp to check)."""
    src = sample.frame_id or default_frame
    if src == frame:
        return np.asarray(sample.value, np.float64)
    if own is not None and src == own_frame:
        return relative(own.value, sample.value)
    t = lookup(frame, src) if lookup is not None else None
    if t is None:
        return f"no transform from {src!r} to {frame!r}"
    return compose(t.value, sample.value)


# ----------------------------------------------------------------------------------------------------------
# The gate in front of the motors


@dataclasses.dataclass
class Decision:
    """One control tick's outcome: the command to publish and why."""

    v: float
    omega: float
    status: str
    warn: bool = False  # a fault the operator should see (throttled), not a normal state such as "disabled"
    acted: bool = False  # whether the controller (policy or PD law) ran this tick
    asked: tuple[float, float] | None = None  # the controller's command, before the shield
    shield: str = ""  # the shield's reason ("" without a shield)


class Gate:
    """Enable, pause and shield handling shared by both nodes.

    Any tick that stops (disabled, an input missing, stale, refused or in the wrong frame, arrived, an
    error) marks a pause; the first tick that drives after it calls `on_resume` (the node clears the
    controller's memory: the policy's frame stack and previous command, the PD law's previous errors) and
    resets the shield, so nothing from before the pause is carried across it. Stops bypass the shield (a
    stop is never rate-limited); commands go through it when it is enabled."""

    def __init__(self, shield: Any = None, enabled: bool = False, on_resume: Callable[[], None] | None = None):
        self.shield = shield
        self.enabled = bool(enabled)
        self.paused = True
        self.on_resume = on_resume
        self.resumes = 0
        self.estopped = False

    @property
    def off_status(self) -> str:
        """What a tick that may not drive reports: the latched e-stop, or plain disabled."""
        return "e-stop (latched until reset)" if self.estopped else "disabled"

    def set_enabled(self, flag: bool) -> bool:
        """→ whether the state changed (enabling is refused while the e-stop is latched)."""
        if flag and self.estopped:
            return False
        changed = bool(flag) != self.enabled
        self.enabled = bool(flag)
        return changed

    def emergency_stop(self) -> bool:
        """Latch the e-stop: disabled until `reset` (and an enable after it) → whether it was not latched before."""
        changed = not self.estopped
        self.estopped, self.enabled, self.paused = True, False, True
        return changed

    def reset(self) -> None:
        self.estopped = False
        self.paused = True
        if self.shield is not None:
            self.shield.reset()

    def stop(self, status: str, warn: bool = False) -> Decision:
        self.paused = True
        return Decision(0.0, 0.0, status, warn)

    def resume(self) -> bool:
        """Call before the controller acts: → whether this ends a pause (memory cleared, shield reset)."""
        if not self.paused:
            return False
        self.paused = False
        self.resumes += 1
        if self.on_resume is not None:
            self.on_resume()
        if self.shield is not None:
            self.shield.reset()
        return True

    def command(self, v: float, omega: float, scan: Scan | None, age: float) -> Decision:
        """The controller's (v, ω) through the shield (when there is one) → the decision. `age`: seconds since
        the oldest input the command was computed from was stamped; `scan` None: a robot without a LiDAR (the
        shield is shown free space: it clips and rate-limits only). A shield stop ("stop_*") is reported as a
        warning; slowing, rate limits and clipping are normal driving (`Decision.shield` says which). Without a
        shield a command that is not finite stops (paused, as any stop)."""
        asked = (float(v), float(omega))
        if self.shield is None:
            if not (math.isfinite(asked[0]) and math.isfinite(asked[1])):  # nothing else would catch it
                return self.stop(f"stopped: the controller's command {asked} is not finite", warn=True)
            return Decision(asked[0], asked[1], "driving", acted=True, asked=asked)
        if scan is None:
            scan = Scan(np.full(FREE_SCAN_RAYS, np.inf), -math.pi / 3, 2 * math.pi / 3 / (FREE_SCAN_RAYS - 1), 1.0)
        d = self.shield.filter(asked[0], asked[1], scan.ranges, scan.angle_min, scan.angle_increment, scan.range_max,
                               range_min=scan.range_min, age=float(age), angle_max=scan.angle_max)
        reason = str(d.reason)
        stop = reason.startswith("stop_")
        return Decision(float(d.v), float(d.omega), f"shield: {reason}" if stop else "driving", warn=stop, acted=True,
                        asked=asked, shield=reason)


class StatusReport:
    """What to log for a tick's status: a change of status once (info, or warning for a fault), and a fault
    that persists again every `period` s (a throttled warning) → (level, text) or None."""

    def __init__(self, period: float = 2.0):
        self.period = float(period)
        self.status: str | None = None
        self.last_warn = -math.inf

    def __call__(self, decision: Decision, now: float) -> tuple[str, str] | None:
        changed = decision.status != self.status
        self.status = decision.status
        if decision.warn:
            if changed or now - self.last_warn >= self.period:
                self.last_warn = now
                return "warn", decision.status
            return None
        return ("info", decision.status) if changed else None


# ----------------------------------------------------------------------------------------------------------
# Parameters


def _shield_defaults(config_cls: Any) -> dict[str, Any]:
    """ShieldConfig's fields → their defaults (a dataclass)."""
    default = config_cls()
    names = [f.name for f in dataclasses.fields(config_cls)]
    missing = set(SHIELD_FIELDS) - set(names)
    if missing:
        raise TypeError(f"ShieldConfig lacks the fields {sorted(missing)}")
    return {name: getattr(default, name) for name in names}


def shield_parameters(config_cls: Any, **overrides: Any) -> dict[str, Any]:
    """`shield.enabled` and `shield.<field>` for every ShieldConfig field (numbers as floats, flags as bools),
    defaults from ShieldConfig() except `overrides` (a node's own speed limits and step)."""
    out: dict[str, Any] = {"shield.enabled": True}
    for name, value in _shield_defaults(config_cls).items():
        value = overrides.get(name, value)
        out[f"shield.{name}"] = value if isinstance(value, bool) else float(value)
    return out


def make_shield(params: Mapping[str, Any], shield_cls: Any, config_cls: Any) -> Any:
    """The node's SafetyShield from its `shield.*` parameters, or None when `shield.enabled` is false."""
    if not params.get("shield.enabled", True):
        return None
    fields = {}
    for name, default in _shield_defaults(config_cls).items():
        value = params.get(f"shield.{name}", default)
        fields[name] = bool(value) if isinstance(default, bool) else float(value)
    return shield_cls(config_cls(**fields))


def floats(value: Any, n: int | None = None, name: str = "parameter") -> list[float]:
    """A list parameter → floats (checking the length when `n` is given)."""
    out = [float(v) for v in (value or [])]
    if n is not None and len(out) != n:
        raise ValueError(f"{name} must have {n} numbers, got {out}")
    return out
