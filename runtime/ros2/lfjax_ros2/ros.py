"""The one place that chooses the middleware and imports it: rclpy (with the message and service types and
tf2_ros) when it is installed, else Cyclone DDS directly (`lfjax_ros2.dds`, ROS 2's wire without ROS 2); and
the node shell both nodes share (parameters, cmd_vel publisher, `enable` and `estop` topics, `reset` service,
`status`, TF lookups, status logs, the optional `record`ing of every message in and out as an MCAP bag).

`load()` imports everything and returns it as one namespace; the node classes are built from that namespace
(`leader.node_class(ros)`), so the tests build them on stand-in modules or on the DDS layer, and no other module
of the package imports a middleware. `LFJAX_ROS2_MIDDLEWARE` (`auto`, `rclpy`, `cyclonedds`) forces a choice.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping
from types import SimpleNamespace
from typing import Any

from lfjax_ros2.core import CONTROL_PERIOD, Decision, Sample, StatusReport, fill_pose, fill_twist, pose_of_transform, stamp_to_sec

# Parameters every node has, besides its own.
COMMON_DEFAULTS: dict[str, Any] = {
    "odom_frame": "odom",  # TF: the robot's pose is odom_frame → base_frame; odometry messages must be in odom_frame
    "base_frame": "base_link",
    "use_tf": True,  # TF first, the odometry topic when TF has no fresh transform
    "scan_frame": "",  # the LaserScan's frame_id must be this (empty: any)
    "input_timeout": 0.5,  # s: an input whose header stamp is older stops the robot
    "future_tolerance": 0.1,  # s: a message stamped further ahead of the node clock is refused
    "use_stamped": True,  # cmd_vel as geometry_msgs/TwistStamped (false: Twist)
    "start_enabled": False,  # drive only after `enable` (std_msgs/Bool true) arrives
    "warn_period": 2.0,  # s between repeated warnings of a persisting fault
    "record": "",  # an .mcap path: every message the node takes in and publishes, as a ROS 2 bag (empty: none)
}

MIDDLEWARES = ("auto", "rclpy", "cyclonedds")


def load(middleware: str | None = None) -> SimpleNamespace:
    """The middleware's namespace: rclpy's when `middleware` (default `$LFJAX_ROS2_MIDDLEWARE`, else `auto`) is
    `rclpy`, or `auto` and rclpy imports; Cyclone DDS's (`lfjax_ros2.dds`) when it is `cyclonedds`, or `auto`
    without rclpy."""
    choice = middleware or os.environ.get("LFJAX_ROS2_MIDDLEWARE") or "auto"
    if choice not in MIDDLEWARES:
        raise ValueError(f"LFJAX_ROS2_MIDDLEWARE must be one of {MIDDLEWARES}, got {choice!r}")
    if choice != "cyclonedds":
        try:
            return load_rclpy()
        except ImportError:
            if choice == "rclpy":
                raise
    try:
        from lfjax_ros2 import dds
    except ImportError as err:
        raise ImportError("neither rclpy nor cyclonedds is installed: source a ROS 2 install, or "
                          'pip install "./runtime/ros2[dds]"') from err
    return dds.load()


def load_rclpy() -> SimpleNamespace:
    """Import rclpy, the message and service types and tf2_ros (None when it is not installed)."""
    import rclpy
    from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
    from nav_msgs.msg import Odometry
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
    from rclpy.time import Time
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import Bool, String
    from std_srvs.srv import Trigger

    try:
        import tf2_ros
    except ImportError:
        tf2_ros = None
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    return SimpleNamespace(middleware="rclpy", rclpy=rclpy, Node=Node, Time=Time,
                           qos_profile_sensor_data=qos_profile_sensor_data, qos_latched=latched,
                           ParameterDescriptor=ParameterDescriptor, PoseStamped=PoseStamped, Twist=Twist,
                           TwistStamped=TwistStamped, Odometry=Odometry, LaserScan=LaserScan, Bool=Bool,
                           String=String, Trigger=Trigger, tf2_ros=tf2_ros)


class ControlNodeMixin:
    """The node shell both nodes share, on any middleware's `Node` (`base_node_class`): a subclass sets `self.core`
    (with `gate`, `reset()`, `tick()`) and its subscriptions, then calls `start()`."""

    ros_namespace: SimpleNamespace  # set by base_node_class

    def __init__(self, name: str, defaults: Mapping[str, Any], **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.ros = self.ros_namespace
        for key, value in {**COMMON_DEFAULTS, **defaults}.items():  # dynamic typing: an empty list default
            self.declare_parameter(key, value, self.ros.ParameterDescriptor(dynamic_typing=True))  # is no byte array
        self.params = {key: self.get_parameter(key).value for key in {**COMMON_DEFAULTS, **defaults}}
        self.report = StatusReport(float(self.params["warn_period"]))
        self.stamped = bool(self.params["use_stamped"])
        self.recorder = _recorder(str(self.params["record"]))
        self.cmd_pub = self.create_publisher(self.ros.TwistStamped if self.stamped else self.ros.Twist, "cmd_vel", 10)
        self.status_pub = self.create_publisher(self.ros.String, "status", self.ros.qos_latched)  # latched: late joiners see it
        self.pose_pub = None
        self.tf_buffer = self.tf_listener = None
        if self.params["use_tf"]:
            if self.ros.tf2_ros is None:
                self.get_logger().warning("tf2_ros is not installed: the pose comes from the odom topic")
            else:
                self.tf_buffer = self.ros.tf2_ros.Buffer()
                self.tf_listener = self.ros.tf2_ros.TransformListener(self.tf_buffer, self)
        self.last_decision: Decision | None = None
        self.last_status: str | None = None
        self.last_tick = -math.inf

    def start(self) -> None:
        """Subscribe `enable` and `estop`, offer `reset`, start the control timer (after the subclass built
        `core`)."""
        self.subscribe(self.ros.Bool, "enable", self.on_enable, 10)
        self.subscribe(self.ros.Bool, "estop", self.on_estop, 10)
        self.create_service(self.ros.Trigger, "reset", self.on_reset)
        self.timer = self.create_timer(CONTROL_PERIOD, self.on_timer)
        self.get_logger().info(f"started on {self.ros.middleware}, " + (
            "enabled" if self.core.gate.enabled else "disabled: publish std_msgs/Bool true on 'enable' to drive"))

    def subscribe(self, msg_type: type, topic: str, handler: Callable[[Any, float], Any], qos: Any) -> Any:
        """A subscription whose messages go to `handler(msg, now)`, recorded first when `record` is set."""
        name = self.topic_name(topic) if self.recorder is not None else topic

        def callback(msg: Any) -> None:
            now = self.now()
            if self.recorder is not None:
                self.recorder.write_message(name, msg, int(now * 1e9))
            handler(msg, now)

        return self.create_subscription(msg_type, topic, callback, qos)

    def send(self, publisher: Any, msg: Any) -> None:
        """Publish, recording the message when `record` is set."""
        if self.recorder is not None:
            self.recorder.write_message(self.topic_name(str(getattr(publisher, "topic_name", ""))), msg,
                                        int(self.now() * 1e9))
        publisher.publish(msg)

    def topic_name(self, topic: str) -> str:
        """The fully resolved name of a topic (rclpy's or the DDS layer's resolution; as given otherwise)."""
        for attr in ("resolve_topic_name", "resolve"):
            if hasattr(self, attr):
                return getattr(self, attr)(topic)
        return topic

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def sensor_qos(self) -> Any:
        """Best effort, as LiDAR and most odometry drivers publish (also matches reliable publishers)."""
        return self.ros.qos_profile_sensor_data

    def lookup(self, target: str, source: str) -> Sample | None:
        """The newest TF pose of frame `source` in `target`, or None (no TF, or no such transform)."""
        if self.tf_buffer is None:
            return None
        try:
            t = self.tf_buffer.lookup_transform(target, source, self.ros.Time())
        except self.ros.tf2_ros.TransformException:
            return None
        return Sample(pose_of_transform(t.transform), stamp_to_sec(t.header.stamp), str(t.header.frame_id))

    def own_tf(self) -> Sample | None:
        return self.lookup(str(self.params["odom_frame"]), str(self.params["base_frame"]))

    def on_enable(self, msg: Any, now: float | None = None) -> None:
        gate = self.core.gate
        if bool(msg.data) and gate.estopped:
            self.get_logger().warning("enable refused: the e-stop is latched until reset")
        elif gate.set_enabled(bool(msg.data)):
            self.get_logger().info("enabled" if msg.data else "disabled")
            if not msg.data:
                self.publish_command(0.0, 0.0)  # at once, not at the next tick

    def on_estop(self, msg: Any, now: float | None = None) -> None:
        """`estop` true: stop at once and stay stopped (disabled) until `reset`; false does not release it."""
        if bool(msg.data) and self.core.gate.emergency_stop():
            self.publish_command(0.0, 0.0)
            self.get_logger().warning("e-stop: stopped, latched until reset (then enable again)")

    def on_reset(self, request: Any, response: Any) -> Any:
        self.core.reset()
        self.publish_command(0.0, 0.0)
        response.success = True
        response.message = "reset: " + self.core.reset_summary()
        self.get_logger().info(response.message)
        return response

    def on_timer(self) -> None:
        """The 10 Hz timer: a control tick, except while scans trigger them (`tick_on: scan`) and keep coming."""
        if self.params.get("tick_on") == "scan" and self.now() - self.last_tick < 1.5 * CONTROL_PERIOD:
            return
        self.on_tick()

    def on_tick(self) -> None:
        now = self.now()
        self.last_tick = now
        try:
            decision = self.core.tick(now, self.own_tf(), self.lookup)
        except Exception as err:  # never leave the last command standing
            decision = self.core.gate.stop(f"stopped: {type(err).__name__}: {err}", warn=True)
        self.last_decision = decision
        self.publish_command(decision.v, decision.omega)
        if decision.status != self.last_status:
            self.last_status = decision.status
            status = self.ros.String()
            status.data = decision.status
            self.send(self.status_pub, status)
        pose = getattr(self.core, "pose", None)
        if self.pose_pub is not None and pose is not None:
            msg = self.ros.PoseStamped()
            msg.header.stamp = _stamp_msg(msg.header.stamp, pose.stamp)
            msg.header.frame_id = pose.frame_id or str(self.params["odom_frame"])
            fill_pose(msg.pose, pose.value)
            self.send(self.pose_pub, msg)
        line = self.report(decision, now)
        if line is not None:
            level, text = line
            (self.get_logger().warning if level == "warn" else self.get_logger().info)(text)

    def publish_command(self, v: float, omega: float) -> None:
        if self.stamped:
            msg = self.ros.TwistStamped()
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.header.frame_id = str(self.params["base_frame"])
            fill_twist(msg.twist, v, omega)
        else:
            msg = fill_twist(self.ros.Twist(), v, omega)
        self.send(self.cmd_pub, msg)

    def destroy_node(self) -> None:
        if self.recorder is not None:
            self.recorder.close()
        super().destroy_node()


def base_node_class(ros: SimpleNamespace) -> type:
    """The node shell both nodes subclass, on `ros.Node` (rclpy's, the DDS layer's or the stand-in's)."""
    return type("ControlNode", (ControlNodeMixin, ros.Node), {"ros_namespace": ros})


def _recorder(path: str) -> Any:
    """The node's bag writer (`record` parameter), or None when it is empty."""
    if not path:
        return None
    from lfjax_runtime.bag import BagWriter

    return BagWriter(path)


def _stamp_msg(stamp: Any, seconds: float) -> Any:
    """Write seconds into a builtin_interfaces/Time → it."""
    sec = math.floor(seconds)
    stamp.sec, stamp.nanosec = int(sec), min(int(round((seconds - sec) * 1e9)), 999_999_999)
    return stamp


def spin(node_class: type, args: list[str] | None = None) -> None:
    """rclpy.init, spin the node until Ctrl-C, publish zero, shut down."""
    ros = node_class.ros_namespace
    ros.rclpy.init(args=args)
    node = None
    try:
        node = node_class()
        ros.rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        if node is not None:
            try:  # best effort: after Ctrl-C the context may already be shut down
                node.publish_command(0.0, 0.0)
            except Exception:
                pass
            node.destroy_node()
        ros.rclpy.try_shutdown()
