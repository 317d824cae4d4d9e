"""The follower node: the paper's PD law (eq. 4, docs/world.md §6) at 10 Hz, behind the enable gate and the
safety shield. It chases the point `d_des` behind the leader pose it receives.

    ros2 run lfjax_ros2 follower --ros-args -p start_enabled:=false ...

Subscribes `leader_pose` (geometry_msgs/PoseStamped; or `leader_odom`, nav_msgs/Odometry, with
`leader_source: odom`) in odom_frame or any frame TF can bring into odom_frame; its own `odom`
(nav_msgs/Odometry, the fallback when TF has no fresh odom_frame → base_frame); `scan` (sensor_msgs/LaserScan,
for the shield; `use_scan: false` on a robot without one, whose shield then only clips and rate-limits);
`enable` (std_msgs/Bool); offers `reset`
(std_srvs/Trigger); publishes `cmd_vel` (TwistStamped, or Twist with `use_stamped: false`) and `pose` (its own
geometry_msgs/PoseStamped in odom_frame, for the leader's `follower_pose`) every 0.1 s. `delay_steps` (default
0) holds the received leader pose back that many extra steps (lfjax simulates a 4-step channel delay; a real
link has its own).

`FollowerCore` is the whole decision, without ROS; `node_class(ros)` wraps it in an rclpy node.
"""

from __future__ import annotations

import collections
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
    in_frame,
    make_shield,
    pose_of,
    pose_problem,
    pose_source,
    scan_of,
    shield_parameters,
)
from lfjax_ros2.follower_law import FollowerLaw
from lfjax_runtime import SafetyShield, ShieldConfig

LAW_DEFAULTS = {"d_des": 0.90, "k_vp": 0.8, "k_vd": 0.1, "k_wp": 1.4, "k_wd": 0.1, "v_max": 0.45, "omega_max": 1.0}


def follower_defaults() -> dict[str, Any]:
    """The follower's own parameters and their defaults (the shared ones are `ros.COMMON_DEFAULTS`)."""
    return {
        **LAW_DEFAULTS,
        "leader_source": "pose",  # pose: geometry_msgs/PoseStamped on leader_pose; odom: nav_msgs/Odometry on leader_odom
        "delay_steps": 0,
        "use_scan": True,
        "scan_angle_offset": 0.0,
        **shield_parameters(ShieldConfig, v_max=LAW_DEFAULTS["v_max"], omega_max=LAW_DEFAULTS["omega_max"],
                            dt=CONTROL_PERIOD),
    }


def law_from_parameters(params: Mapping[str, Any]) -> FollowerLaw:
    return FollowerLaw(**{k: float(params[k]) for k in LAW_DEFAULTS}, dt=CONTROL_PERIOD)


class DelayLine:
    """Hold a value back `steps` pushes (0: none); the first push fills the line, as lfjax's delay buffer is
    filled with the start pose."""

    def __init__(self, steps: int):
        self.steps = int(steps)
        self.items: collections.deque = collections.deque(maxlen=self.steps + 1)

    def push(self, value: Any) -> Any:
        if not self.items:
            self.items.extend([value] * (self.steps + 1))
        else:
            self.items.append(value)
        return self.items[0]

    def clear(self) -> None:
        self.items.clear()


