"""Start the lfjax leader (exported policy) and follower (PD law) nodes, each in its robot's namespace.

    ros2 launch lfjax_ros2 leader_follower.launch.py policy_dir:=<exported folder> \
        gap_centre:="[4.0, 4.0]" door_centre:="[8.0, 6.5]" odom_origin:="[2.0, 1.7, 1.5708]"

Both start disabled: `ros2 topic pub --once /lfjax/enable std_msgs/msg/Bool "{data: true}"` enables both
(`enable_topic`); `/lfjax/estop` with `{data: true}` stops both until reset (`estop_topic`);
`ros2 service call /leader/reset std_srvs/srv/Trigger` (and /follower/reset) resets.
The leader's `follower_pose` is wired to the follower's `pose` and the follower's `leader_pose` to the
leader's `leader_pose`; both poses are in each robot's odom_frame, so the two odom frames must be one frame
(a shared world or map frame) or be joined by TF. `params_file` (YAML keyed by node name, e.g.
`lfjax_leader: {ros__parameters: {shield.accel_v: 0.5}}`) sets any other parameter.
"""

import yaml
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = "lfjax_ros2"

# (name, default, description); values are read as YAML ("[4.0, 4.0]", "2.0", "true") except STRINGS.
ARGUMENTS = [
    ("policy_dir", "", "the exported policy folder (scripts/export_policy.py)"),
    ("backend", "numpy", "numpy | onnx"),
    ("gap_centre", "[4.0, 4.0]", "mission frame [x, y] of the wall gap's centre"),
    ("door_centre", "[8.0, 6.5]", "mission frame [x, y] of the door's centre"),
    ("goal", "[]", "mission frame [x, y] of the goal (empty: 0.6 m beyond the door)"),
    ("gap_width", "2.0", "m"),
    ("door_width", "1.0", "m"),
    ("world_size", "0.0", "m, the box side (0: the door's x)"),
    ("waypoints", "[]", "instead of the centres: flat [x0, y0, x1, y1, ...], the goal last"),
    ("goal_radius", "0.30", "m: the leader has arrived within this distance of the goal"),
    ("odom_origin", "[0.0, 0.0, 0.0]", "[x, y, theta]: the leader's odom frame in the mission frame"),
    ("leader_namespace", "leader", "the leader robot's namespace"),
    ("follower_namespace", "follower", "the follower robot's namespace"),
    ("leader_odom_frame", "odom", "TF: the leader pose is leader_odom_frame -> leader_base_frame"),
    ("leader_base_frame", "base_link", ""),
    ("leader_scan_frame", "", "the leader's LaserScan frame_id (empty: any)"),
    ("follower_odom_frame", "odom", "TF: the follower pose is follower_odom_frame -> follower_base_frame"),
    ("follower_base_frame", "base_link", ""),
    ("follower_scan_frame", "", "the follower's LaserScan frame_id (empty: any)"),
    ("leader_scan_topic", "scan", "relative names resolve in the robot's namespace"),
    ("leader_odom_topic", "odom", ""),
    ("leader_cmd_vel_topic", "cmd_vel", ""),
    ("follower_scan_topic", "scan", ""),
    ("follower_odom_topic", "odom", ""),
    ("follower_cmd_vel_topic", "cmd_vel", ""),
    ("follower_use_scan", "true", "false: the follower has no LiDAR (its shield limits speeds and rates only)"),
    ("enable_topic", "/lfjax/enable", "std_msgs/Bool that enables both nodes"),
    ("estop_topic", "/lfjax/estop", "std_msgs/Bool true: both stop, latched until each node's reset"),
    ("use_stamped", "true", "cmd_vel as TwistStamped (false: Twist)"),
    ("start_enabled", "false", "drive without waiting for enable"),
    ("use_tf", "true", "the robots' poses from TF, the odom topics as the fallback"),
    ("shield_enabled", "true", "filter every command through lfjax_runtime.SafetyShield"),
    ("input_timeout", "0.5", "s: older inputs (by header stamp) stop the robot"),
    ("delay_steps", "0", "extra steps the follower holds the leader pose back"),
    ("use_sim_time", "false", ""),
    ("params_file", "", "optional YAML of further parameters for both nodes"),
]
STRINGS = {"policy_dir", "backend", "leader_namespace", "follower_namespace", "leader_odom_frame", "leader_base_frame",
           "leader_scan_frame", "follower_odom_frame", "follower_base_frame", "follower_scan_frame",
           "leader_scan_topic", "leader_odom_topic", "leader_cmd_vel_topic", "follower_scan_topic",
           "follower_odom_topic", "follower_cmd_vel_topic", "enable_topic", "estop_topic", "params_file"}
