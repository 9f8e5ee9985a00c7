"""The cartpole demo graph for a full ROS 2 install: `ros2 launch improper_ros cartpole_demo.launch.py`."""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    params = str(Path(get_package_share_directory("improper_ros")) / "config" / "cartpole_demo.yaml")
    return LaunchDescription([
        Node(package="improper_ros", executable="cartpole_sim", name="cartpole_sim", parameters=[params]),
        Node(package="improper_ros", executable="lqr_controller", name="k1", parameters=[params]),
        Node(package="improper_ros", executable="lqr_controller", name="k2", parameters=[params]),
        Node(package="improper_ros", executable="mixer", name="mixer", parameters=[params]),
    ])
