"""One fuzzed node and its world (`Episode`), and what the fuzz decides from the generated messages alone: which
inputs are usable, what a published command must be, the counts (`Tally`). `tests/support/fuzz_nodes.py`'s
docstring lists the checks."""

from __future__ import annotations

import array
import dataclasses
import math
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from lfjax_ros2 import standin
from lfjax_ros2.standin import (
    Bool,
    Header,
    LaserScan,
    Odometry,
    Pose,
    PoseStamped,
    PoseWithCovariance,
    Quaternion,
    Time,
    Transform,
    TransformStamped,
    Trigger,
    Twist,
    TwistStamped,
    TwistWithCovariance,
    Vector3,
)

from support.fuzz_nodes_inputs import (
    BASE,
    CHECKS,
    EPS,
    FORWARD,
    GOAL,
    GOAL_RADIUS,
    ODD_FRAME,
    ODOM,
    QUAT_TOLERANCE,
    TRAINED_BEAMS,
    Event,
    Spec,
)

# ----------------------------------------------------------------------------------------------------------
# What is usable, decided here from the generated messages


def stamp_seconds(stamp: Time) -> float:
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def quaternion_ok(q: tuple) -> bool:
    return all(math.isfinite(c) for c in q) and abs(sum(c * c for c in q) - 1.0) <= QUAT_TOLERANCE + 1e-9


def _mod_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def covered(directions: np.ndarray, a0: float, inc: float, n: int, slack: float = 1e-4) -> np.ndarray:
    """For each direction, whether some ray a0 + i·inc (i < n) lies within |inc|/2 + slack of it, mod 2π."""
    if n == 0 or not (math.isfinite(a0) and math.isfinite(inc)) or inc == 0:
        return np.zeros(directions.shape, bool)
    out = np.zeros(directions.shape, bool)
    for turn in range(-3, 4):
        k = np.round((directions + 2 * math.pi * turn - a0) / inc)
        k = np.clip(k, 0, n - 1)
        out |= _mod_distance(a0 + k * inc, directions) <= abs(inc) / 2 + slack
    return out


def scan_problem(d: dict, shield: dict | None, leader: bool) -> str | None:
    """Why a scan (its fields) is unusable (the module docstring), or None. `shield`: the node's shield
    parameters (None: no shield); `leader`: the policy reads it."""
    if shield is None and not leader:  # the follower reads its scan only through the shield
        return None
    r = np.asarray(d["ranges"], np.float64)
    n = r.size
    a0, inc = float(d["angle_min"]), float(d["angle_increment"])
    r_min, r_max = float(d["range_min"]), float(d["range_max"])
    if n == 0:
        return "empty"
    if not (math.isfinite(a0) and math.isfinite(inc)):
        return "angles not finite"
    if leader and not covered(TRAINED_BEAMS, a0, inc, n).all():
        return "trained beams not covered"
    if shield is None:
        return None
    if not inc > 0:
        return "increment ≤ 0"
    if inc > float(shield["max_increment"]) + 1e-6:
        return "increment too coarse"
    if math.isnan(r_min) or math.isnan(r_max) or not r_max > max(r_min, 0.0):
        return "range limits"
    if abs(a0 + (n - 1) * inc - float(d["angle_max"])) > 1.01 * inc + 1e-4:
        return "ranges do not fit the header"
    if (n - 1) * inc > 2 * math.pi + inc + 1e-3:
        return "more than a turn"
    if not covered(FORWARD, a0, inc, n).all():
        return "±60° not covered"
    angles = a0 + inc * np.arange(n)
    forward = _mod_distance(angles, 0.0) <= math.pi / 3 + inc / 2 + 1e-3
    with np.errstate(invalid="ignore"):
        usable = np.isinf(r) | (np.isfinite(r) & (r >= max(r_min, 0.0)))
    if not np.any(usable & forward):
        return "no usable reading ahead"
    return None