MISSION = ("gap_centre", "door_centre", "goal", "gap_width", "door_width", "world_size", "waypoints", "goal_radius",
           "odom_origin")


def _values(context) -> dict:
    """The launch arguments, typed: strings as given, the rest as YAML."""
    out = {}
    for name, _, _ in ARGUMENTS:
        text = LaunchConfiguration(name).perform(context)
        out[name] = text if name in STRINGS else yaml.safe_load(text)
    return out


def _absolute(namespace: str, name: str) -> str:
    return name if name.startswith("/") else "/" + "/".join(p for p in (namespace.strip("/"), name) if p)


def nodes(context, *args, **kwargs) -> list:
    """Both nodes from the evaluated launch arguments (empty lists are left out: ROS 2 parameters cannot
    be empty arrays in a parameter file; the node's defaults apply)."""
    a = _values(context)
    common = {"use_stamped": bool(a["use_stamped"]), "start_enabled": bool(a["start_enabled"]),
              "use_tf": bool(a["use_tf"]), "shield.enabled": bool(a["shield_enabled"]),
              "input_timeout": float(a["input_timeout"]), "use_sim_time": bool(a["use_sim_time"])}
    mission = {k: a[k] for k in MISSION if a[k] != []}
    extra = [a["params_file"]] if a["params_file"] else []
    leader = Node(
        package=PACKAGE, executable="leader", name="lfjax_leader", namespace=a["leader_namespace"], output="screen",
        parameters=[{**common, **mission, "policy_dir": a["policy_dir"], "backend": a["backend"],
                     "odom_frame": a["leader_odom_frame"], "base_frame": a["leader_base_frame"],
                     "scan_frame": a["leader_scan_frame"]}, *extra],
        remappings=[("scan", a["leader_scan_topic"]), ("odom", a["leader_odom_topic"]),
                    ("cmd_vel", a["leader_cmd_vel_topic"]), ("enable", a["enable_topic"]),
                    ("estop", a["estop_topic"]), ("follower_pose", _absolute(a["follower_namespace"], "pose"))],
    )
    follower = Node(
        package=PACKAGE, executable="follower", name="lfjax_follower", namespace=a["follower_namespace"],
        output="screen",
        parameters=[{**common, "odom_frame": a["follower_odom_frame"], "base_frame": a["follower_base_frame"],
                     "scan_frame": a["follower_scan_frame"], "use_scan": bool(a["follower_use_scan"]),
                     "delay_steps": int(a["delay_steps"]), "leader_source": "pose"}, *extra],
        remappings=[("scan", a["follower_scan_topic"]), ("odom", a["follower_odom_topic"]),
                    ("cmd_vel", a["follower_cmd_vel_topic"]), ("enable", a["enable_topic"]),
                    ("estop", a["estop_topic"]), ("leader_pose", _absolute(a["leader_namespace"], "leader_pose"))],
    )
    return [leader, follower]


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription([DeclareLaunchArgument(name, default_value=default, description=text)
                              for name, default, text in ARGUMENTS] + [OpaqueFunction(function=nodes)])