class FollowerCore:
    """The follower's decision each tick from its latest inputs, without ROS.

    Stops (zero) while disabled and while its own pose, the leader pose or (with `use_scan`) the scan is
    missing, stale by its header stamp, stamped in the future, in a frame it cannot place, or (a pose) not
    finite or not a unit quaternion, and (without a shield) when the law's command is not finite; after any
    stop the PD law's previous errors and the delay line are cleared before it drives again."""

    def __init__(self, law: FollowerLaw, params: Mapping[str, Any], shield: Any = None):
        self.law = law
        self.params = dict(params)
        self.odom_frame = str(params["odom_frame"])
        self.use_scan = bool(params["use_scan"])
        self.delay = DelayLine(int(params["delay_steps"]))
        self.inputs = Inputs(float(params["input_timeout"]), float(params["future_tolerance"]))
        self.gate = Gate(shield, bool(params["start_enabled"]), on_resume=self.clear_memory)
        self.pose: Sample | None = None
        self.target: np.ndarray | None = None  # the leader pose (odom_frame) the last step chased

    def on_odom(self, msg: Any, now: float) -> str | None:
        return self.inputs.offer("odom", pose_of(msg.pose.pose), msg.header, now, self.odom_frame,
                                 invalid=pose_problem(msg.pose.pose))

    def on_leader_pose(self, msg: Any, now: float) -> str | None:
        return self.inputs.offer("leader_pose", pose_of(msg.pose), msg.header, now, invalid=pose_problem(msg.pose))

    def on_leader_odom(self, msg: Any, now: float) -> str | None:
        return self.inputs.offer("leader_pose", pose_of(msg.pose.pose), msg.header, now,
                                 invalid=pose_problem(msg.pose.pose))

    def on_scan(self, msg: Any, now: float) -> str | None:
        scan = scan_of(msg, float(self.params["scan_angle_offset"]))
        return self.inputs.offer("scan", scan, msg.header, now, str(self.params["scan_frame"]))

    def clear_memory(self) -> None:
        self.law.reset()
        self.delay.clear()

    def reset(self) -> None:
        self.clear_memory()
        self.gate.reset()

    def reset_summary(self) -> str:
        return "PD state cleared, " + ("enabled" if self.gate.enabled else "disabled")

    def tick(self, now: float, tf_pose: Sample | None = None, lookup: Lookup | None = None) -> Decision:
        own, source = pose_source(self.inputs, now, tf_pose)
        self.pose = own
        problem = ((None if own is not None else source) or self.inputs.problem("leader_pose", now)
                   or (self.inputs.problem("scan", now) if self.use_scan else None))
        gate = self.gate
        if not gate.enabled:
            return gate.stop(gate.off_status + (f" ({problem})" if problem else " (inputs ready)"))
        if problem:
            return gate.stop(problem, warn=True)
        leader = in_frame(self.inputs.get("leader_pose"), self.odom_frame, None, "", lookup,
                          default_frame=self.odom_frame)
        if isinstance(leader, str):
            return gate.stop(f"leader_pose: {leader}", warn=True)
        gate.resume()
        self.target = self.delay.push(leader)
        v, omega = self.law.step(own.value, self.target)
        scan = self.inputs.get("scan") if self.use_scan else None
        stamps = [own.stamp, self.inputs.get("leader_pose").stamp] + ([scan.stamp] if scan is not None else [])
        return gate.command(v, omega, None if scan is None else scan.value, now - min(stamps))


def node_class(ros: Any = None) -> type:
    """The rclpy node class around `FollowerCore` (`ros`: `lfjax_ros2.ros.load()`, or stand-ins in the tests)."""
    from lfjax_ros2 import ros as adapter

    ros = ros or adapter.load()

    class FollowerNode(adapter.base_node_class(ros)):
        def __init__(self, **kwargs: Any) -> None:
            super().__init__("lfjax_follower", follower_defaults(), **kwargs)
            p = self.params
            if p["leader_source"] not in ("pose", "odom"):
                raise ValueError(f"leader_source must be 'pose' or 'odom', got {p['leader_source']!r}")
            self.core = FollowerCore(law_from_parameters(p), p, make_shield(p, SafetyShield, ShieldConfig))
            qos = self.sensor_qos()
            if p["leader_source"] == "pose":
                self.subscribe(ros.PoseStamped, "leader_pose", self.core.on_leader_pose, qos)
            else:
                self.subscribe(ros.Odometry, "leader_odom", self.core.on_leader_odom, qos)
            self.subscribe(ros.Odometry, "odom", self.core.on_odom, qos)
            if self.core.use_scan:
                self.subscribe(ros.LaserScan, "scan", self.core.on_scan, qos)
            self.pose_pub = self.create_publisher(ros.PoseStamped, "pose", 10)
            self.start()

    return FollowerNode


def main(args: list[str] | None = None) -> None:
    from lfjax_ros2 import ros as adapter

    adapter.spin(node_class(), args)


if __name__ == "__main__":
    main()
