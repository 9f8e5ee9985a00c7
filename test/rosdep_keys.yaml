# The rosdep keys package.xml may use, as rosdep resolves them for ROS 2 Jazzy on Ubuntu.
# Source: github.com/ros/rosdistro at commit 8468e88ccd523427f9131e39d2af0938f1c298b2 (2026-08-22):
#   system keys from rosdep/python.yaml (none of ours is in rosdep/base.yaml), with their ubuntu rule;
#   ROS package keys from jazzy/distribution.yaml, with the repository that releases them.
# To recheck: git show <commit>:rosdep/python.yaml | grep -A8 '^<key>:' ; the same for
# jazzy/distribution.yaml. Keys that do not exist there: python3-pybullet (use python3-pybullet-pip),
# python3-mcap / python3-mcap-pip (none; mcap-ros2-support pip-installs mcap as its dependency).
source:
  repository: ros/rosdistro
  commit: 8468e88ccd523427f9131e39d2af0938f1c298b2
  files: [rosdep/python.yaml, rosdep/base.yaml, jazzy/distribution.yaml]
system:  # key: what it installs on ubuntu
  python3-setuptools: apt python3-setuptools
  python3-numpy: apt python3-numpy
  python3-scipy: apt python3-scipy
  python3-matplotlib: apt python3-matplotlib
  python3-yaml: apt python3-yaml
  python3-tqdm: apt python3-tqdm
  python3-pybullet-pip: pip pybullet
  python3-gymnasium-pip: pip gymnasium
  python3-rosbags-pip: pip rosbags
  mcap-ros2-support: pip mcap-ros2-support
  python3-pytest: apt python3-pytest
  python3-hypothesis: apt python3-hypothesis
  python3-sphinx: apt python3-sphinx
  python3-myst-parser-pip: pip myst-parser
ros_packages:  # package: repository in jazzy/distribution.yaml
  rclpy: rclpy
  ament_index_python: ament_index
  rosidl_runtime_py: rosidl_runtime_py
  builtin_interfaces: rcl_interfaces
  rcl_interfaces: rcl_interfaces
  rosgraph_msgs: rcl_interfaces
  lifecycle_msgs: rcl_interfaces
  std_msgs: common_interfaces
  std_srvs: common_interfaces
  sensor_msgs: common_interfaces
  geometry_msgs: common_interfaces
  nav_msgs: common_interfaces
  diagnostic_msgs: common_interfaces
  launch: launch
  launch_ros: launch_ros
  ros2launch: launch_ros
# top-level Python import -> the key that provides it (checked against every import of the package)
imports:
  rclpy: rclpy
  ament_index_python: ament_index_python
  rosidl_runtime_py: rosidl_runtime_py
  builtin_interfaces: builtin_interfaces
  rcl_interfaces: rcl_interfaces
  rosgraph_msgs: rosgraph_msgs
  lifecycle_msgs: lifecycle_msgs
  std_msgs: std_msgs
  std_srvs: std_srvs
  sensor_msgs: sensor_msgs
  geometry_msgs: geometry_msgs
  nav_msgs: nav_msgs
  diagnostic_msgs: diagnostic_msgs
  launch: launch
  launch_ros: launch_ros
  setuptools: python3-setuptools
  numpy: python3-numpy
  scipy: python3-scipy
  matplotlib: python3-matplotlib
  yaml: python3-yaml
  tqdm: python3-tqdm
  pybullet: python3-pybullet-pip
  pybullet_data: python3-pybullet-pip  # the same pip package as pybullet
  rosbags: python3-rosbags-pip
  zstandard: mcap-ros2-support  # through mcap, which needs it for zstd chunks
  lz4: mcap-ros2-support  # through mcap (and rosbags), for lz4 chunks
  gymnasium: python3-gymnasium-pip
  mcap: mcap-ros2-support
  mcap_ros2: mcap-ros2-support
  pytest: python3-pytest
  hypothesis: python3-hypothesis
  sphinx: python3-sphinx
  docutils: python3-sphinx  # Sphinx's own dependency
  myst_parser: python3-myst-parser-pip
# imports with no rosdep key at that commit: pip installs them (requirements.txt, setup.py's extras),
# and no node imports them (the research tools only: the trial engine)
pip_only:
  distributed: dask[distributed]
  dask: dask[distributed]  # the trial engine's dask.config
  torch: torch  # setup.py's bench extra (CPU wheel): PPO beside the package's learners
  stable_baselines3: stable-baselines3  # the bench extra too
