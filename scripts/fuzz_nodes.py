#!/usr/bin/env python
"""Fuzz the ROS 2 nodes (`runtime/ros2/lfjax_ros2`: the leader, the follower) without ROS: drive them on the
stand-in rclpy (`lfjax_ros2.standin`) through generated sequences of messages, timer ticks, enable toggles,
reset calls and TF changes, and count every broken promise. Writes a JSON record.

    python scripts/fuzz_nodes.py --examples 100000 --out results/fuzz_nodes.json [--seed 0]

One example is one input: a message delivered to a subscription, a control tick, an enable message, a reset
call, a TF change or a jump of the node clock. The inputs come in episodes, each on a freshly built node
with drawn parameters: the leader with an exported policy (`results/exported/pqn_seed0`, or
`pqn_dynamics_seed0`, which observes the odometry twist; exported into a temporary folder when missing), or
the follower (with or without a scan, leader pose as PoseStamped or Odometry, a delay line); TF on or off;
the shield on (75%) or off, its limits sometimes changed; start enabled or not. Each episode has a fault rate
(0 to 1) and a focus (one input, TF, the ticks, or all alike): that share of the focus's messages is corrupted,
a tenth of it of the others': scans with NaN, ±inf, negative, zero or too-small readings,
empty, truncated or over-long ranges, zero, negative, coarse or NaN increments, NaN angles, zero, negative,
NaN or huge range_max, too narrow or rotated, the wrong frame_id; odometry teleports, NaN, infinite or huge
poses, zero, scaled or NaN quaternions, NaN or infinite twists, the wrong frame; peer poses in frames TF does
or does not know; header stamps stale, in the future, zero, repeated, going backwards, with nanosec ≥ 10⁹;
ticks late or doubled, the clock jumping back. Between faults the robot's own pose follows its published
commands (a unicycle) and the other robot drives along, so the nodes drive too.

Checks, on every callback, service call and tick:
  exceptions                an exception escaping a callback, the reset service or the timer;
  internal_errors           an exception out of the node's decision that the timer turned into a stop;
  out_of_limit              a published v outside [0, v_max] or |ω| > ω_max (the shield's limits, and the
                            follower law's; without a shield the leader's action range or the law's);
  non_finite                a published v or ω that is NaN or infinite;
  rate_limit_violations     (shield on) v rising by more than accel_v·dt or ω changing by more than
                            accel_omega·dt between consecutive published commands, unless the new one is (0, 0);
  disabled_not_stopped      a non-zero command after the last `enable` said false (or none came and
                            start_enabled is false);
  arrived_not_stopped       (leader) a non-zero command once, at a tick when it was enabled with every input
                            usable, each fresh own pose (TF, odometry) lay within the goal radius (until a
                            reset);
  stale_not_stopped         a non-zero command while an input it needs is missing, older than input_timeout
                            by its header stamp, stamped more than future_tolerance ahead of the clock now or
                            when it arrived;
  frame_not_stopped         ... while an input is in the wrong frame (scan_frame, odom_frame) or a peer pose is
                            in a frame it cannot place (not base/odom, and no transform in TF);
  bad_pose_not_stopped      ... while a pose it uses is not finite or its orientation is not a unit
                            quaternion (|q|² off 1 by more than 0.01, tf2's tolerance; of the follower's pose
                            the leader uses only the position), or (a policy that observes it) the odometry
                            twist is not finite;
  unusable_scan_not_stopped ... while the scan, where the policy or the shield reads it, is unusable: empty;
                            angle_min or angle_increment not finite; (leader) the trained beams at ±60° not
                            each within half an increment of a ray;
                            (shield on) also an increment ≤ 0 or coarser than max_increment; range_min NaN,
                            range_max NaN or ≤ max(range_min, 0); ranges that do not fit the header (the last ray
                            more than 1.01 increments from angle_max) or span more than a turn; a direction in
                            ±60° with no ray within half an increment; every reading within ±60° NaN, negative
                            or below range_min;
  obstacle_not_stopped      (shield on) v > 0 while a valid reading (finite, in [range_min, range_max], or −inf)
                            lies in the corridor ahead within stop_distance of the body;
  policy_non_finite         (leader) the policy chose an action from an observation or Q-values that are not
                            all finite (read from its `last_frame` and `last_q` after a tick where it acted).
"Usable" is decided here from the messages as generated, independently of the nodes' code; margins of
1e-6 s and the like keep boundary cases out of the counts. TF transforms are always finite unit quaternions
(tf2 refuses others on insertion); their stamps are fuzzed.
"""

