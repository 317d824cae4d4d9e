"""A stand-in rclpy: the message, service, QoS, node, clock, timer, parameter and tf2_ros pieces the nodes use, as
plain Python under the ROS names in `sys.modules`. `tests/test_ros2.py` and the nodes' fuzz (`tests/support/`) build
the real node classes on them and drive them by hand: a subscription's callback with a message, a timer's for a
control tick, a service's for a request; then read back what was published.

    from lfjax_ros2 import standin

    with standin.install() as ros:             # ros: lfjax_ros2.ros.load() of the stand-ins
        node = leader.node_class(ros)(parameter_overrides=[standin.Parameter("policy_dir", value=...)])
        node.subscriptions["scan"].callback(standin.LaserScan(...))
        standin.Node.clock.t += 0.1            # the node clock, seconds
        node.timers[0].callback()
        node.publishers["cmd_vel"].messages[-1]
    # sys.modules as it was

`install()` returns a handle (`.ros`, `.modules`, `.uninstall()`; also a context manager); `modules()` is the
dict of fresh stand-in modules (for pytest's monkeypatch.setitem). Messages are dataclasses with the ROS
fields and defaults; builtin_interfaces/Time checks its ranges as rclpy does (sec int32, nanosec uint32).
The tf2 `Buffer` holds whatever is put in `Buffer.transforms[(target, source)]`, unchecked (real tf2 refuses
NaN and denormalised quaternions). Not a ROS implementation: no executor, no QoS matching, no time source.
Imports nothing from ROS, jax or lfjax.
"""

from __future__ import annotations

import dataclasses
import enum
import sys
from types import ModuleType, SimpleNamespace
from typing import Any

INT32 = (-(2**31), 2**31 - 1)
UINT32 = (0, 2**32 - 1)


# ----------------------------------------------------------------------------------------------------------
# Messages


@dataclasses.dataclass
class Time:  # builtin_interfaces/Time
    sec: int = 0
    nanosec: int = 0

    def __setattr__(self, name: str, value: Any) -> None:  # rclpy refuses out-of-range or non-int fields
        lo, hi = INT32 if name == "sec" else UINT32
        if not (isinstance(value, int) and not isinstance(value, bool) and lo <= value <= hi):
            raise AssertionError(f"The '{name}' field must be an integer in [{lo}, {hi}], got {value!r}")
        object.__setattr__(self, name, value)


@dataclasses.dataclass
class Header:
    stamp: Time = dataclasses.field(default_factory=Time)
    frame_id: str = ""


@dataclasses.dataclass
class Vector3:
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0


@dataclasses.dataclass
class Quaternion:
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    w: float = 1.0


@dataclasses.dataclass
class Pose:
    position: Vector3 = dataclasses.field(default_factory=Vector3)
    orientation: Quaternion = dataclasses.field(default_factory=Quaternion)


@dataclasses.dataclass
class PoseStamped:
    header: Header = dataclasses.field(default_factory=Header)
    pose: Pose = dataclasses.field(default_factory=Pose)


@dataclasses.dataclass
class PoseWithCovariance:
    pose: Pose = dataclasses.field(default_factory=Pose)


@dataclasses.dataclass
class Twist:
    linear: Vector3 = dataclasses.field(default_factory=Vector3)
    angular: Vector3 = dataclasses.field(default_factory=Vector3)


@dataclasses.dataclass
class TwistStamped:
    header: Header = dataclasses.field(default_factory=Header)
    twist: Twist = dataclasses.field(default_factory=Twist)


@dataclasses.dataclass
class TwistWithCovariance:
    twist: Twist = dataclasses.field(default_factory=Twist)


@dataclasses.dataclass
class Odometry:
    header: Header = dataclasses.field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = dataclasses.field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = dataclasses.field(default_factory=TwistWithCovariance)


@dataclasses.dataclass
class LaserScan:
    header: Header = dataclasses.field(default_factory=Header)
    angle_min: float = 0.0
    angle_max: float = 0.0
    angle_increment: float = 0.0
    range_min: float = 0.0
    range_max: float = 0.0
    ranges: Any = dataclasses.field(default_factory=list)  # rclpy: array.array('f')
    time_increment: float = 0.0  # (ROS's field order puts these two after angle_increment)
    scan_time: float = 0.0
    intensities: Any = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class Bool:
    data: bool = False


@dataclasses.dataclass
class String:
    data: str = ""


@dataclasses.dataclass
class Transform:
    translation: Vector3 = dataclasses.field(default_factory=Vector3)
    rotation: Quaternion = dataclasses.field(default_factory=Quaternion)


@dataclasses.dataclass
class TransformStamped:
    header: Header = dataclasses.field(default_factory=Header)
    child_frame_id: str = ""
    transform: Transform = dataclasses.field(default_factory=Transform)


