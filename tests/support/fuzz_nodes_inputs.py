"""The inputs of the ROS 2 nodes' fuzz (`tests/support/fuzz_nodes.py`, whose docstring says what is generated
and checked): the checks' names, the parameters and fault kinds drawn, an episode's node (`Spec`), and the
generator of its events (descriptions of messages, ticks, enable toggles, resets, TF changes and clock
jumps; `fuzz_nodes_episode.Episode` turns them into messages against its world)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from typing import Any

import numpy as np
from lfjax_ros2.follower import follower_defaults
from lfjax_ros2.leader import LEADER_OMEGA_MAX, LEADER_V_MAX, leader_defaults
from lfjax_ros2.ros import COMMON_DEFAULTS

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
