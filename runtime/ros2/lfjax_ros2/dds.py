"""The nodes on Eclipse Cyclone DDS without ROS 2: the part of rclpy and tf2_ros they use, speaking ROS 2's wire.

A ROS 2 graph on `rmw_cyclonedds_cpp` is plain DDS, so a node built on this module talks to ROS 2 nodes on the
same `ROS_DOMAIN_ID`:

- topic `/leader/scan` is the DDS topic `rt/leader/scan`; a service `/leader/reset` the pair
  `rq/leader/resetRequest` / `rr/leader/resetReply` (rmw_cyclonedds' request header in front);
- message types under their ROS 2 DDS names, written as XCDR1 (`lfjax_ros2.dds_msgs`);
- QoS as ROS 2 maps it (`QoSProfile`): a depth alone is reliable, volatile, keep-last; the sensor-data profile is
  best-effort, keep-last 5; transient-local for latched state;
- `--ros-args -p name:=value` (values read as YAML scalars and flow lists, as ROS 2 does), `-r __ns:=/ns`,
  `-r __node:=name`, `-r from:=to`; `ROS_DOMAIN_ID` (default 0);
- a TF buffer fed by `/tf` and `/tf_static` that composes chains of frames;
- a single-threaded executor: a wait set over every reader, timers on the monotonic clock; callbacks run one at a
  time, as under rclpy's default executor.

`load()` returns the namespace `lfjax_ros2.ros` builds the nodes from; `Context` is one participant, for tests
and tools (`lfjax_ros2.wire`) that drive a graph from Python. Not here: parameter services, `use_sim_time`,
`--params-file`, node-specific remaps, service clients other than `call_service`.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from types import SimpleNamespace
from typing import Any

from cyclonedds.core import GuardCondition, InstanceState, ReadCondition, SampleState, ViewState, WaitSet
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from lfjax_ros2 import dds_msgs as msgs
from lfjax_ros2.dds_args import parse_ros_args, resolve_name
from lfjax_ros2.dds_qos import SERVICE_QOS, QoSProfile, dds_qos, qos_profile_sensor_data
from lfjax_ros2.dds_tf import Buffer, LookupException, TransformException, TransformListener

# ----------------------------------------------------------------------------------------------------------
# Time, parameters, logging


@dataclasses.dataclass(frozen=True)
class Stamp:
    """rclpy.time.Time as the nodes use it: nanoseconds since the epoch, `to_msg()`."""

    nanoseconds: int = 0

    def to_msg(self) -> msgs.Time:
        return msgs.Time(sec=int(self.nanoseconds // 10**9), nanosec=int(self.nanoseconds % 10**9))


class Clock:
    """The system clock (ROS 2's default, without use_sim_time)."""

    def now(self) -> Stamp:
        return Stamp(time.time_ns())


@dataclasses.dataclass
class Parameter:
    """rclpy.parameter.Parameter(name, value=...)."""

    name: str
    type_: Any = None
    value: Any = None


class Logger:
    """rclpy's logger lines on stderr: `[LEVEL] [seconds] [node]: text`."""

    def __init__(self, name: str) -> None:
        self.name = name

    def _line(self, level: str, text: str) -> None:
        print(f"[{level}] [{time.time():.6f}] [{self.name}]: {text}", file=sys.stderr, flush=True)

    def info(self, text: str, **kwargs: Any) -> None:
        self._line("INFO", text)

    def warning(self, text: str, **kwargs: Any) -> None:
        self._line("WARN", text)

    warn = warning

    def error(self, text: str, **kwargs: Any) -> None:
        self._line("ERROR", text)


# ----------------------------------------------------------------------------------------------------------
# The participant and the executor


class Context:
    """One DDS participant on a ROS domain, the wait set of its readers, its timers and the shutdown flag.
    `domain_id` None: `ROS_DOMAIN_ID`, default 0; `args`: the command line (`--ros-args`)."""

    def __init__(self, domain_id: int | None = None, args: Sequence[str] | None = None) -> None:
        self.domain_id = int(os.environ.get("ROS_DOMAIN_ID", "0") if domain_id is None else domain_id)
        self.args = parse_ros_args(args)
        self.participant = DomainParticipant(self.domain_id)
        self.waitset = WaitSet(self.participant)
        self.guard = GuardCondition(self.participant)
        self.waitset.attach(self.guard)
        self.topics: dict[str, Topic] = {}
        self.readers: list[tuple[DataReader, type, Callable[[Any], None]]] = []
        self.timers: list[Timer] = []
        self.writers: list[DataWriter] = []
        self.shutdown = False

    def topic(self, name: str, msg_type: type) -> Topic:
        if name not in self.topics:
            self.topics[name] = Topic(self.participant, name, msg_type)
        return self.topics[name]

    def writer(self, name: str, msg_type: type, qos: QoSProfile | int) -> DataWriter:
        self.writers.append(DataWriter(self.participant, self.topic(name, msg_type), dds_qos(qos)))
        return self.writers[-1]

    def reader(self, name: str, msg_type: type, qos: QoSProfile | int, callback: Callable[[Any], None]) -> DataReader:
        reader = DataReader(self.participant, self.topic(name, msg_type), dds_qos(qos))
        self.waitset.attach(ReadCondition(reader, SampleState.Any | ViewState.Any | InstanceState.Any))
        self.readers.append((reader, msg_type, callback))
        return reader

    def spin_once(self, timeout: float = 0.1) -> None:
        """Wait until a sample arrives, a timer is due or `timeout` s pass; run what is ready."""
        now = time.monotonic()
        due = min([t.next for t in self.timers if not t.cancelled], default=now + timeout)
        wait = max(0.0, min(timeout, due - now))
        if wait > 0:
            self.waitset.wait(int(wait * 1e9))
        for reader, msg_type, callback in self.readers:
            for sample in reader.take(N=64):
                if isinstance(sample, msg_type):  # not a dispose or unregister notice
                    callback(sample)
        for timer in self.timers:
            timer.fire_if_due(time.monotonic())

    def spin(self) -> None:
        while not self.shutdown:
            self.spin_once()

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while not self.shutdown and time.monotonic() < end:
            self.spin_once(min(0.02, max(0.0, end - time.monotonic())))

    def stop(self, flush: float = 0.2) -> None:
        """End `spin`; first wait up to `flush` s for reliable readers to acknowledge what was written (a node's
        last zero command)."""
        self.shutdown = True
        self.guard.set(True)
        end = time.monotonic() + flush
        for writer in self.writers:
            try:
                writer.wait_for_acks(duration(seconds=max(0.0, end - time.monotonic())))
            except Exception:  # best effort: a best-effort writer has nothing to wait for
                pass


class Timer:
    """A periodic callback on the monotonic clock; a late tick is not repeated (the next is one period on)."""

    def __init__(self, period: float, callback: Callable[[], None]) -> None:
        self.period, self.callback, self.cancelled = float(period), callback, False
        self.next = time.monotonic() + self.period

    def fire_if_due(self, now: float) -> None:
        if self.cancelled or now < self.next:
            return
        self.next += self.period
        if self.next <= now:
            self.next = now + self.period
        self.callback()

    def cancel(self) -> None:
        self.cancelled = True


class Publisher:
    def __init__(self, writer: DataWriter, topic: str) -> None:
        self.writer, self.topic_name, self.count = writer, topic, 0

    def publish(self, msg: Any) -> None:
        self.writer.write(msg)
        self.count += 1


class Node:
    """rclpy.node.Node as far as the lfjax nodes use it, on a `Context` (the process's, from `init`)."""

    def __init__(self, node_name: str, *, namespace: str | None = None, parameter_overrides: list | None = None,
                 context: Context | None = None, **kwargs: Any) -> None:
        self.context = context or _default()
        args = self.context.args
        self.name = args.node_name or node_name
        self.namespace = "/" + (args.namespace or namespace or "").strip("/")
        self.overrides = {**args.params, **{p.name: p.value for p in parameter_overrides or []}}
        self.parameters: dict[str, Any] = {}
        self.publishers: dict[str, Publisher] = {}
        self.clock, self.logger = Clock(), Logger(self.name)

    def get_name(self) -> str:
        return self.name

    def get_namespace(self) -> str:
        return self.namespace

    def resolve(self, name: str) -> str:
        return resolve_name(name, self.namespace, self.name, self.context.args.remaps)

    def declare_parameter(self, name: str, value: Any = None, descriptor: Any = None) -> Parameter:
        self.parameters[name] = self.overrides.get(name, value)
        return Parameter(name, value=self.parameters[name])

    def get_parameter(self, name: str) -> Parameter:
        return Parameter(name, value=self.parameters[name])

    def create_publisher(self, msg_type: type, topic: str, qos: QoSProfile | int) -> Publisher:
        full = self.resolve(topic)
        self.publishers[full] = Publisher(self.context.writer("rt" + full, msg_type, qos), full)
        return self.publishers[full]

    def create_subscription(self, msg_type: type, topic: str, callback: Callable[[Any], None],
                            qos: QoSProfile | int) -> DataReader:
        return self.context.reader("rt" + self.resolve(topic), msg_type, qos, callback)

    def create_service(self, srv_type: Any, name: str, callback: Callable[[Any, Any], Any]) -> DataReader:
        """A service as rmw_cyclonedds offers one: requests on `rq/<name>Request`, replies on `rr/<name>Reply`
        carrying the request's client id and sequence number."""
        full = self.resolve(name)
        replies = self.context.writer(f"rr{full}Reply", srv_type.Response, SERVICE_QOS)

        def serve(request: Any) -> None:
            response = callback(request, srv_type.Response())
            response.client_guid, response.sequence = request.client_guid, request.sequence
            replies.write(response)

        return self.context.reader(f"rq{full}Request", srv_type.Request, SERVICE_QOS, serve)

    def create_timer(self, period: float, callback: Callable[[], None]) -> Timer:
        timer = Timer(period, callback)
        self.context.timers.append(timer)
        return timer

    def get_clock(self) -> Clock:
        return self.clock

    def get_logger(self) -> Logger:
        return self.logger

    def destroy_node(self) -> None:
        for timer in self.context.timers:
            timer.cancel()


def call_service(context: Context, name: str, srv_type: Any = msgs.Trigger, request: Any = None,
                 timeout: float = 2.0) -> Any:
    """Call a service (rmw_cyclonedds' wire form) from `context` → the response, or None on timeout."""
    got: list[Any] = []
    client_guid = int.from_bytes(os.urandom(8), "little")
    context.reader(f"rr{name}Reply", srv_type.Response, SERVICE_QOS,
                   lambda r: got.append(r) if r.client_guid == client_guid else None)
    writer = context.writer(f"rq{name}Request", srv_type.Request, SERVICE_QOS)
    request = request or srv_type.Request()
    request.client_guid, request.sequence = client_guid, 1
    end = time.monotonic() + timeout
    while not writer.get_matched_subscriptions() and time.monotonic() < end:
        context.spin_once(0.02)
    writer.write(request)
    while not got and time.monotonic() < end:
        context.spin_once(0.02)
    return got[0] if got else None


# ----------------------------------------------------------------------------------------------------------
# rclpy's module functions


_CONTEXT: Context | None = None


def _default() -> Context:
    global _CONTEXT
    if _CONTEXT is None:
        _CONTEXT = Context()
    return _CONTEXT


def init(args: Sequence[str] | None = None, domain_id: int | None = None) -> Context:
    """rclpy.init: the process's participant from the command line (`sys.argv` when None); SIGTERM then ends
    `spin` as Ctrl-C does, so a node stopped by its supervisor still publishes its last zero."""
    global _CONTEXT
    _CONTEXT = Context(domain_id, sys.argv if args is None else args)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _interrupt)
    return _CONTEXT


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def spin(node: Node) -> None:
    node.context.spin()