class Trigger:  # std_srvs/Trigger
    @dataclasses.dataclass
    class Request:
        pass

    @dataclasses.dataclass
    class Response:
        success: bool = False
        message: str = ""


# ----------------------------------------------------------------------------------------------------------
# rclpy


class ReliabilityPolicy(enum.Enum):
    RELIABLE = 1
    BEST_EFFORT = 2


class DurabilityPolicy(enum.Enum):
    TRANSIENT_LOCAL = 1
    VOLATILE = 2


class QoSProfile(SimpleNamespace):  # rclpy.qos.QoSProfile(depth=..., reliability=..., durability=...)
    pass


QOS_SENSOR_DATA = SimpleNamespace(reliability=ReliabilityPolicy.BEST_EFFORT, depth=5)


class Clock:
    """The node clock: `t` seconds, set by the driver (`Node.clock.t += 0.1`)."""

    def __init__(self, t: float = 100.0) -> None:
        self.t = t

    def now(self) -> SimpleNamespace:
        ns = int(round(self.t * 1e9))
        return SimpleNamespace(nanoseconds=ns, to_msg=lambda: Time(ns // 10**9, ns % 10**9))


class Publisher:
    """Keeps what was published in `messages` (the newest `keep`, all when None)."""

    def __init__(self, msg_type: type, topic: str, qos: Any, keep: int | None = None) -> None:
        self.msg_type, self.topic, self.qos, self.messages = msg_type, topic, qos, []
        self.keep, self.count = keep, 0

    def publish(self, msg: Any) -> None:
        assert isinstance(msg, self.msg_type), (type(msg), self.msg_type)
        self.messages.append(msg)
        self.count += 1
        if self.keep is not None and len(self.messages) > 2 * self.keep:
            del self.messages[: -self.keep]


class Logger:
    def __init__(self) -> None:
        self.lines: list[tuple[str, str]] = []

    def info(self, text: str, **kwargs: Any) -> None:
        self.lines.append(("info", text))

    def warning(self, text: str, **kwargs: Any) -> None:
        self.lines.append(("warn", text))

    warn = warning

    def error(self, text: str, **kwargs: Any) -> None:
        self.lines.append(("error", text))


class Parameter:  # rclpy.parameter.Parameter(name, value=...)
    def __init__(self, name: str, type_: Any = None, value: Any = None) -> None:
        self.name, self.value = name, value


class Node:
    """rclpy.node.Node as far as the package uses it; `parameter_overrides` as in rclpy. Every node shares the
    class's `clock`; `publisher_keep` bounds the messages a publisher keeps (None: all)."""

    clock = Clock()
    publisher_keep: int | None = None

    def __init__(self, node_name: str, *, parameter_overrides: list | None = None, **kwargs: Any) -> None:
        self.name = node_name
        self.overrides = {p.name: p.value for p in parameter_overrides or []}
        self.parameters: dict[str, Any] = {}
        self.descriptors: dict[str, Any] = {}
        self.subscriptions: dict[str, SimpleNamespace] = {}
        self.publishers: dict[str, Publisher] = {}
        self.services: dict[str, SimpleNamespace] = {}
        self.timers: list[SimpleNamespace] = []
        self.logger = Logger()

    def declare_parameter(self, name: str, value: Any = None, descriptor: Any = None) -> Parameter:
        self.parameters[name] = self.overrides.get(name, value)
        self.descriptors[name] = descriptor
        return Parameter(name, value=self.parameters[name])

    def get_parameter(self, name: str) -> Parameter:
        return Parameter(name, value=self.parameters[name])

    def create_subscription(self, msg_type: type, topic: str, callback: Any, qos: Any) -> SimpleNamespace:
        self.subscriptions[topic] = SimpleNamespace(msg_type=msg_type, callback=callback, qos=qos)
        return self.subscriptions[topic]

    def create_publisher(self, msg_type: type, topic: str, qos: Any) -> Publisher:
        self.publishers[topic] = Publisher(msg_type, topic, qos, keep=Node.publisher_keep)
        return self.publishers[topic]

    def create_service(self, srv_type: type, name: str, callback: Any) -> SimpleNamespace:
        self.services[name] = SimpleNamespace(srv_type=srv_type, callback=callback)
        return self.services[name]

    def create_timer(self, period: float, callback: Any) -> SimpleNamespace:
        self.timers.append(SimpleNamespace(period=period, callback=callback))
        return self.timers[-1]

    def get_clock(self) -> Clock:
        return Node.clock

    def get_logger(self) -> Logger:
        return self.logger

    def destroy_node(self) -> None:
        pass


# ----------------------------------------------------------------------------------------------------------
# tf2_ros


class TransformException(Exception):
    pass


class LookupException(TransformException):
    pass


class Buffer:
    """tf2_ros.Buffer holding the transforms the driver sets: (target, source) → TransformStamped."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.transforms: dict[tuple[str, str], TransformStamped] = {}

    def lookup_transform(self, target: str, source: str, time: Any, *args: Any, **kwargs: Any) -> TransformStamped:
        if (target, source) not in self.transforms:
            raise LookupException(f'"{source}" passed to lookupTransform argument source_frame does not exist')
        return self.transforms[(target, source)]


class TransformListener:
    def __init__(self, buffer: Buffer, node: Any, *args: Any, **kwargs: Any) -> None:
        self.buffer, self.node = buffer, node


# ----------------------------------------------------------------------------------------------------------
# Installing


def _module(name: str, **attrs: Any) -> ModuleType:
    mod = ModuleType(name)
    for k, v in attrs.items():
        setattr(mod, k, v)
    return mod


def modules() -> dict[str, ModuleType]:
    """Fresh stand-in modules, name → module, for everything `lfjax_ros2.ros.load()` imports."""
    mods = {
        "rclpy": _module("rclpy", init=lambda args=None: None, spin=lambda node: None, try_shutdown=lambda: None),
        "rclpy.node": _module("rclpy.node", Node=Node),
        "rclpy.qos": _module("rclpy.qos", qos_profile_sensor_data=QOS_SENSOR_DATA, ReliabilityPolicy=ReliabilityPolicy,
                             DurabilityPolicy=DurabilityPolicy, QoSProfile=QoSProfile),
        "rclpy.time": _module("rclpy.time", Time=lambda *a, **k: SimpleNamespace(nanoseconds=0)),
        "rclpy.parameter": _module("rclpy.parameter", Parameter=Parameter),
        "rcl_interfaces": _module("rcl_interfaces"),
        "rcl_interfaces.msg": _module("rcl_interfaces.msg", ParameterDescriptor=lambda **k: SimpleNamespace(**k)),
        "builtin_interfaces": _module("builtin_interfaces"),
        "builtin_interfaces.msg": _module("builtin_interfaces.msg", Time=Time),
        "geometry_msgs": _module("geometry_msgs"),
        "geometry_msgs.msg": _module("geometry_msgs.msg", PoseStamped=PoseStamped, Twist=Twist,
                                     TwistStamped=TwistStamped, TransformStamped=TransformStamped, Pose=Pose,
                                     Quaternion=Quaternion, Vector3=Vector3),
        "nav_msgs": _module("nav_msgs"),
        "nav_msgs.msg": _module("nav_msgs.msg", Odometry=Odometry),
        "sensor_msgs": _module("sensor_msgs"),
        "sensor_msgs.msg": _module("sensor_msgs.msg", LaserScan=LaserScan),
        "std_msgs": _module("std_msgs"),
        "std_msgs.msg": _module("std_msgs.msg", Bool=Bool, String=String, Header=Header),
        "std_srvs": _module("std_srvs"),
        "std_srvs.srv": _module("std_srvs.srv", Trigger=Trigger),
        "tf2_ros": _module("tf2_ros", Buffer=Buffer, TransformListener=TransformListener,
                           TransformException=TransformException, LookupException=LookupException),
    }
    for name in list(mods):  # a package's submodules as its attributes, as the import system sets them
        parent, _, child = name.rpartition(".")
        if parent:
            setattr(mods[parent], child, mods[name])
    return mods


def reset_clock(t: float = 100.0) -> Clock:
    """A fresh node clock at `t` seconds (every node shares it) → the clock."""
    Node.clock = Clock(t)
    return Node.clock


class Installed:
    """The stand-ins in sys.modules: `ros` (lfjax_ros2.ros.load() of them), `modules`; `uninstall()` (or leaving
    the `with` block) puts back whatever sys.modules held under those names before."""

    def __init__(self, mods: dict[str, ModuleType], saved: dict[str, ModuleType | None]) -> None:
        self.modules, self._saved = mods, saved
        from lfjax_ros2 import ros as adapter

        self.ros = adapter.load()

    def uninstall(self) -> None:
        for name, previous in self._saved.items():
            if previous is None:
                sys.modules.pop(name, None)
            else:
                sys.modules[name] = previous
        self._saved = {}

    def __enter__(self) -> SimpleNamespace:
        return self.ros

    def __exit__(self, *exc: Any) -> None:
        self.uninstall()


def install(clock_t: float = 100.0) -> Installed:
    """Put fresh stand-in modules in sys.modules and the node clock at `clock_t` → the handle."""
    mods = modules()
    saved = {name: sys.modules.get(name) for name in mods}
    sys.modules.update(mods)
    reset_clock(clock_t)
    try:
        return Installed(mods, saved)
    except BaseException:
        for name, previous in saved.items():
            sys.modules.pop(name, None) if previous is None else sys.modules.__setitem__(name, previous)
        raise
