<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>lfjax_ros2</name>
  <version>0.1.0</version>
  <description>
    ROS 2 nodes for the lfjax leader-follower pair: the leader driven by an exported lfjax policy
    (lfjax_runtime, numpy only), the follower by the paper's PD law; both behind an enable topic, a reset
    service, stamp-based staleness checks and the lfjax_runtime safety shield.
  </description>
  <maintainer email="lfjax-maintainers@example.com">lfjax maintainers</maintainer>
  <license>MIT</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <!-- lfjax_runtime (runtime/ of the lfjax repository) has no rosdep key: pip install it (runtime/README.md) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
