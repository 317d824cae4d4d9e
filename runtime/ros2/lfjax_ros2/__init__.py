"""lfjax_ros2: ROS 2 nodes (Humble, Jazzy) for the lfjax leader–follower pair.

- `leader`: drives the leader with an exported lfjax policy (`lfjax_runtime.LeaderPolicy`);
- `follower`: the paper's PD law (eq. 4) behind the leader pose it receives.

Both publish zero until enabled (`enable`, std_msgs/Bool), stop on missing, stale, future-stamped or
wrong-frame inputs and on poses that are not finite or not unit quaternions, filter every command through
`lfjax_runtime.SafetyShield`, and offer `reset` (std_srvs/Trigger). `lfjax_ros2.core`,
`lfjax_ros2.follower_law` and the `*Core` classes are ROS-free; `lfjax_ros2.ros` is the only module that
imports rclpy, the message types and tf2_ros; `lfjax_ros2.standin` is a stand-in rclpy (and messages,
tf2_ros) for running the nodes without ROS.
"""

__version__ = "0.1.0"
