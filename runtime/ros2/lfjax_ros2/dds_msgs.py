"""The ROS 2 messages the nodes use, as Cyclone DDS IDL types under ROS 2's own DDS names.

ROS 2 over DDS (`rmw_cyclonedds_cpp`) names a message type `<pkg>::msg::dds_::<Type>_` and writes it as XCDR1
(plain CDR, little-endian encapsulation 00 01 00 00); these dataclasses give the same names, field order and
field types as ROS 2 Humble's definitions, so a sample written here is byte-for-byte what a ROS 2 node writes
(`tests/test_dds.py` checks every type against rosbags' independent serialiser). Every field has a default, so
the nodes build messages as with rclpy: `msg = PoseStamped(); msg.header.frame_id = "odom"`.

Services: rmw_cyclonedds puts a request header (the client's 64-bit id, a sequence number) in front of the
request and the reply, on the topics `rq/<name>Request` and `rr/<name>Reply`; `Trigger_Request_` and
`Trigger_Response_` carry it as two leading fields (`client_guid`, `sequence`).

Needs `cyclonedds` (`pip install "./runtime/ros2[dds]"`); imported only by `lfjax_ros2.dds`.
"""


from dataclasses import dataclass, field

import cyclonedds.idl.types as t
from cyclonedds.idl import IdlStruct


def _f(cls: type):
    """A sub-message field defaulting to a fresh instance."""
    return field(default_factory=cls)


# builtin_interfaces, std_msgs ----------------------------------------------------------------------------
@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: t.int32 = 0
    nanosec: t.uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = _f(Time)
    frame_id: str = ""


@dataclass
class Bool(IdlStruct, typename="std_msgs::msg::dds_::Bool_"):
    data: bool = False


@dataclass
class String(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    data: str = ""


# geometry_msgs --------------------------------------------------------------------------------------------
@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0
    w: t.float64 = 1.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point = _f(Point)
    orientation: Quaternion = _f(Quaternion)


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header = _f(Header)
    pose: Pose = _f(Pose)


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose = _f(Pose)
    covariance: t.array[t.float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = _f(Vector3)
    angular: Vector3 = _f(Vector3)


@dataclass
class TwistStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TwistStamped_"):
    header: Header = _f(Header)
    twist: Twist = _f(Twist)


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist = _f(Twist)
    covariance: t.array[t.float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Transform(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
    translation: Vector3 = _f(Vector3)
    rotation: Quaternion = _f(Quaternion)


@dataclass
class TransformStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
    header: Header = _f(Header)
    child_frame_id: str = ""
    transform: Transform = _f(Transform)


# nav_msgs, sensor_msgs, tf2_msgs -------------------------------------------------------------------------
@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header = _f(Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = _f(PoseWithCovariance)
    twist: TwistWithCovariance = _f(TwistWithCovariance)


@dataclass
class LaserScan(IdlStruct, typename="sensor_msgs::msg::dds_::LaserScan_"):
    header: Header = _f(Header)
    angle_min: t.float32 = 0.0
    angle_max: t.float32 = 0.0
    angle_increment: t.float32 = 0.0
    time_increment: t.float32 = 0.0
    scan_time: t.float32 = 0.0
    range_min: t.float32 = 0.0
    range_max: t.float32 = 0.0
    ranges: t.sequence[t.float32] = field(default_factory=list)
    intensities: t.sequence[t.float32] = field(default_factory=list)


@dataclass
class TFMessage(IdlStruct, typename="tf2_msgs::msg::dds_::TFMessage_"):
    transforms: t.sequence[TransformStamped] = field(default_factory=list)


# std_srvs/Trigger, with rmw_cyclonedds' request header ----------------------------------------------------
@dataclass
class Trigger_Request(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Request_"):  # noqa: N801 (ROS's name)
    client_guid: t.uint64 = 0
    sequence: t.int64 = 0
    structure_needs_at_least_one_member: t.uint8 = 0  # ROS 2's member of an empty message


@dataclass
class Trigger_Response(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Response_"):  # noqa: N801
    client_guid: t.uint64 = 0
    sequence: t.int64 = 0
    success: bool = False
    message: str = ""


class Trigger:
    """std_srvs/Trigger as rclpy shows a service type: `Trigger.Request`, `Trigger.Response`."""

    Request = Trigger_Request
    Response = Trigger_Response


# The message types by ROS 2 name (pkg/msg/Type), for the byte checks and the recorder.
MESSAGES: dict[str, type] = {
    "builtin_interfaces/msg/Time": Time, "std_msgs/msg/Header": Header, "std_msgs/msg/Bool": Bool,
    "std_msgs/msg/String": String, "geometry_msgs/msg/Vector3": Vector3, "geometry_msgs/msg/Point": Point,
    "geometry_msgs/msg/Quaternion": Quaternion, "geometry_msgs/msg/Pose": Pose,
    "geometry_msgs/msg/PoseStamped": PoseStamped, "geometry_msgs/msg/PoseWithCovariance": PoseWithCovariance,
    "geometry_msgs/msg/Twist": Twist, "geometry_msgs/msg/TwistStamped": TwistStamped,
    "geometry_msgs/msg/TwistWithCovariance": TwistWithCovariance, "geometry_msgs/msg/Transform": Transform,
    "geometry_msgs/msg/TransformStamped": TransformStamped, "nav_msgs/msg/Odometry": Odometry,
    "sensor_msgs/msg/LaserScan": LaserScan, "tf2_msgs/msg/TFMessage": TFMessage,
}