def try_shutdown() -> None:
    if _CONTEXT is not None:
        _CONTEXT.stop()


# ----------------------------------------------------------------------------------------------------------
# The namespace lfjax_ros2.ros builds the nodes from


def load() -> SimpleNamespace:
    """What `lfjax_ros2.ros.load()` returns, on Cyclone DDS instead of rclpy."""
    rclpy = SimpleNamespace(init=init, spin=spin, try_shutdown=try_shutdown)
    tf2_ros = SimpleNamespace(Buffer=Buffer, TransformListener=TransformListener,
                              TransformException=TransformException, LookupException=LookupException)
    return SimpleNamespace(
        middleware="cyclonedds", rclpy=rclpy, Node=Node, Time=Stamp, QoSProfile=QoSProfile,
        qos_profile_sensor_data=qos_profile_sensor_data, qos_latched=QoSProfile(depth=1, transient_local=True),
        ParameterDescriptor=lambda **k: SimpleNamespace(**k),
        PoseStamped=msgs.PoseStamped, Twist=msgs.Twist, TwistStamped=msgs.TwistStamped, Odometry=msgs.Odometry,
        LaserScan=msgs.LaserScan, Bool=msgs.Bool, String=msgs.String, Trigger=msgs.Trigger, tf2_ros=tf2_ros)
