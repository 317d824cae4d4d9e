"""A robot's side of the wire, from Python over Cyclone DDS: start a node as its own process, publish what a
LiDAR driver and odometry publish, read back the commands. For the real-wire tests, the latency benchmark
(`scripts/bench_dds.py`) and a first check of a robot's graph without the robot.

    with Probe(domain_id=17, namespace="/leader") as probe, launch("leader", 17, "/leader", policy_dir=DIR):
        probe.drive(pose=(2.0, 1.7, 1.57), follower=(2.0, 0.8, 1.57), seconds=2.0)
        probe.commands[-1]          # (received, v, ω, stamp) from /leader/cmd_vel

`LOOPBACK` is a Cyclone DDS configuration that keeps discovery and data on 127.0.0.1 (no multicast), for
graphs on one machine; `launch(..., loopback=True)` and `Probe(loopback=True)` use it.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from lfjax_ros2 import dds
from lfjax_ros2 import dds_msgs as msgs
from lfjax_ros2.core import fill_pose, fill_twist, stamp_to_sec

LOOPBACK = ('<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface name="lo"/></Interfaces>'
            "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
            "<MaxAutoParticipantIndex>60</MaxAutoParticipantIndex><Peers><Peer Address=\"127.0.0.1\"/></Peers>"
            "</Discovery></Domain></CycloneDDS>")

# A free 270° scan of 541 rays (a common 2D LiDAR), every ray `range` m.
SCAN_FOV, SCAN_RAYS = math.radians(270.0), 541


def _stamp(seconds: float) -> msgs.Time:
    ns = int(round(seconds * 1e9))
    return msgs.Time(ns // 10**9, ns % 10**9)


def scan_message(ranges: Sequence[float] | float = 3.0, stamp: float | None = None, frame: str = "laser") -> msgs.LaserScan:
    """A sensor_msgs/LaserScan over ±135° (541 rays; a number: every ray reads it)."""
    rays = [float(ranges)] * SCAN_RAYS if isinstance(ranges, (int, float)) else [float(r) for r in ranges]
    msg = msgs.LaserScan(angle_min=-SCAN_FOV / 2, angle_max=SCAN_FOV / 2, angle_increment=SCAN_FOV / (len(rays) - 1),
                         scan_time=0.1, range_min=0.05, range_max=10.0, ranges=rays)
    msg.header.stamp, msg.header.frame_id = _stamp(time.time() if stamp is None else stamp), frame
    return msg


def node_env(domain_id: int, loopback: bool = True) -> dict[str, str]:
    """The environment of a node process: the domain, the wire, and (run from a clone) the clone's runtime
    packages importable."""
    package = Path(__file__).resolve().parents[1]  # runtime/ros2 in a clone
    paths = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    if (package.parent / "lfjax_runtime").is_dir():
        paths = [str(package.parent), str(package)] + paths
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id), "PYTHONPATH": os.pathsep.join(paths),
           "LFJAX_ROS2_MIDDLEWARE": "cyclonedds"}
    if loopback:
        env["CYCLONEDDS_URI"] = LOOPBACK
    return env


def launch(kind: str, domain_id: int, namespace: str, *, remaps: dict[str, str] | None = None,
           log: str | Path | None = None, loopback: bool = True, **params: Any) -> subprocess.Popen:
    """Start `python -m lfjax_ros2.<kind> --ros-args -r __ns:=<namespace> -r from:=to ... -p k:=v ...` as its own
    process, its log lines appended to `log` (None: discarded)."""
    args = [sys.executable, "-m", f"lfjax_ros2.{kind}", "--ros-args", "-r", f"__ns:={namespace}"]
    for key, value in (remaps or {}).items():
        args += ["-r", f"{key}:={value}"]
    for key, value in params.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        args += ["-p", f"{key}:={text}"]
    out = open(log, "a") if log is not None else subprocess.DEVNULL  # noqa: SIM115 (the child holds it)
    return subprocess.Popen(args, env=node_env(domain_id, loopback), stdout=out, stderr=subprocess.STDOUT, text=True)


class Probe:
    """One robot's drivers and listeners in `namespace`: publishes `scan`, `odom` and the other robot's pose
    (sensor-data QoS), `enable` and `estop`; keeps every `cmd_vel` (received, v, ω, header stamp), every
    `status` and every pose the node publishes (`leader_pose` or `pose`)."""

    def __init__(self, domain_id: int, namespace: str, loopback: bool = True, other_pose: str = "follower_pose",
                 own_pose: str = "leader_pose") -> None:
        if loopback:
            os.environ["CYCLONEDDS_URI"] = LOOPBACK  # read when the participant is made
        self.context = dds.Context(domain_id)
        ns = "rt/" + namespace.strip("/") + "/"
        sensor = dds.qos_profile_sensor_data
        self.scan_w = self.context.writer(ns + "scan", msgs.LaserScan, sensor)
        self.odom_w = self.context.writer(ns + "odom", msgs.Odometry, sensor)
        self.other_w = self.context.writer(ns + other_pose, msgs.PoseStamped, sensor)
        self.enable_w = self.context.writer(ns + "enable", msgs.Bool, 10)
        self.estop_w = self.context.writer(ns + "estop", msgs.Bool, 10)
        self.commands: list[tuple[float, float, float, float]] = []
        self.statuses: list[tuple[float, str]] = []
        self.poses: list[tuple[float, float, float]] = []
        self.context.reader(ns + "cmd_vel", msgs.TwistStamped, 10, self._on_command)
        self.context.reader(ns + "status", msgs.String, dds.QoSProfile(1, transient_local=True),
                            lambda m: self.statuses.append((time.time(), m.data)))
        self.context.reader(ns + own_pose, msgs.PoseStamped, 10,
                            lambda m: self.poses.append((time.time(), m.pose.position.x, m.pose.position.y)))
        self.namespace = "/" + namespace.strip("/")

    def _on_command(self, m: msgs.TwistStamped) -> None:
        self.commands.append((time.time(), m.twist.linear.x, m.twist.angular.z, stamp_to_sec(m.header.stamp)))

    def publish_inputs(self, pose: Sequence[float], other: Sequence[float] | None, ranges: Any = 3.0,
                       twist: Sequence[float] = (0.0, 0.0)) -> float:
        """One set of sensor messages stamped now (pose and `other` in `odom`) → the time the scan was sent."""
        now = time.time()
        odom = msgs.Odometry(child_frame_id="base_link")
        odom.header.stamp, odom.header.frame_id = _stamp(now), "odom"
        fill_pose(odom.pose.pose, pose)
        fill_twist(odom.twist.twist, *twist)
        self.odom_w.write(odom)
        if other is not None:
            msg = msgs.PoseStamped()
            msg.header.stamp, msg.header.frame_id = _stamp(now), "odom"
            fill_pose(msg.pose, other)
            self.other_w.write(msg)
        sent = time.time()
        self.scan_w.write(scan_message(ranges, now))
        return sent

    def drive(self, pose: Sequence[float], other: Sequence[float] | None, seconds: float, period: float = 0.1,
              ranges: Any = 3.0) -> list[float]:
        """Publish the inputs every `period` s for `seconds`, spinning between → the scans' send times."""
        sent, end = [], time.monotonic() + seconds
        while time.monotonic() < end:
            sent.append(self.publish_inputs(pose, other, ranges))
            self.context.spin_for(period)
        return sent

    def enable(self, flag: bool = True) -> None:
        self.enable_w.write(msgs.Bool(bool(flag)))

    def estop(self) -> None:
        self.estop_w.write(msgs.Bool(True))

    def reset(self) -> Any:
        """Call the node's `reset` service → its response (None on timeout)."""
        return dds.call_service(self.context, self.namespace + "/reset")

    def wait_for(self, condition: Any, timeout: float) -> bool:
        """Spin until `condition()` holds or `timeout` s pass → whether it held."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if condition():
                return True
            self.context.spin_for(0.02)
        return bool(condition())

    def latencies(self, n: int, pose: Sequence[float], other: Sequence[float] | None, period: float = 0.1,
                  timeout: float = 0.5) -> list[tuple[float, float, float]]:
        """Send `n` scans (with odometry and `other`) `period` s apart and wait for the command after each →
        (scan sent, command stamped by the node, command received) per scan that got one, wall-clock seconds."""
        out = []
        for _ in range(n):
            start, k = time.monotonic(), len(self.commands)
            sent = self.publish_inputs(pose, other)
            self.wait_for(lambda k=k: len(self.commands) > k, timeout)
            if len(self.commands) > k:
                received, _, _, stamp = self.commands[k]
                out.append((sent, stamp, received))
            self.context.spin_for(max(0.0, period - (time.monotonic() - start)))
        return out

    def close(self) -> None:
        self.context.stop()

    def __enter__(self) -> Probe:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
