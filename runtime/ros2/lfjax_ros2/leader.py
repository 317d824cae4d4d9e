"""The leader node: drive with an exported lfjax policy at 10 Hz, behind the enable gate and the safety shield.

    ros2 run lfjax_ros2 leader --ros-args -p policy_dir:=<exported folder> -p start_enabled:=false ...

Subscribes `scan` (sensor_msgs/LaserScan, sensor-data QoS), `odom` (nav_msgs/Odometry, sensor-data QoS; the
fallback when TF has no fresh odom_frame → base_frame), `follower_pose` (geometry_msgs/PoseStamped, the
follower's pose in base_frame, in odom_frame, or in any frame TF can bring into base_frame), `enable`
(std_msgs/Bool); offers `reset` (std_srvs/Trigger); publishes `cmd_vel` (geometry_msgs/TwistStamped, or Twist
with `use_stamped: false`) and `leader_pose` (geometry_msgs/PoseStamped, its own pose in odom_frame with the
stamp of the pose it was read from, for the follower) every 0.1 s.

`LeaderCore` is the whole decision, without ROS; `node_class(ros)` wraps it in an rclpy node.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from lfjax_ros2.core import (
    CONTROL_PERIOD,
    Decision,
    Gate,
    Inputs,
    Lookup,
    Sample,
    compose,
    floats,
    in_frame,
    make_shield,
    pose_of,
    pose_problem,
    pose_source,
    scan_of,
    shield_parameters,
)
from lfjax_runtime import LeaderPolicy, Mission, SafetyShield, ShieldConfig

LEADER_V_MAX, LEADER_OMEGA_MAX = 0.5, 1.0  # the action tables' limits (docs/world.md §5)

MISSION_DEFAULTS: dict[str, Any] = {
    "gap_centre": [4.0, 4.0], "door_centre": [8.0, 6.5], "goal": [], "gap_width": 2.0, "door_width": 1.0,
    "world_size": 0.0, "waypoints": [], "goal_radius": 0.30,
}


def leader_defaults() -> dict[str, Any]:
    """The leader's own parameters and their defaults (the shared ones are `ros.COMMON_DEFAULTS`)."""
    return {
        "policy_dir": "", "backend": "numpy", **MISSION_DEFAULTS,
        "tick_on": "timer",  # timer: a control step every 0.1 s; scan: one per scan (a 10 Hz LiDAR), the freshest
        "odom_origin": [0.0, 0.0, 0.0],  # [x, y, θ]: odom_frame's pose in the mission frame
        "scan_angle_offset": 0.0,  # rad, added to the scan's angles (a LiDAR mounted rotated)
        **shield_parameters(ShieldConfig, v_max=LEADER_V_MAX, omega_max=LEADER_OMEGA_MAX, dt=CONTROL_PERIOD),
    }


def mission_from_parameters(params: Mapping[str, Any]) -> Mission:
    """The mission in the world frame: `waypoints` (flat [x0, y0, x1, y1, ...], the goal last) when given,
    else lfjax's world from `gap_centre`, `door_centre`, `goal` (default 0.6 m beyond the door), `gap_width`,
    `door_width`, `world_size` (0: the door's x)."""
    p = {**MISSION_DEFAULTS, **params}
    radius = float(p["goal_radius"])
    if len(p["waypoints"] or []) > 0:
        w = floats(p["waypoints"])
        if len(w) % 2:
            raise ValueError(f"waypoints must be a flat [x0, y0, x1, y1, ...] list, got {len(w)} numbers")
        return Mission.from_waypoints(np.reshape(w, (-1, 2)), goal_radius=radius)
    goal = floats(p["goal"]) or None
    if goal is not None and len(goal) != 2:
        raise ValueError(f"goal must be [x, y], got {goal}")
    return Mission.from_centres(floats(p["gap_centre"], 2, "gap_centre"), floats(p["door_centre"], 2, "door_centre"),
                                goal, float(p["gap_width"]), float(p["door_width"]), float(p["world_size"]) or None,
                                goal_radius=radius)