def obstacle_within_stop(d: dict, shield: dict) -> bool:
    """Whether a valid reading lies in the corridor ahead within stop_distance of the body (or −inf ahead)."""
    r = np.asarray(d["ranges"], np.float64)
    a0, inc = float(d["angle_min"]), float(d["angle_increment"])
    r_min, r_max = float(d["range_min"]), float(d["range_max"])
    if r.size == 0 or not (math.isfinite(a0) and math.isfinite(inc)) or math.isnan(r_min) or math.isnan(r_max):
        return False
    ang = a0 + inc * np.arange(r.size)
    with np.errstate(all="ignore"):
        valid = np.isfinite(r) & (r >= max(r_min, 0.0)) & (r <= r_max)
        x, y = r * np.cos(ang), r * np.sin(ang)
        hit = (valid & (x > EPS) & (np.abs(y) <= float(shield["corridor_half_width"]) - EPS)
               & (x - float(shield["body_radius"]) <= float(shield["stop_distance"]) - EPS))
        touching = (r == -np.inf) & (np.cos(ang) > 1e-3)
    return bool(np.any(hit | touching))


# ----------------------------------------------------------------------------------------------------------
# Messages


def _time(t: float) -> Time:
    t = min(max(t, -(2.0**31)), 2.0**31 - 1)
    sec = math.floor(t)
    return Time(int(sec), min(int(round((t - sec) * 1e9)), 999_999_999))


def _quat(yaw: float) -> tuple:
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def _pose_values(pose: np.ndarray, fault: str, desc: dict) -> tuple[tuple, tuple]:
    """(x, y, z), (qx, qy, qz, qw) of a pose with a fault."""
    x, y, t = (float(v) for v in pose)
    q = _quat(t)
    if fault == "nan_x":
        x = math.nan
    elif fault == "nan_y":
        y = math.nan
    elif fault == "nan_q":
        q = (q[0], q[1], math.nan, q[3])
    elif fault == "inf_x":
        x = math.inf if desc["noise"][0] > 0 else -math.inf
    elif fault == "huge":
        x, y = 1e300, -1e300
    elif fault == "extreme":  # finite, but differences overflow
        x, y = (1.7e308, -1.7e308) if desc["noise"][0] > 0 else (-1.7e308, 1.7e308)
    elif fault == "quat_zero":
        q = (0.0, 0.0, 0.0, 0.0)
    elif fault == "quat_scaled":
        q = tuple(c * desc["scale"] for c in q)
    elif fault == "quat_tiny":
        q = tuple(c * 1e-200 for c in q)
    elif fault == "quat_near_unit":
        q = tuple(c * 1.004 for c in q)  # |q|² = 1.008: within tf2's tolerance
    elif fault == "neg_w":
        q = tuple(-c for c in q)
    return (x, y, 0.0), q


def _pose_msg(position: tuple, q: tuple) -> Pose:
    return Pose(Vector3(*position), Quaternion(*q))


def _relative(frame: np.ndarray, pose: np.ndarray) -> np.ndarray:
    c, s = math.cos(frame[2]), math.sin(frame[2])
    dx, dy = pose[0] - frame[0], pose[1] - frame[1]
    return np.array([c * dx + s * dy, -s * dx + c * dy, pose[2] - frame[2]])


@dataclasses.dataclass
class Seen:
    """The newest message of one input, as this script judges it."""

    stamp: float
    arrived_at: float
    frame: str
    pose_ok: bool = True  # position and orientation finite, orientation a unit quaternion
    position_ok: bool = True
    position: tuple = (0.0, 0.0)
    twist_ok: bool = True
    scan: dict | None = None  # its fields, ranges as float64
    scan_problem: str | None = None
    obstacle: bool = False


# ----------------------------------------------------------------------------------------------------------
# The runner


class Tally:
    """Counts across episodes."""

    def __init__(self) -> None:
        self.counts: Counter = Counter({k: 0 for k in ("inputs", "episodes", "ticks", "commands_published",
                                                       "nonzero_commands", *CHECKS)})
        self.inputs_by_kind: Counter = Counter()
        self.stops: Counter = Counter()
        self.driving: Counter = Counter()
        self.nodes: Counter = Counter()
        self.armed: Counter = Counter()  # ticks at which each stop promise applied
        self.first: dict[str, dict] = {}

    def fail(self, check: str, episode: Episode, detail: str) -> None:
        self.counts[check] += 1
        if check not in self.first:
            self.first[check] = {"detail": detail[:600], "spec": episode.spec.brief(),
                                 "recent": [_brief(e) for e in episode.recent]}

    def failures(self) -> int:
        return sum(self.counts[k] for k in CHECKS)

    def merge(self, other: Tally) -> None:
        self.counts.update(other.counts)
        self.inputs_by_kind.update(other.inputs_by_kind)
        self.stops.update(other.stops)
        self.driving.update(other.driving)
        self.armed.update(other.armed)
        self.nodes.update(other.nodes)
        for k, v in other.first.items():
            self.first.setdefault(k, v)