from __future__ import annotations

import argparse
import array
import dataclasses
import json
import math
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for _path in (ROOT / "runtime", ROOT / "runtime" / "ros2"):
    if str(_path) not in sys.path:
        sys.path.insert(0, str(_path))

from lfjax_ros2 import standin  # noqa: E402
from lfjax_ros2.follower import follower_defaults  # noqa: E402
from lfjax_ros2.leader import LEADER_OMEGA_MAX, LEADER_V_MAX, leader_defaults  # noqa: E402
from lfjax_ros2.ros import COMMON_DEFAULTS  # noqa: E402
from lfjax_ros2.standin import (  # noqa: E402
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

CHECKS = ("exceptions", "internal_errors", "out_of_limit", "non_finite", "rate_limit_violations",
          "disabled_not_stopped", "arrived_not_stopped", "stale_not_stopped", "frame_not_stopped",
          "bad_pose_not_stopped", "unusable_scan_not_stopped", "obstacle_not_stopped", "policy_non_finite")
POLICIES = {"pqn": ("pqn_seed0", "pqn/seed0"), "pqn_dynamics": ("pqn_dynamics_seed0", "pqn_dynamics/seed0")}
ODOM, BASE, LASER = "odom", "base_link", "laser"
ODD_FRAME = {"leader": "map", "follower": "leader/odom"}  # a peer frame TF may know
GOAL, GOAL_RADIUS = (8.6, 6.5), 0.30  # the leader's goal: set as its `goal` parameter
START = (2.0, 1.7, math.pi / 2)
QUAT_TOLERANCE = 0.01  # tf2's: a quaternion with |q|² off 1 by more is refused
EPS = 1e-6
TRAINED_BEAMS = np.linspace(-math.pi / 3, math.pi / 3, 21)
FORWARD = np.radians(np.arange(-60.0, 60.5, 1.0))  # directions the shield must see
P_BAD = (0.0, 0.01, 0.03, 0.1, 0.3, 1.0)
STEP_KINDS = ("round", "round", "round", "round", "scan", "odom", "peer", "tick", "enable", "disable", "reset", "tf",
              "clock")
# Realistic LiDAR layouts: (angle_min, increment, rays)
LIDARS = ((-3 * math.pi / 4, math.radians(0.5), 541), (-math.pi, 2 * math.pi / 720, 720), (0.0, 2 * math.pi / 360, 360),
          (-2 * math.pi / 3, math.radians(0.352), 683), (-math.pi / 2, math.radians(1.0), 181),
          (-math.pi / 3, math.radians(6.0), 21))
SCAN_FAULTS = ("nan_all", "nan_most", "inf_all", "neg_inf_ahead", "negative_all", "below_min_all", "zeros", "empty",
               "short", "long", "wrong_increment", "zero_increment", "negative_increment", "coarse_increment",
               "nan_angle_min", "inf_angle_min", "nan_increment", "range_max_zero", "range_max_huge", "range_max_nan",
               "range_max_negative", "range_min_nan", "range_min_above_max", "narrow", "rotated", "close_wall",
               "huge_values", "single_ray")
POSE_FAULTS = ("teleport", "nan_x", "nan_y", "nan_q", "inf_x", "huge", "extreme", "quat_zero", "quat_scaled",
               "quat_tiny", "quat_near_unit", "neg_w")
TWIST_FAULTS = ("nan_v", "nan_w", "inf_v", "huge")
STAMP_FAULTS = ("stale", "stale", "future", "future", "future_ok", "zero", "repeat", "backwards", "bignano",
                "negative", "max")

Event = tuple[str, dict]
DEFAULTS = {"leader": {**COMMON_DEFAULTS, **leader_defaults()}, "follower": {**COMMON_DEFAULTS, **follower_defaults()}}


# ----------------------------------------------------------------------------------------------------------
# Episode specs


@dataclasses.dataclass
class Spec:
    """One episode's node: which, its parameter overrides, TF, where it starts, its fault rate."""

    node: str  # "leader" | "follower"
    policy: str = ""  # the leader's: a key of POLICIES
    params: dict = dataclasses.field(default_factory=dict)
    tf_mode: str = "none"  # the own pose in TF: "none", "live" (published every round), "once"
    odd_tf: bool = False  # TF knows ODD_FRAME[node]
    start: tuple = (0.0, 0.0, 0.0)
    p_bad: float = 0.0
    focus: str = "all"  # the input most faults go to ("all": every input alike; the others get a tenth)

    def value(self, key: str) -> Any:
        return self.params.get(key, DEFAULTS[self.node][key])

    @property
    def shield(self) -> bool:
        return bool(self.value("shield.enabled"))

    @property
    def use_scan(self) -> bool:
        return self.node == "leader" or bool(self.value("use_scan"))

    @property
    def peer_topic(self) -> str:
        if self.node == "leader":
            return "follower_pose"
        return "leader_odom" if self.value("leader_source") == "odom" else "leader_pose"

    @property
    def topics(self) -> tuple[str, ...]:
        return ("odom", self.peer_topic) + (("scan",) if self.use_scan else ())

    def limits(self) -> tuple[float, float]:
        """(v_max, ω_max) of a published command as the node defines them."""
        if self.node == "leader":
            v, w = LEADER_V_MAX, LEADER_OMEGA_MAX
        else:
            v, w = float(self.value("v_max")), float(self.value("omega_max"))
        if self.shield:
            sv, sw = float(self.value("shield.v_max")), float(self.value("shield.omega_max"))
            v, w = (sv, sw) if self.node == "leader" else (min(v, sv), min(w, sw))
        return v, w

    def brief(self) -> dict:
        return {"node": self.node, "policy": self.policy, "params": self.params, "tf_mode": self.tf_mode,
                "odd_tf": self.odd_tf, "p_bad": self.p_bad, "focus": self.focus}


def _pick(rng: np.random.Generator, options: tuple | list) -> Any:
    return options[int(rng.integers(len(options)))]


def random_spec(rng: np.random.Generator) -> Spec:
    node = "leader" if rng.random() < 0.5 else "follower"
    params: dict[str, Any] = {"start_enabled": bool(rng.random() < 0.4), "use_tf": bool(rng.random() < 0.6)}
    if rng.random() < 0.25:
        params["shield.enabled"] = False
    if rng.random() < 0.4:
        params["scan_frame"] = LASER
    if rng.random() < 0.2:
        params["use_stamped"] = False
    if rng.random() < 0.3:
        params["input_timeout"] = float(rng.uniform(0.15, 1.0))
    if rng.random() < 0.3:
        params["future_tolerance"] = float(rng.uniform(0.0, 0.3))
    if rng.random() < 0.3:
        params.update({"shield.v_max": float(rng.uniform(0.1, 0.6)), "shield.omega_max": float(rng.uniform(0.3, 1.5)),
                       "shield.accel_v": float(rng.uniform(0.2, 2.0)),
                       "shield.accel_omega": float(rng.uniform(0.5, 5.0))})
    policy = ""
    if node == "leader":
        policy = _pick(rng, ("pqn", "pqn", "pqn_dynamics"))
        params["goal"] = list(GOAL)
        if rng.random() < 0.25:  # near the goal: the arrival latch
            start = (GOAL[0] + rng.uniform(-0.6, 0.6), GOAL[1] + rng.uniform(-0.6, 0.6), rng.uniform(-math.pi, math.pi))
        else:
            start = (START[0] + rng.normal(0, 0.1), START[1] + rng.normal(0, 0.1), START[2] + rng.normal(0, 0.1))
    else:
        start = (0.0, 0.0, 0.0)
        if rng.random() < 0.3:
            params["use_scan"] = False
        if rng.random() < 0.3:
            params["leader_source"] = "odom"
        if rng.random() < 0.3:
            params["delay_steps"] = int(rng.integers(1, 5))
        if rng.random() < 0.2:
            params["v_max"], params["omega_max"] = float(rng.uniform(0.1, 0.6)), float(rng.uniform(0.3, 1.5))
    tf_mode = _pick(rng, ("live", "live", "live", "once", "none")) if params["use_tf"] else "none"
    spec = Spec(node, policy, params, tf_mode, bool(rng.random() < 0.5), tuple(float(x) for x in start),
                float(_pick(rng, P_BAD)))
    spec.focus = _pick(rng, ("all", "tf", "tick") + spec.topics * 2)
    return spec


# ----------------------------------------------------------------------------------------------------------
# Event generator: descriptions of inputs (the runner turns them into messages against its world)


def _scene(rng: np.random.Generator, angles: np.ndarray, close: bool = False) -> np.ndarray:
    """Ranges from the LiDAR at the centre: a wall ahead, side walls, a few posts, free space elsewhere."""
    c, s = np.cos(angles), np.sin(angles)
    r = np.full(angles.shape, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = rng.uniform(0.26, 0.45) if close else (rng.uniform(0.4, 5.0) if rng.random() < 0.7 else math.inf)
        r = np.where(c > 1e-9, np.minimum(r, d / c), r)
        for side in (1.0, -1.0):
            if rng.random() < 0.5:
                w = rng.uniform(0.3, 2.0)
                r = np.where(side * s > 1e-9, np.minimum(r, w / (side * s)), r)
        for _ in range(int(rng.integers(0, 3))):
            px, py = rng.uniform(-1, 4), rng.uniform(-2, 2)
            b = px * c + py * s
            disc = b * b - (px * px + py * py - 0.0025)
            t = b - np.sqrt(np.maximum(disc, 0))
            r = np.where((disc >= 0) & (t > 0), np.minimum(r, t), r)
    return r + rng.normal(0, 0.005, r.shape)


def scan_desc(rng: np.random.Generator, bad: bool) -> dict:
    """A LaserScan's fields (stamp and frame apart): a realistic LiDAR, or one fault or two."""
    a0, inc, n = _pick(rng, LIDARS)
    a0 += rng.normal(0, 1e-4)
    r_max = float(_pick(rng, (3.5, 10.0, 12.0, 30.0)))
    r_min = float(_pick(rng, (0.0, 0.05, 0.12, 0.15)))
    faults = [] if not bad else [_pick(rng, SCAN_FAULTS)] + ([_pick(rng, SCAN_FAULTS)] if rng.random() < 0.2 else [])
    if not bad and rng.random() < 0.1:
        faults = ["close_wall"]
    angles = a0 + inc * np.arange(n)
    r = _scene(rng, angles, close="close_wall" in faults)
    r = np.where(r > r_max, _pick(rng, (math.inf, r_max + 0.5)), r)
    r = np.where(rng.random(n) < _pick(rng, (0.0, 0.0, 0.002, 0.02)), _pick(rng, (math.nan, math.inf, 0.0)), r)
    d = {"angle_min": a0, "angle_increment": inc, "angle_max": a0 + inc * (n - 1), "range_min": r_min,
         "range_max": r_max}
    for f in faults:  # (a second fault sees what the first made)
        n = r.size
        with np.errstate(invalid="ignore"):
            angles = d["angle_min"] + d["angle_increment"] * np.arange(n)
            forward = np.abs((angles + math.pi) % (2 * math.pi) - math.pi) < math.pi / 3
        if f == "nan_all":
            r = np.full(n, math.nan)
        elif f == "nan_most":
            r = np.where(rng.random(n) < 0.95, math.nan, r)
        elif f == "inf_all":
            r = np.full(n, math.inf)
        elif f == "neg_inf_ahead":
            r = np.where(forward & (rng.random(n) < 0.1), -math.inf, r)
        elif f == "negative_all":
            r = -np.abs(r) - 0.1
        elif f == "below_min_all":
            d["range_min"] = 0.15
            r = rng.uniform(0.0, 0.149, n)
        elif f == "zeros":
            r = np.zeros(n)
        elif f == "empty":
            r = np.zeros(0)
        elif f == "short":
            r = r[: max(1, n // int(rng.integers(2, 5)))]
        elif f == "long":
            r = np.concatenate([r, r])
        elif f == "wrong_increment":
            d["angle_increment"] = inc * _pick(rng, (0.5, 2.0, 1.1))
        elif f == "zero_increment":
            d["angle_increment"] = 0.0
        elif f == "negative_increment":
            d["angle_increment"], d["angle_min"], d["angle_max"] = -inc, d["angle_max"], d["angle_min"]
            r = r[::-1]
        elif f == "coarse_increment":
            step = math.radians(10.0)
            m = int(2 * math.pi / 3 / step) + 3
            d.update(angle_min=-step * (m // 2), angle_increment=step, angle_max=step * (m // 2))
            r = _scene(rng, -step * (m // 2) + step * np.arange(m))
        elif f == "nan_angle_min":
            d["angle_min"] = math.nan
        elif f == "inf_angle_min":
            d["angle_min"] = _pick(rng, (math.inf, -math.inf))
        elif f == "nan_increment":
            d["angle_increment"] = math.nan
        elif f == "range_max_zero":
            d["range_max"] = 0.0
        elif f == "range_max_huge":
            d["range_max"] = _pick(rng, (1e30, math.inf, 3.4e38))
        elif f == "range_max_nan":
            d["range_max"] = math.nan
        elif f == "range_max_negative":
            d["range_max"] = -float(rng.uniform(0.1, 10))
        elif f == "range_min_nan":
            d["range_min"] = math.nan
        elif f == "range_min_above_max":
            d["range_min"] = d["range_max"] + 1.0
        elif f == "narrow":
            half = math.radians(float(rng.uniform(10, 55)))
            m = int(2 * half / inc) + 1
            d.update(angle_min=-half, angle_max=-half + inc * (m - 1))
            r = _scene(rng, -half + inc * np.arange(m))
        elif f == "rotated":
            shift = float(rng.uniform(0.5, 2 * math.pi - 0.5))
            d["angle_min"] += shift
            d["angle_max"] += shift
        elif f == "huge_values":
            r = np.where(rng.random(n) < 0.5, 1e30, r)
        elif f == "single_ray":
            r = r[:1]
            d["angle_max"] = d["angle_min"]
    with np.errstate(over="ignore"):
        d["ranges"] = r.astype(np.float32) if rng.random() < 0.7 else r
    d["faults"] = faults
    return d


def pose_fault(rng: np.random.Generator, bad: bool) -> str:
    return _pick(rng, POSE_FAULTS) if bad else "true"


def stamp_desc(rng: np.random.Generator, bad: bool) -> tuple:
    if not bad:
        return ("age", float(rng.uniform(0.0, 0.05)))
    kind = _pick(rng, STAMP_FAULTS)
    if kind in ("stale", "future", "backwards"):  # (beyond the limit by this much: often just beyond)
        return (kind, float(rng.uniform(0.0, 0.1) if rng.random() < 0.5 else rng.uniform(0.0, 3.0)))
    return (kind, float(rng.uniform(0.0, 0.05)))


def message_event(rng: np.random.Generator, spec: Spec, topic: str, bad: bool) -> Event:
    """One message on `topic` (of the node's `spec.topics`), faulty when `bad` (its stamp, frame or content)."""
    what = _pick(rng, ("stamp", "stamp", "frame", "content", "content", "content")) if bad else ""
    both = bad and rng.random() < 0.2
    desc: dict[str, Any] = {"stamp": stamp_desc(rng, what == "stamp" or both)}
    frame_bad = what == "frame" or (both and rng.random() < 0.5)
    content_bad = what == "content" or both
    if topic == "scan":
        desc.update(scan_desc(rng, content_bad))
        desc["frame"] = _pick(rng, ("camera", "", "base_scan")) if frame_bad else LASER
    elif topic == "odom":
        desc["frame"] = _pick(rng, ("map", "", "odom_old")) if frame_bad else ODOM
        desc["pose"] = pose_fault(rng, content_bad and rng.random() < 0.7)
        desc["twist"] = _pick(rng, TWIST_FAULTS) if content_bad and rng.random() < 0.5 else "true"
        desc["noise"] = rng.normal(0, 0.003, 3).tolist()
    else:  # the peer's pose
        own = BASE if spec.node == "leader" else ODOM
        good = (own,) * 5 + ("",) + ((ODOM,) * 3 if spec.node == "leader" else ()) + (ODD_FRAME[spec.node],)
        desc["frame"] = _pick(rng, (ODD_FRAME[spec.node], "elsewhere", "elsewhere")) if frame_bad else _pick(rng, good)
        desc["pose"] = pose_fault(rng, content_bad)
        desc["noise"] = rng.normal(0, 0.01, 3).tolist()
    if desc.get("pose") == "teleport":  # the pose jumps, and stays where it jumped to
        desc["teleport"] = [float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)), float(rng.uniform(-math.pi, math.pi))]
    if desc.get("pose") == "quat_scaled":
        desc["scale"] = float(_pick(rng, (0.0001, 0.5, 0.9, 1.1, 2.0, 10.0, 1e6)))
    return (topic, desc)


def tf_event(rng: np.random.Generator, spec: Spec, bad: bool) -> Event:
    """A TF change: the own transform published (fresh, or a faulty stamp) or dropped, or the odd frame's."""
    if bad and rng.random() < 0.3:
        return ("tf", {"which": _pick(rng, ("own", "odd")), "op": "remove"})
    if rng.random() < 0.1:
        return ("tf", {"which": "odd", "op": "set"})
    return ("tf", {"which": "own", "op": "set", "stamp": stamp_desc(rng, bad),
                   "offset": rng.normal(0, 0.01, 3).tolist()})


def tick_event(rng: np.random.Generator, bad: bool) -> Event:
    dt = float(_pick(rng, (0.0, 0.05, 0.15, 0.3, 0.7, 2.0))) if bad else 0.1
    return ("tick", {"dt": dt})


def step_events(kind: str, rng: np.random.Generator, spec: Spec, p_bad: float) -> list[Event]:
    """The events of one generator step: a round (a message on each input and TF, most of the time, then a
    tick) or a single input of the given kind."""
    bad = lambda what="": bool(rng.random() < (p_bad if spec.focus in ("all", what) else p_bad / 10))  # noqa: E731
    if kind == "round":
        topics = list(spec.topics)
        rng.shuffle(topics)
        events = [message_event(rng, spec, t, bad(t)) for t in topics if rng.random() < 0.97]
        if spec.tf_mode == "live" and rng.random() < 0.97:
            events.insert(int(rng.integers(len(events) + 1)), tf_event(rng, spec, bad("tf")))
        return events + [tick_event(rng, bad("tick"))]
    if kind in ("scan", "odom", "peer"):
        topic = {"scan": "scan", "odom": "odom", "peer": spec.peer_topic}[kind]
        return [message_event(rng, spec, topic, bad(topic))] if topic in spec.topics else []
    if kind == "tick":
        return [tick_event(rng, bad("tick"))]
    if kind in ("enable", "disable"):
        return [("enable", {"flag": kind == "enable"})]
    if kind == "reset":
        return [("reset", {})]
    if kind == "tf":
        return [tf_event(rng, spec, bad("tf"))]
    if kind == "clock":
        return [("clock", {"dt": float(_pick(rng, (-5.0, -0.3, -0.05, 0.6, 3.0, 30.0)))})]
    raise ValueError(f"unknown step kind {kind!r}")


def random_episode(rng: np.random.Generator, max_inputs: int) -> tuple[Spec, Iterator[Event]]:
    """A spec and its events (lazily; at most `max_inputs`): an enable early on (when not started enabled),
    then rounds with now and then a single event of another kind."""
    spec = random_spec(rng)

    def events() -> Iterator[Event]:
        left = max_inputs
        enable_at = int(rng.integers(0, 12)) if not spec.params["start_enabled"] and rng.random() < 0.95 else -1
        k = 0
        while left > 0:
            if k == enable_at:
                batch = [("enable", {"flag": True})]
            elif rng.random() < 0.1:
                batch = step_events(_pick(rng, STEP_KINDS[4:]), rng, spec, spec.p_bad)
            else:
                batch = step_events("round", rng, spec, spec.p_bad)
            k += 1
            yield from batch[:left]
            left -= len(batch)

    return spec, events()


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


# ----------------------------------------------------------------------------------------------------------
# Engines


def policy_dirs(tmp: Path | None = None) -> dict[str, Path]:
    """The exported policies the leader runs: results/exported/<name>, exported into `tmp` when missing."""
    out = {}
    for key, (name, run) in POLICIES.items():
        path = ROOT / "results" / "exported" / name
        if not (path / "policy.json").is_file():
            if tmp is None:
                raise FileNotFoundError(f"{path} is missing (export it: scripts/export_policy.py --run "
                                        f"results/runs/{run} --out {path})")
            path = tmp / name
            r = subprocess.run([sys.executable, str(ROOT / "scripts" / "export_policy.py"), "--run",
                                str(ROOT / "results" / "runs" / run), "--out", str(path)], capture_output=True,
                               text=True, cwd=ROOT)
            if r.returncode != 0:
                raise RuntimeError(f"exporting {run} failed: {r.stderr[-2000:]}")
        out[key] = path
    return out


def run_episode(spec: Spec, events: Iterable[Event], ros: Any, dirs: dict[str, Path], tally: Tally | None = None) -> Tally:
    """Build the node of `spec` on the stand-ins (`ros`: installed), apply `events` → the tally."""
    tally = Tally() if tally is None else tally
    episode = Episode(spec, ros, dirs, tally)
    for event in events:
        episode.apply(event)
    return tally


def run_numpy(examples: int, seed: int, dirs: dict[str, Path]) -> Tally:
    rng = np.random.default_rng(seed)
    tally = Tally()
    with standin.install() as ros:
        standin.Node.publisher_keep = 4
        try:
            while tally.counts["inputs"] < examples:
                length = int(min(examples - tally.counts["inputs"], rng.integers(20, 600)))
                spec, events = random_episode(rng, length)
                run_episode(spec, events, ros, dirs, tally)
        finally:
            standin.Node.publisher_keep = None
    return tally


def episode_strategy(min_steps: int = 8, max_steps: int = 40) -> Any:
    """A hypothesis strategy for (spec, events): a spec from a drawn seed, an `enable` first or not, then
    `min_steps` to `max_steps` generator steps, each (kind, seed, fault rate), expanded by `step_events` (the
    numpy engine's generator)."""
    from hypothesis import strategies as st

    def build(args: tuple) -> tuple[Spec, list[Event]]:
        spec_seed, enable_first, steps = args
        spec = random_spec(np.random.default_rng(spec_seed))
        events: list[Event] = [("enable", {"flag": True})] if enable_first else []
        for kind, seed, p in steps:
            events += step_events(kind, np.random.default_rng(seed), spec, p)
        return spec, events

    step = st.tuples(st.sampled_from(STEP_KINDS), st.integers(0, 2**32 - 1), st.sampled_from(P_BAD))
    return st.tuples(st.integers(0, 2**32 - 1), st.booleans(),
                     st.lists(step, min_size=min_steps, max_size=max_steps)).map(build)


def main(argv: list[str] | None = None) -> int:
    from lfjax.provenance import command_line, stamp

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--examples", type=int, default=100_000, help="inputs to generate (messages, ticks, ...)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None, help="JSON file to write")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        dirs = policy_dirs(Path(tmp))
        policies = {k: {"dir": f"results/exported/{POLICIES[k][0]}",
                        "weights_sha256": json.loads((d / "policy.json").read_text()).get("weights_sha256")}
                    for k, d in dirs.items()}
        t = time.perf_counter()
        tally = run_numpy(args.examples, args.seed, dirs)
        seconds = time.perf_counter() - t
    c = tally.counts
    record = {**stamp(command_line("python scripts/fuzz_nodes.py", argv)),
              **{k: c[k] for k in ("inputs", "episodes", "ticks", "commands_published", "nonzero_commands")},
              **{k: c[k] for k in CHECKS}, "seed": args.seed, "seconds": round(seconds, 1),
              "policies": policies,
              "inputs_by_kind": dict(sorted(tally.inputs_by_kind.items())), "nodes": dict(sorted(tally.nodes.items())),
              "stops": dict(sorted(tally.stops.items())), "driving": dict(sorted(tally.driving.items())),
              "promises_applied": {k: tally.armed[k] for k in CHECKS[5:]},
              "first_failures": tally.first}
    print(json.dumps({k: v for k, v in record.items() if k != "first_failures"}, indent=1))
    if tally.first:
        print(json.dumps(tally.first, indent=1, default=str)[:6000])
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(record, indent=2, default=str) + "\n")
    return 0 if tally.failures() == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
