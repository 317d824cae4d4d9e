"""QoS as ROS 2 sets it on a topic, and its Cyclone DDS form (`lfjax_ros2.dds`)."""

from __future__ import annotations

import dataclasses

from cyclonedds.core import Policy, Qos
from cyclonedds.util import duration


@dataclasses.dataclass(frozen=True)
class QoSProfile:
    """The QoS settings ROS 2 sets on a topic: keep-last `depth`, reliable or best effort, volatile or
    transient-local (a late subscriber gets the last `depth` samples)."""

    depth: int = 10
    reliable: bool = True
    transient_local: bool = False


qos_profile_sensor_data = QoSProfile(depth=5, reliable=False)
SERVICE_QOS = QoSProfile(depth=10)
TF_QOS = QoSProfile(depth=100)
TF_STATIC_QOS = QoSProfile(depth=1, transient_local=True)


def dds_qos(profile: QoSProfile | int) -> Qos:
    """A ROS 2 QoS (a profile, or a depth as rclpy takes it) → Cyclone's Qos."""
    p = QoSProfile(depth=int(profile)) if isinstance(profile, int) else profile
    reliability = (Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)) if p.reliable
                   else Policy.Reliability.BestEffort)
    durability = Policy.Durability.TransientLocal if p.transient_local else Policy.Durability.Volatile
    return Qos(reliability, durability, Policy.History.KeepLast(int(p.depth)))
