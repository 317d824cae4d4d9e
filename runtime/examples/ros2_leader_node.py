#!/usr/bin/env python3
"""ROS 2 node: drive the leader robot with an exported lfjax policy at 10 Hz.

    ros2 run ... or: python3 ros2_leader_node.py --ros-args -p policy_dir:=/path/to/pqn_seed0 \
        -p gap_centre:="[4.0, 4.0]" -p door_centre:="[8.0, 6.5]" -p gap_width:=2.0 -p door_width:=1.0

Subscribes `scan` (sensor_msgs/LaserScan, the leader's LiDAR, mounted at its centre facing ahead), `odom`
(nav_msgs/Odometry, the leader pose) and `follower_pose` (geometry_msgs/PoseStamped, the follower's pose in the
leader's base frame: x ahead, y left); publishes `cmd_vel` (geometry_msgs/Twist: linear.x = v, angular.z = ω)
every 0.1 s, the step the policy was trained with. It stops (publishes zero) while any input is missing or
older than `input_timeout` seconds, and for good once the leader is within `goal_radius` of the goal.

Parameters: `policy_dir` (an exported folder), the mission geometry in the world frame — either
`gap_centre`, `door_centre` [x, y] (+ `goal` [x, y], default 0.6 m beyond the door; `gap_width`, `door_width`,
`world_size` for the walls the follower clearance is measured to) or `waypoints` (flat [x0, y0, x1, y1, ...],
the goal last) — `odom_origin` [x, y, θ] (the odom frame's pose in the mission frame, default [0, 0, 0]),
`scan_angle_offset` (rad, added to the scan's angles when the LiDAR is mounted rotated), `input_timeout`
(s, default 0.5), `goal_radius` (m, default 0.30), `backend` (numpy | onnx).

For a robot, use the ROS 2 package `runtime/ros2` (lfjax_ros2) instead: it adds what this single-file sketch
lacks (sensor-data QoS for the scan, TwistStamped, an enable topic and a reset service, a latched arrival, the
frame stack cleared after a pause, staleness from header stamps, frame checks, TF, the safety shield, a
follower node and a launch file). This file stays as the shortest readable example of the runtime's use.

Everything but `main()` is a pure function of plain values or message-like objects (anything with the
fields of the ROS message), so it runs and is tested without ROS; rclpy is imported inside `main()` only.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from lfjax_runtime import LaserScan, LeaderPolicy, Mission

CONTROL_PERIOD = 0.1  # s, the policy's dt
DEFAULTS: dict[str, Any] = {
    "policy_dir": "", "gap_centre": [4.0, 4.0], "door_centre": [8.0, 6.5], "goal": [], "gap_width": 2.0,
    "door_width": 1.0, "world_size": 0.0, "waypoints": [], "odom_origin": [0.0, 0.0, 0.0], "scan_angle_offset": 0.0,
    "input_timeout": 0.5, "goal_radius": 0.30, "backend": "numpy",
}


def yaw_from_quaternion(q: Any) -> float:
    """Heading (rotation about z) of a quaternion with fields x, y, z, w → rad in [−π, π]."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def scan_from_msg(msg: Any, angle_offset: float = 0.0) -> LaserScan:
    """A sensor_msgs/LaserScan → the runtime's `LaserScan` (angles shifted by `angle_offset`)."""
    return LaserScan(ranges=np.asarray(msg.ranges, np.float64), angle_min=float(msg.angle_min) + angle_offset,
                     angle_increment=float(msg.angle_increment), range_max=float(msg.range_max))


def compose(origin: Sequence[float], pose: Sequence[float]) -> np.ndarray:
    """pose (x, y, θ) given in a frame whose pose in the world is `origin` → the world pose [3]."""
    ox, oy, ot = (float(v) for v in origin)
    c, s = math.cos(ot), math.sin(ot)
    x, y, t = (float(v) for v in pose)
    return np.array([ox + c * x - s * y, oy + s * x + c * y, math.atan2(math.sin(ot + t), math.cos(ot + t))])


