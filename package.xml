<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cw_ros</name>
  <version>0.1.0</version>
  <description>
    Crosswind warnings for road and rail traffic from live anemometer data: rolling wind and gust
    statistics, failure-probability surfaces per vehicle class, warning, speed-restriction and
    closure levels, storm bag replay and batch analysis.
  </description>
  <maintainer email="maintainers@cw-ros.org">cw_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_python</buildtool_depend>

  <!-- ROS runtime imports (cw_ros/nodes) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>cw_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- launch/cw_ros.launch.py, for users with a full ROS 2 installation -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <!-- Python runtime imports with rosdep keys -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- pip-only runtime imports (numba, PyWavelets, rosbags, mcap; dask/distributed for a
       surface build on a Dask cluster, tqdm for its progress bar, both optional): see README,
       "Dependencies" -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <!-- pip-only test tools (mcap-ros2-support, ruff): see README, "Dependencies" -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
