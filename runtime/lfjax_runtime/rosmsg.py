"""ROS 2 message definitions (Humble's `.msg` text) for the messages lfjax records, and the schema text an MCAP
file with ROS 2 encoding carries for each (`ros2msg`: the type's definition, then every type it uses after a
line of `=` and `MSG: pkg/Type`, as rosbag2 writes it). `tests/test_bag.py` checks each definition's fields
against rosbags' ROS 2 Humble type store. Plain text: imports nothing.
"""

from __future__ import annotations

import re

DEFINITIONS: dict[str, str] = {
    "builtin_interfaces/msg/Time": "int32 sec\nuint32 nanosec",
    "builtin_interfaces/msg/Duration": "int32 sec\nuint32 nanosec",
    "std_msgs/msg/Header": "builtin_interfaces/Time stamp\nstring frame_id",
    "std_msgs/msg/Bool": "bool data",
    "std_msgs/msg/Int32": "int32 data",
    "std_msgs/msg/String": "string data",
    "std_msgs/msg/ColorRGBA": "float32 r\nfloat32 g\nfloat32 b\nfloat32 a",
    "std_msgs/msg/MultiArrayDimension": "string label\nuint32 size\nuint32 stride",
    "std_msgs/msg/MultiArrayLayout": "std_msgs/MultiArrayDimension[] dim\nuint32 data_offset",
    "std_msgs/msg/Float32MultiArray": "std_msgs/MultiArrayLayout layout\nfloat32[] data",
    "geometry_msgs/msg/Vector3": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/msg/Point": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/msg/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1",
    "geometry_msgs/msg/Pose": "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation",
    "geometry_msgs/msg/PoseStamped": "std_msgs/Header header\ngeometry_msgs/Pose pose",
    "geometry_msgs/msg/PoseWithCovariance": "geometry_msgs/Pose pose\nfloat64[36] covariance",
    "geometry_msgs/msg/Twist": "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular",
    "geometry_msgs/msg/TwistStamped": "std_msgs/Header header\ngeometry_msgs/Twist twist",
    "geometry_msgs/msg/TwistWithCovariance": "geometry_msgs/Twist twist\nfloat64[36] covariance",
    "geometry_msgs/msg/Transform": "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation",
    "geometry_msgs/msg/TransformStamped": "std_msgs/Header header\nstring child_frame_id\n"
                                          "geometry_msgs/Transform transform",
    "nav_msgs/msg/Odometry": "std_msgs/Header header\nstring child_frame_id\n"
                             "geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist",
    "sensor_msgs/msg/LaserScan": "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\n"
                                 "float32 angle_increment\nfloat32 time_increment\nfloat32 scan_time\n"
                                 "float32 range_min\nfloat32 range_max\nfloat32[] ranges\nfloat32[] intensities",
    "sensor_msgs/msg/CompressedImage": "std_msgs/Header header\nstring format\nuint8[] data",
    "tf2_msgs/msg/TFMessage": "geometry_msgs/TransformStamped[] transforms",
    "visualization_msgs/msg/UVCoordinate": "float32 u\nfloat32 v",
    "visualization_msgs/msg/MeshFile": "string filename\nuint8[] data",
    "visualization_msgs/msg/Marker": (
        "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\nint32 LINE_LIST=5\n"
        "int32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\nint32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\n"
        "int32 TRIANGLE_LIST=11\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n"
        "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\n"
        "geometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\n"
        "bool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring texture_resource\n"
        "sensor_msgs/CompressedImage texture\nvisualization_msgs/UVCoordinate[] uv_coordinates\nstring text\n"
        "string mesh_resource\nvisualization_msgs/MeshFile mesh_file\nbool mesh_use_embedded_materials"),
    "visualization_msgs/msg/MarkerArray": "visualization_msgs/Marker[] markers",
}

# The short class name a message object carries (rclpy's, the DDS types', the stand-ins') → its ROS 2 type.
BY_CLASS_NAME: dict[str, str] = {name.rsplit("/", 1)[1]: name for name in DEFINITIONS}

_BUILTIN = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
            "int64", "uint64", "string", "wstring"}


def full_name(field_type: str) -> str:
    """A field's type as written in a definition (`std_msgs/Header`, `Header[]`) → `pkg/msg/Type`, or '' for a
    builtin type."""
    base = re.sub(r"\[.*\]$", "", field_type)
    if base in _BUILTIN or base.startswith("string<="):
        return ""
    pkg, _, name = base.rpartition("/")
    return f"{pkg}/msg/{name}"


def dependencies(type_name: str) -> list[str]:
    """Every message type `type_name` uses, directly or not, in order of first use (itself excluded)."""
    seen: list[str] = []

    def visit(name: str) -> None:
        for line in DEFINITIONS[name].splitlines():
            parts = line.split()
            if len(parts) < 2 or "=" in parts[1]:
                continue  # a constant
            dep = full_name(parts[0])
            if dep and dep not in seen:
                seen.append(dep)
                visit(dep)

    visit(type_name)
    return seen


def schema_text(type_name: str) -> str:
    """The `ros2msg` schema of `type_name` (pkg/msg/Type) as an MCAP file carries it."""
    if type_name not in DEFINITIONS:
        raise KeyError(f"no ROS 2 definition for {type_name!r}; known: {sorted(DEFINITIONS)}")
    parts = [DEFINITIONS[type_name]]
    for dep in dependencies(type_name):
        pkg, _, name = dep.split("/")
        parts.append("=" * 80 + f"\nMSG: {pkg}/{name}\n" + DEFINITIONS[dep])
    return "\n".join(parts) + "\n"
