"""The queue demo graph for a full ROS 2 install: `ros2 launch improper_ros queue_demo.launch.py`."""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    params = str(Path(get_package_share_directory("improper_ros")) / "config" / "queue_demo.yaml")
    return LaunchDescription([
        Node(package="improper_ros", executable="queue_sim", name="queue_sim", parameters=[params]),
        Node(package="improper_ros", executable="queue_controller", name="serve0", parameters=[params]),
        Node(package="improper_ros", executable="queue_controller", name="serve1", parameters=[params]),
        Node(package="improper_ros", executable="mixer", name="mixer", parameters=[params]),
    ])
