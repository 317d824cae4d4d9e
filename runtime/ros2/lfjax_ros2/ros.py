"""The one place that imports ROS: rclpy, the message and service types, tf2_ros; and the node shell both
nodes share (parameters, cmd_vel publisher, `enable` topic, `reset` service, TF lookups, status logs).

`load()` imports everything and returns it as one namespace; the node classes are built from that namespace
(`leader.node_class(ros)`), so the tests build them on stand-in modules and no other module of the package
imports ROS.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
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
}


def load() -> SimpleNamespace:
    """Import rclpy, the message and service types and tf2_ros (None when it is not installed)."""
    import rclpy
    from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
    from nav_msgs.msg import Odometry
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.node import Node
    from rclpy.qos import qos_profile_sensor_data
    from rclpy.time import Time
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import Bool
    from std_srvs.srv import Trigger

    try:
        import tf2_ros
    except ImportError:
        tf2_ros = None
    return SimpleNamespace(rclpy=rclpy, Node=Node, Time=Time, qos_profile_sensor_data=qos_profile_sensor_data,
                           ParameterDescriptor=ParameterDescriptor, PoseStamped=PoseStamped, Twist=Twist,
                           TwistStamped=TwistStamped, Odometry=Odometry, LaserScan=LaserScan, Bool=Bool,
                           Trigger=Trigger, tf2_ros=tf2_ros)


def base_node_class(ros: SimpleNamespace) -> type:
    """The node shell both nodes subclass: a subclass sets `self.core` (with `gate`, `reset()`, `tick()`) and
    its subscriptions, then calls `start()`."""

    class ControlNode(ros.Node):
        ros_namespace = ros

        def __init__(self, name: str, defaults: Mapping[str, Any], **kwargs: Any) -> None:
            super().__init__(name, **kwargs)
            self.ros = ros
            for key, value in {**COMMON_DEFAULTS, **defaults}.items():  # dynamic typing: an empty list default
                self.declare_parameter(key, value, ros.ParameterDescriptor(dynamic_typing=True))  # is no byte array
            self.params = {key: self.get_parameter(key).value for key in {**COMMON_DEFAULTS, **defaults}}
            self.report = StatusReport(float(self.params["warn_period"]))
            self.stamped = bool(self.params["use_stamped"])
            self.cmd_pub = self.create_publisher(ros.TwistStamped if self.stamped else ros.Twist, "cmd_vel", 10)
            self.pose_pub = None
            self.tf_buffer = self.tf_listener = None
            if self.params["use_tf"]:
                if ros.tf2_ros is None:
                    self.get_logger().warning("tf2_ros is not installed: the pose comes from the odom topic")
                else:
                    self.tf_buffer = ros.tf2_ros.Buffer()
                    self.tf_listener = ros.tf2_ros.TransformListener(self.tf_buffer, self)
            self.last_decision: Decision | None = None

        def start(self) -> None:
            """Subscribe `enable`, offer `reset`, start the control timer (after the subclass built `core`)."""
            self.create_subscription(self.ros.Bool, "enable", self.on_enable, 10)
            self.create_service(self.ros.Trigger, "reset", self.on_reset)
            self.timer = self.create_timer(CONTROL_PERIOD, self.on_tick)
            self.get_logger().info("started " + ("enabled" if self.core.gate.enabled else
                                                 "disabled: publish std_msgs/Bool true on 'enable' to drive"))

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

        def on_enable(self, msg: Any) -> None:
            if self.core.gate.set_enabled(bool(msg.data)):
                self.get_logger().info("enabled" if msg.data else "disabled")

        def on_reset(self, request: Any, response: Any) -> Any:
            self.core.reset()
            self.publish_command(0.0, 0.0)
            response.success = True
            response.message = "reset: " + self.core.reset_summary()
            self.get_logger().info(response.message)
            return response

        def on_tick(self) -> None:
            now = self.now()
            try:
                decision = self.core.tick(now, self.own_tf(), self.lookup)
            except Exception as err:  # never leave the last command standing
                decision = self.core.gate.stop(f"stopped: {type(err).__name__}: {err}", warn=True)
            self.last_decision = decision
            self.publish_command(decision.v, decision.omega)
            pose = getattr(self.core, "pose", None)
            if self.pose_pub is not None and pose is not None:
                msg = self.ros.PoseStamped()
                msg.header.stamp = _stamp_msg(msg.header.stamp, pose.stamp)
                msg.header.frame_id = pose.frame_id or str(self.params["odom_frame"])
                fill_pose(msg.pose, pose.value)
                self.pose_pub.publish(msg)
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
            self.cmd_pub.publish(msg)

    return ControlNode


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
