<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>improper_ros</name>
  <version>0.1.0</version>
  <description>Learned improper mixtures of existing controllers (ACIL, ICML 2022) as a ROS 2 multiplexer.</description>
  <maintainer email="dev@improper-ros.invalid">improper_ros developers</maintainer>
  <license>Apache-2.0</license>

  <!-- every key resolves in rosdistro: test/rosdep_keys.yaml names the files and commit checked -->
  <buildtool_depend>python3-setuptools</buildtool_depend>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rosidl_runtime_py</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ros2launch</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-pybullet-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-gymnasium-pip</exec_depend>
  <!-- rosdep has no key for the `mcap` library itself; pip's mcap-ros2-support requires it -->
  <exec_depend>mcap-ros2-support</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <!-- rosdoc2 builds doc/ (doc/conf.py) with Sphinx; the pages are Markdown, read by myst-parser -->
  <doc_depend>python3-sphinx</doc_depend>
  <doc_depend>python3-myst-parser-pip</doc_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