class LeaderCore:
    """The leader's decision each tick from its latest inputs, without ROS.

    Stops (zero) while disabled, once arrived (latched until `reset`), while an input is missing, stale by its
    header stamp, stamped in the future or in the wrong frame, or (a pose) not finite or not a unit quaternion,
    or when the scan does not cover ±60° or the observation is not finite; after any stop the policy's frame
    stack and previous command are cleared before it acts again (its milestone latches are kept: a pause is not
    a new run). `reset()` forgets the run: policy, arrival, shield."""

    def __init__(self, policy: LeaderPolicy, mission: Mission, params: Mapping[str, Any], shield: Any = None):
        self.policy, self.mission = policy, mission
        self.params = dict(params)
        self.odom_frame, self.base_frame = str(params["odom_frame"]), str(params["base_frame"])
        self.origin = floats(params["odom_origin"], 3, "odom_origin")
        self.inputs = Inputs(float(params["input_timeout"]), float(params["future_tolerance"]))
        self.gate = Gate(shield, bool(params["start_enabled"]), on_resume=self.clear_memory)
        self.arrived = False
        self.pose: Sample | None = None  # the own pose (odom_frame) the last tick used, for `leader_pose`
        self.pose_from = ""

    # inputs -----------------------------------------------------------------------------------------------
    def on_scan(self, msg: Any, now: float) -> str | None:
        scan = scan_of(msg, float(self.params["scan_angle_offset"]))
        return self.inputs.offer("scan", scan, msg.header, now, str(self.params["scan_frame"]))

    def on_odom(self, msg: Any, now: float) -> str | None:
        # The twist (nav_msgs: in the child frame, base_link) is what a velocity-observing policy reads.
        twist = (float(msg.twist.twist.linear.x), float(msg.twist.twist.angular.z))
        self.inputs.offer("odom_twist", twist, msg.header, now, self.odom_frame)
        return self.inputs.offer("odom", pose_of(msg.pose.pose), msg.header, now, self.odom_frame,
                                 invalid=pose_problem(msg.pose.pose))

    def on_follower(self, msg: Any, now: float) -> str | None:
        return self.inputs.offer("follower_pose", pose_of(msg.pose), msg.header, now, invalid=pose_problem(msg.pose))

    # state ------------------------------------------------------------------------------------------------
    def clear_memory(self) -> None:
        """After a pause: empty frame stack, previous command (0, 0); the milestone latches stay."""
        passed = self.policy.passed
        self.policy.reset()
        self.policy.passed = passed

    def reset(self) -> None:
        self.policy.reset()
        self.arrived = False
        self.gate.reset()

    def reset_summary(self) -> str:
        return "policy state and arrival cleared, " + ("enabled" if self.gate.enabled else "disabled")

    # the tick ---------------------------------------------------------------------------------------------
    def tick(self, now: float, tf_pose: Sample | None = None, lookup: Lookup | None = None) -> Decision:
        own, source = pose_source(self.inputs, now, tf_pose)
        self.pose, self.pose_from = own, source if own is not None else ""
        needs_twist = self.policy.obs_config.velocity  # trained with velocity_obs: odometry's (v, ω) too
        problem = (self.inputs.problem("scan", now) or (None if own is not None else source)
                   or self.inputs.problem("follower_pose", now)
                   or (self.inputs.problem("odom_twist", now) if needs_twist else None))
        gate = self.gate
        if not gate.enabled:
            return gate.stop(gate.off_status + (f" ({problem})" if problem else " (inputs ready)"))
        if self.arrived:
            return gate.stop("arrived (latched until reset)")
        if problem:
            return gate.stop(problem, warn=True)
        follower = in_frame(self.inputs.get("follower_pose"), self.base_frame, own, self.odom_frame, lookup,
                            default_frame=self.base_frame)
        if isinstance(follower, str):
            return gate.stop(f"follower_pose: {follower}", warn=True)
        leader = compose(self.origin, own.value)  # the mission frame
        if self.policy.arrived(leader, self.mission):
            self.arrived = True
            return gate.stop("arrived (latched until reset)")
        scan_sample = self.inputs.get("scan")
        gate.resume()
        try:
            velocity = self.inputs.get("odom_twist").value if needs_twist else None
            v, omega = self.policy.act(scan_sample.value, leader, follower[:2], self.mission, velocity=velocity)
        except ValueError as err:  # e.g. a scan that does not cover ±60°
            return gate.stop(f"stopped: {err}", warn=True)
        oldest = min(scan_sample.stamp, own.stamp, self.inputs.get("follower_pose").stamp)
        return gate.command(v, omega, scan_sample.value, now - oldest)


def node_class(ros: Any = None) -> type:
    """The rclpy node class around `LeaderCore` (`ros`: `lfjax_ros2.ros.load()`, or stand-ins in the tests)."""
    from lfjax_ros2 import ros as adapter

    ros = ros or adapter.load()

    class LeaderNode(adapter.base_node_class(ros)):
        def __init__(self, **kwargs: Any) -> None:
            super().__init__("lfjax_leader", leader_defaults(), **kwargs)
            p = self.params
            if not p["policy_dir"]:
                raise ValueError("set the policy_dir parameter to an exported policy folder")
            if p["tick_on"] not in ("timer", "scan"):
                raise ValueError(f"tick_on must be 'timer' or 'scan', got {p['tick_on']!r}")
            policy = LeaderPolicy.load(str(p["policy_dir"]), backend=str(p["backend"]))
            self.core = LeaderCore(policy, mission_from_parameters(p), p, make_shield(p, SafetyShield, ShieldConfig))
            qos = self.sensor_qos()
            self.subscribe(ros.LaserScan, "scan", self.on_scan, qos)
            self.subscribe(ros.Odometry, "odom", self.core.on_odom, qos)
            self.subscribe(ros.PoseStamped, "follower_pose", self.core.on_follower, qos)
            self.pose_pub = self.create_publisher(ros.PoseStamped, "leader_pose", 10)
            self.start()

        def on_scan(self, msg: Any, now: float) -> None:
            self.core.on_scan(msg, now)
            # One step per scan, but never faster than the trained 0.1 s step (a 40 Hz LiDAR: every 4th scan).
            if self.params["tick_on"] == "scan" and now - self.last_tick >= 0.9 * CONTROL_PERIOD:
                self.on_tick()

    return LeaderNode


def main(args: list[str] | None = None) -> None:
    from lfjax_ros2 import ros as adapter

    adapter.spin(node_class(), args)


if __name__ == "__main__":
    main()