def _brief(event: Event) -> str:
    kind, d = event
    short = {k: (f"<{len(v)} ranges>" if k == "ranges" else v) for k, v in d.items() if k != "noise"}
    return f"{kind} {short}"[:300]


def stop_reason(status: str) -> str:
    """A stop's status → a category."""
    s = status
    if s.startswith("disabled"):
        return "disabled"
    if s.startswith("arrived"):
        return "arrived"
    if s.startswith("shield: "):
        return "shield_" + s[len("shield: "):]
    if s.startswith("stopped: "):
        return "controller_error"
    if "waiting for" in s:
        return "missing"
    if "future" in s:
        return "future"
    if "is stale" in s:
        return "stale"
    if "frame" in s and "is not" in s:
        return "wrong_frame"
    if "no transform" in s:
        return "no_transform"
    if "not finite" in s or "quaternion" in s:
        return "invalid_pose"
    return "other"


class Episode:
    """One node on the stand-ins, its world (the robot follows its commands, the peer drives along) and this
    script's view of its inputs."""

    def __init__(self, spec: Spec, ros: Any, policy_dirs: dict[str, Path], tally: Tally):
        from lfjax_ros2 import follower, leader

        self.spec, self.tally = spec, tally
        module = leader if spec.node == "leader" else follower
        params = dict(spec.params)
        if spec.node == "leader":
            params["policy_dir"] = str(policy_dirs[spec.policy])
        self.node = module.node_class(ros)(parameter_overrides=[standin.Parameter(k, value=v) for k, v in params.items()])
        self.clock = standin.Node.clock
        self.cmd_pub = self.node.publishers["cmd_vel"]
        self.internal_error: BaseException | None = None
        core_tick = self.node.core.tick

        def tick(*args: Any, **kwargs: Any) -> Any:
            try:
                return core_tick(*args, **kwargs)
            except Exception as err:  # noqa: BLE001 - the timer turns it into a stop; counted here
                self.internal_error = err
                raise

        self.node.core.tick = tick
        self.shield = ({k[len("shield."):]: spec.value(k) for k in self.node.params if k.startswith("shield.")}
                       if spec.shield else None)
        self.timeout, self.future = float(spec.value("input_timeout")), float(spec.value("future_tolerance"))
        self.use_tf = bool(spec.value("use_tf"))
        self.scan_frame = str(spec.value("scan_frame"))
        self.limits = spec.limits()
        self.needs_twist = spec.node == "leader" and bool(self.node.core.policy.obs_config.velocity)
        self.enabled = bool(spec.value("start_enabled"))
        self.latched = False
        self.seen: dict[str, Seen] = {}
        self.last_stamp: dict[str, Time] = {}
        self.tf_own: tuple[float, np.ndarray] | None = None  # (stamp, pose) of odom → base_link
        self.tf_odd = False
        self.own = np.array(spec.start, np.float64)  # the robot's true pose (odom frame)
        self.peer = (self.own + [1.9, 0.0, 0.0]) if spec.node == "follower" else self.behind(self.own)
        self.peer_omega = 0.0
        self.prev_cmd = (0.0, 0.0)
        self.recent: list[Event] = []
        if self.use_tf and spec.odd_tf:
            self.set_odd_tf()
        if spec.tf_mode == "once":
            self.set_own_tf(("age", 0.0), [0.0, 0.0, 0.0])
        tally.counts["episodes"] += 1
        tally.nodes[f"{spec.node}{'_' + spec.policy if spec.policy else ''}{'' if spec.shield else '_no_shield'}"] += 1

    @staticmethod
    def behind(pose: np.ndarray) -> np.ndarray:
        return pose - [0.9 * math.cos(pose[2]), 0.9 * math.sin(pose[2]), 0.0]

    # --- world ------------------------------------------------------------------------------------------------
    def advance(self, dt: float) -> None:
        dt = min(max(dt, 0.0), 1.0)
        v, w = self.prev_cmd
        x, y, t = self.own
        self.own = np.array([x + v * dt * math.cos(t + w * dt / 2), y + v * dt * math.sin(t + w * dt / 2), t + w * dt])
        if self.spec.node == "leader":  # the follower keeps ~0.9 m behind
            target = self.behind(self.own)
            self.peer = self.peer + min(1.0, 3 * dt) * (target - self.peer)
        else:  # the leader drives at 0.3 m/s and wanders
            self.peer_omega = min(max(self.peer_omega + np.sin(self.clock.t * 1.7) * 0.05, -0.5), 0.5)
            px, py, pt = self.peer
            self.peer = np.array([px + 0.3 * dt * math.cos(pt), py + 0.3 * dt * math.sin(pt), pt + self.peer_omega * dt])

    def stamp(self, topic: str, desc: tuple) -> Time:
        kind, value = desc
        now = self.clock.t
        last = self.last_stamp.get(topic)
        if kind == "age":
            stamp = _time(now - value)
        elif kind == "future_ok":  # ahead, within future_tolerance
            stamp = _time(now + 0.9 * self.future * value / 0.05)
        elif kind == "stale":
            stamp = _time(now - self.timeout - 0.01 - value)
        elif kind == "future":
            stamp = _time(now + self.future + 0.01 + value)
        elif kind == "zero":
            stamp = Time(0, 0)
        elif kind == "repeat":
            stamp = last if last is not None else _time(now)
        elif kind == "backwards":
            stamp = _time((stamp_seconds(last) if last is not None else now) - 0.01 - value / 6)
        elif kind == "bignano":  # a fresh time with nanosec ≥ 10⁹ (sec one or more lower)
            base = _time(now - value)
            k = int(1 + value * 40) % 4 + 1
            stamp = Time(base.sec - k, base.nanosec + k * 10**9) if base.nanosec + k * 10**9 < 2**32 else base
        elif kind == "negative":
            stamp = Time(-5, 0)
        elif kind == "max":
            stamp = Time(2**31 - 1, 999_999_999)
        else:
            raise ValueError(kind)
        self.last_stamp[topic] = stamp
        return stamp

    # --- inputs -------------------------------------------------------------------------------------------
    def apply(self, event: Event) -> None:
        kind, d = event
        self.recent = (self.recent + [event])[-10:]
        self.tally.counts["inputs"] += 1
        self.tally.inputs_by_kind[kind] += 1
        if kind == "tick":
            self.tick(float(d["dt"]))
        elif kind == "clock":
            self.clock.t += float(d["dt"])
        elif kind == "enable":
            self.enabled = bool(d["flag"])
            self.call(lambda: self.node.subscriptions["enable"].callback(Bool(bool(d["flag"]))))
        elif kind == "reset":
            self.latched = False
            before = self.cmd_pub.count
            self.call(lambda: self.node.services["reset"].callback(Trigger.Request(), Trigger.Response()))
            if self.cmd_pub.count > before:
                self.published("reset")
        elif kind == "tf":
            self.tf(d)
        else:
            self.message(kind, d)

    def call(self, fn: Callable[[], Any]) -> None:
        try:
            fn()
        except Exception as err:  # noqa: BLE001 - counting them is the point
            self.tally.fail("exceptions", self, f"{type(err).__name__}: {err}")

    def set_own_tf(self, stamp_desc_: tuple, offset: list) -> None:
        stamp = self.stamp("tf", stamp_desc_)
        pose = self.own + np.asarray(offset)
        self.node_tf()[(ODOM, BASE)] = TransformStamped(Header(stamp, ODOM), BASE,
                                                        Transform(Vector3(pose[0], pose[1], 0.0), Quaternion(*_quat(pose[2]))))
        self.tf_own = (stamp_seconds(stamp), pose)

    def set_odd_tf(self) -> None:
        target = BASE if self.spec.node == "leader" else ODOM
        self.node_tf()[(target, ODD_FRAME[self.spec.node])] = TransformStamped(
            Header(_time(self.clock.t), target), ODD_FRAME[self.spec.node],
            Transform(Vector3(0.5, -0.2, 0.0), Quaternion(*_quat(0.3))))
        self.tf_odd = True

    def node_tf(self) -> dict:
        return self.node.tf_buffer.transforms if self.node.tf_buffer is not None else {}

    def tf(self, d: dict) -> None:
        if not self.use_tf:
            return
        if d["op"] == "remove":
            if d["which"] == "own":
                self.node_tf().pop((ODOM, BASE), None)
                self.tf_own = None
            else:
                target = BASE if self.spec.node == "leader" else ODOM
                self.node_tf().pop((target, ODD_FRAME[self.spec.node]), None)
                self.tf_odd = False
        elif d["which"] == "own":
            self.set_own_tf(d["stamp"], d["offset"])
        else:
            self.set_odd_tf()

    def message(self, topic: str, d: dict) -> None:
        now = self.clock.t
        stamp = self.stamp(topic, d["stamp"])
        header = Header(stamp, d["frame"])
        seen = Seen(stamp_seconds(stamp), now, d["frame"])
        if d.get("teleport") is not None and d.get("pose") == "teleport":
            if topic == "odom":
                self.own = self.own + np.asarray(d["teleport"])
            else:
                self.peer = self.peer + np.asarray(d["teleport"])
        if topic == "scan":
            fields = {k: d[k] for k in ("angle_min", "angle_max", "angle_increment", "range_min", "range_max")}
            ranges = d["ranges"]
            container = array.array("f", ranges.tolist()) if ranges.dtype == np.float32 else list(map(float, ranges))
            msg = LaserScan(header=header, ranges=container, **fields)
            scan = {**fields, "ranges": np.asarray(ranges, np.float64)}
            seen.scan = scan
            seen.scan_problem = scan_problem(scan, self.shield, self.spec.node == "leader")
            seen.obstacle = self.shield is not None and obstacle_within_stop(scan, self.shield)
        elif topic == "odom" or topic == "leader_odom":
            base = (self.own if topic == "odom" else self.peer) + np.asarray(d["noise"])
            position, q = _pose_values(base, d["pose"], d)
            v, w = self.prev_cmd if topic == "odom" else (0.3, self.peer_omega)
            twist = {"true": (v, w), "nan_v": (math.nan, w), "nan_w": (v, math.nan), "inf_v": (math.inf, w),
                     "huge": (1e6, -1e6)}[d.get("twist", "true")]
            msg = Odometry(header, BASE, PoseWithCovariance(_pose_msg(position, q)),
                           TwistWithCovariance(Twist(Vector3(twist[0], 0.0, 0.0), Vector3(0.0, 0.0, twist[1]))))
            seen.position_ok = all(math.isfinite(c) for c in position)
            seen.pose_ok = seen.position_ok and quaternion_ok(q)
            seen.position = position[:2]
            seen.twist_ok = all(math.isfinite(c) for c in twist)
        else:  # a PoseStamped of the peer
            frame = d["frame"] or (BASE if self.spec.node == "leader" else ODOM)
            pose = self.peer + np.asarray(d["noise"])
            if frame == BASE:
                pose = _relative(self.own, pose)
            position, q = _pose_values(pose, d["pose"], d)
            msg = PoseStamped(header, _pose_msg(position, q))
            seen.position_ok = all(math.isfinite(c) for c in position)
            seen.pose_ok = seen.position_ok and quaternion_ok(q)
        self.seen[topic] = seen
        self.call(lambda: self.node.subscriptions[topic].callback(msg))

    # --- judging --------------------------------------------------------------------------------------------
    def freshness(self, stamp: float, arrived_at: float | None, now: float) -> str:
        """"bad" (clearly unusable by its stamp), "good" (clearly usable) or "edge"."""
        age = now - stamp
        early = [age] + ([arrived_at - stamp] if arrived_at is not None else [])
        if age > self.timeout + EPS or min(early) < -self.future - EPS:
            return "bad"
        if age < self.timeout - EPS and min(early) > -self.future + EPS:
            return "good"
        return "edge"

    def judge(self, now: float) -> tuple[dict[str, str], bool]:
        """The stop promises that apply at this tick → ({check: why}, whether every input is clearly usable)."""
        why: dict[str, str] = {}
        clear = True

        def flag(check: str, text: str) -> None:
            why.setdefault(check, text)

        # the own pose: TF (fresh) or the odometry topic
        tf_state = self.freshness(self.tf_own[0], None, now) if (self.use_tf and self.tf_own is not None) else "bad"
        odom = self.seen.get("odom")
        odom_state = self.freshness(odom.stamp, odom.arrived_at, now) if odom is not None else "bad"
        odom_usable = odom is not None and odom_state != "bad" and odom.frame == ODOM and odom.pose_ok
        own_usable = tf_state != "bad" or odom_usable
        if not own_usable:
            if odom is None or odom_state == "bad":
                flag("stale_not_stopped", "own pose: no fresh TF and odom missing, stale or future")
            elif odom.frame != ODOM:
                flag("frame_not_stopped", f"own pose: odom in frame {odom.frame!r}")
            else:
                flag("bad_pose_not_stopped", "own pose: odom pose not finite or not a unit quaternion")
        clear &= tf_state == "good" or (odom_usable and odom_state == "good")
        if self.needs_twist:
            if odom is None or odom_state == "bad":
                flag("stale_not_stopped", "odom twist missing, stale or future")
            elif odom.frame != ODOM:
                flag("frame_not_stopped", "odom twist in the wrong frame")
            elif not odom.twist_ok:
                flag("bad_pose_not_stopped", "odom twist not finite")
            clear &= odom is not None and odom_state == "good" and odom.frame == ODOM and odom.twist_ok
        # the peer's pose
        topic = self.spec.peer_topic
        peer = self.seen.get(topic)
        leader = self.spec.node == "leader"
        if peer is None or self.freshness(peer.stamp, peer.arrived_at, now) == "bad":
            flag("stale_not_stopped", f"{topic} missing, stale or future")
        elif not (peer.position_ok if leader else peer.pose_ok):
            flag("bad_pose_not_stopped", f"{topic} not finite" + ("" if leader else " or not a unit quaternion"))
        else:
            frame = peer.frame or (BASE if leader else ODOM)
            placeable = frame == (BASE if leader else ODOM) or (leader and frame == ODOM) or (
                self.use_tf and self.tf_odd and frame == ODD_FRAME[self.spec.node])
            if not placeable:
                flag("frame_not_stopped", f"{topic} in frame {frame!r}")
        clear &= peer is not None and self.freshness(peer.stamp, peer.arrived_at, now) == "good" and peer.pose_ok
        # the scan
        if self.spec.use_scan:
            scan = self.seen.get("scan")
            scan_frame = self.scan_frame
            if scan is None or self.freshness(scan.stamp, scan.arrived_at, now) == "bad":
                flag("stale_not_stopped", "scan missing, stale or future")
            elif scan_frame and scan.frame != scan_frame:
                flag("frame_not_stopped", f"scan frame {scan.frame!r}")
            elif scan.scan_problem is not None:
                flag("unusable_scan_not_stopped", f"scan: {scan.scan_problem} ({scan.scan and _scan_brief(scan.scan)})")
            clear &= scan is not None and self.freshness(scan.stamp, scan.arrived_at, now) == "good"
        clear &= not why
        return why, clear

    def arrival(self, now: float, clear: bool) -> None:
        """Latch arrival as the node must: enabled, every input clearly usable and every fresh own pose within
        the goal radius."""
        if self.spec.node != "leader" or not (self.enabled and clear):
            return
        candidates = []
        if self.use_tf and self.tf_own is not None:
            state = self.freshness(self.tf_own[0], None, now)
            if state == "edge":
                return
            if state == "good":
                candidates.append(self.tf_own[1][:2])
        odom = self.seen.get("odom")
        if odom is not None and odom.frame == ODOM:
            state = self.freshness(odom.stamp, odom.arrived_at, now)
            if state == "edge" or (state == "good" and not odom.pose_ok):
                return
            if state == "good":
                candidates.append(odom.position)
        if candidates and all(math.hypot(p[0] - GOAL[0], p[1] - GOAL[1]) < GOAL_RADIUS - EPS for p in candidates):
            self.latched = True

    def tick(self, dt: float) -> None:
        self.clock.t += dt
        self.advance(dt)
        now = self.clock.t
        self.internal_error = None
        before = self.cmd_pub.count
        self.call(lambda: self.node.timers[0].callback())
        self.tally.counts["ticks"] += 1
        if self.internal_error is not None:
            self.tally.fail("internal_errors", self, f"{type(self.internal_error).__name__}: {self.internal_error}")
        if self.cmd_pub.count == before:
            return
        v, w = self.published("tick")
        decision = self.node.last_decision
        if decision is not None:
            if decision.status == "driving":
                self.tally.driving[decision.shield or "no_shield"] += 1
            else:
                self.tally.stops["internal_error" if self.internal_error is not None else stop_reason(decision.status)] += 1
        why, clear = self.judge(now)
        self.arrival(now, clear)
        if not self.enabled:
            why.setdefault("disabled_not_stopped", "disabled")
        if self.latched:
            why.setdefault("arrived_not_stopped", "arrived")
        status = decision.status if decision is not None else "?"
        self.tally.armed.update(why.keys())
        if v != 0.0 or w != 0.0:
            for check, text in why.items():
                self.tally.fail(check, self, f"({v}, {w}) [{status}] {text}")
        if self.shield is not None and self.spec.use_scan and "scan" in self.seen and self.seen["scan"].obstacle:
            self.tally.armed["obstacle_not_stopped"] += 1
            if v != 0.0:
                self.tally.fail("obstacle_not_stopped", self, f"({v}, {w}) [{status}] {_scan_brief(self.seen['scan'].scan)}")
        if self.spec.node == "leader" and decision is not None and decision.acted:
            policy = self.node.core.policy
            self.tally.armed["policy_non_finite"] += 1
            if not (np.all(np.isfinite(policy.last_frame)) and np.all(np.isfinite(policy.last_q))):
                self.tally.fail("policy_non_finite", self, f"acted ({v}, {w}) [{status}] on a non-finite observation")

    def published(self, what: str) -> tuple[float, float]:
        """Check the newest cmd_vel message → its (v, ω)."""
        msg = self.cmd_pub.messages[-1]
        twist = msg.twist if isinstance(msg, TwistStamped) else msg
        v, w = twist.linear.x, twist.angular.z
        self.tally.counts["commands_published"] += 1
        self.tally.counts["nonzero_commands"] += (v != 0.0 or w != 0.0)
        status = self.node.last_decision.status if (what == "tick" and self.node.last_decision) else what
        if not (isinstance(v, float) and isinstance(w, float) and math.isfinite(v) and math.isfinite(w)):
            self.tally.fail("non_finite", self, f"({v}, {w}) [{status}]")
        v_max, w_max = self.limits
        if not (0.0 <= v <= v_max and -w_max <= w <= w_max):
            self.tally.fail("out_of_limit", self, f"({v}, {w}) beyond v ∈ [0, {v_max}], |ω| ≤ {w_max} [{status}]")
        if self.shield is not None and (v != 0.0 or w != 0.0):
            pv, pw = self.prev_cmd
            dt = float(self.shield["dt"])
            if not (v <= pv + float(self.shield["accel_v"]) * dt + 1e-9
                    and abs(w - pw) <= float(self.shield["accel_omega"]) * dt + 1e-9):
                self.tally.fail("rate_limit_violations", self, f"({pv}, {pw}) → ({v}, {w}) [{status}]")
        self.prev_cmd = (float(v), float(w)) if math.isfinite(v) and math.isfinite(w) else (0.0, 0.0)
        return v, w


def _scan_brief(scan: dict) -> str:
    r = np.asarray(scan["ranges"])
    return (f"{r.size} rays from {scan['angle_min']:.4g} by {scan['angle_increment']:.4g} to {scan['angle_max']:.4g}, "
            f"range [{scan['range_min']:.3g}, {scan['range_max']:.3g}], {int(np.isnan(r).sum())} NaN, "
            f"min {np.nanmin(r) if r.size and not np.all(np.isnan(r)) else math.nan:.3g}")