def pose_from_odometry(msg: Any, origin: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """A nav_msgs/Odometry → the leader pose (x, y, θ) [3] in the mission frame (`origin` = the odom frame's
    pose in the mission frame)."""
    p = msg.pose.pose
    return compose(origin, (p.position.x, p.position.y, yaw_from_quaternion(p.orientation)))


def follower_from_pose_stamped(msg: Any) -> np.ndarray:
    """A geometry_msgs/PoseStamped of the follower in the leader's base frame → (x ahead, y left, θ) [3]."""
    p = msg.pose
    return np.array([float(p.position.x), float(p.position.y), yaw_from_quaternion(p.orientation)])


def mission_from_parameters(params: Mapping[str, Any]) -> Mission:
    """The mission from the node's parameters (see the module docstring); `waypoints`, when given, win."""
    p = {**DEFAULTS, **params}
    if len(p["waypoints"]) > 0:
        w = [float(v) for v in p["waypoints"]]
        if len(w) % 2:
            raise ValueError(f"waypoints must be a flat [x0, y0, x1, y1, ...] list, got {len(w)} numbers")
        return Mission.from_waypoints(np.reshape(w, (-1, 2)), goal_radius=float(p["goal_radius"]))
    goal = [float(v) for v in p["goal"]] or None
    size = float(p["world_size"]) or None
    return Mission.from_centres(p["gap_centre"], p["door_centre"], goal, float(p["gap_width"]), float(p["door_width"]),
                                size, goal_radius=float(p["goal_radius"]))


@dataclasses.dataclass
class LatestInputs:
    """The newest message of each input and when it arrived (s, node clock); None until the first one."""

    scan: LaserScan | None = None
    scan_time: float = -math.inf
    leader_pose: np.ndarray | None = None
    leader_time: float = -math.inf
    follower_rel: np.ndarray | None = None
    follower_time: float = -math.inf


def missing_inputs(inputs: LatestInputs, now: float, timeout: float) -> list[str]:
    """Names of the inputs not received within `timeout` seconds before `now`."""
    ages = {"scan": now - inputs.scan_time, "odom": now - inputs.leader_time, "follower_pose": now - inputs.follower_time}
    return [name for name, age in ages.items() if not age <= timeout]


def control_step(policy: LeaderPolicy, inputs: LatestInputs, mission: Mission, now: float,
                 timeout: float = 0.5) -> tuple[float, float, str]:
    """One 10 Hz tick → (v, ω, status): the policy's command ("driving"), or (0, 0) with the reason: inputs
    missing or stale ("waiting for ..."), or the goal reached ("arrived")."""
    stale = missing_inputs(inputs, now, timeout)
    if stale:
        return 0.0, 0.0, "waiting for " + ", ".join(stale)
    if policy.arrived(inputs.leader_pose, mission):
        return 0.0, 0.0, "arrived"
    v, omega = policy.act(inputs.scan, inputs.leader_pose, inputs.follower_rel, mission)
    return v, omega, "driving"


def fill_twist(twist: Any, v: float, omega: float) -> Any:
    """Write (v, ω) into a geometry_msgs/Twist (linear.x, angular.z; every other component 0) → the twist."""
    twist.linear.x, twist.linear.y, twist.linear.z = float(v), 0.0, 0.0
    twist.angular.x, twist.angular.y, twist.angular.z = 0.0, 0.0, float(omega)
    return twist


def main(args: list[str] | None = None) -> None:
    import rclpy
    from geometry_msgs.msg import PoseStamped, Twist
    from nav_msgs.msg import Odometry
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.node import Node
    from sensor_msgs.msg import LaserScan as LaserScanMsg

    class LeaderNode(Node):
        def __init__(self) -> None:
            super().__init__("lfjax_leader")
            for name, value in DEFAULTS.items():  # dynamic typing: an empty list default would fix a byte array
                self.declare_parameter(name, value, ParameterDescriptor(dynamic_typing=True))
            self.params = {name: self.get_parameter(name).value for name in DEFAULTS}
            if not self.params["policy_dir"]:
                raise ValueError("set the policy_dir parameter to an exported policy folder")
            self.policy = LeaderPolicy.load(self.params["policy_dir"], backend=self.params["backend"])
            self.mission = mission_from_parameters(self.params)
            self.inputs = LatestInputs()
            self.status = ""
            self.pub = self.create_publisher(Twist, "cmd_vel", 10)
            self.create_subscription(LaserScanMsg, "scan", self.on_scan, 10)
            self.create_subscription(Odometry, "odom", self.on_odom, 10)
            self.create_subscription(PoseStamped, "follower_pose", self.on_follower, 10)
            self.create_timer(CONTROL_PERIOD, self.on_tick)

        def now(self) -> float:
            return self.get_clock().now().nanoseconds * 1e-9

        def on_scan(self, msg: Any) -> None:
            self.inputs.scan = scan_from_msg(msg, float(self.params["scan_angle_offset"]))
            self.inputs.scan_time = self.now()

        def on_odom(self, msg: Any) -> None:
            self.inputs.leader_pose = pose_from_odometry(msg, self.params["odom_origin"])
            self.inputs.leader_time = self.now()

        def on_follower(self, msg: Any) -> None:
            self.inputs.follower_rel = follower_from_pose_stamped(msg)
            self.inputs.follower_time = self.now()

        def on_tick(self) -> None:
            try:
                v, omega, status = control_step(self.policy, self.inputs, self.mission, self.now(),
                                                float(self.params["input_timeout"]))
            except ValueError as err:  # e.g. a scan that does not cover ±60°
                v, omega, status = 0.0, 0.0, f"stopped: {err}"
            self.pub.publish(fill_twist(Twist(), v, omega))
            if status != self.status:
                self.get_logger().info(status)
                self.status = status

    rclpy.init(args=args)
    node = LeaderNode()
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        node.pub.publish(fill_twist(Twist(), 0.0, 0.0))
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
