"""path_follower publishes nothing before it has odometry and a course; it says so once, naming both
topics and its command topic, instead of sitting silent. Once both arrive it publishes, and says that once.

A real path_follower process over DDS; the test publishes the course (transient local, as diffdrive_sim
does) and odometry, and listens on the follower's command topic.
"""

from __future__ import annotations

import time
from pathlib import Path as FilePath

import pytest
from requirements import require

rclpy = require("rclpy")
from geometry_msgs.msg import PoseStamped, TwistStamped  # noqa: E402
from nav_msgs.msg import Odometry, Path  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

from improper_ros.experiments.demos.ros_processes import NodeProcess  # noqa: E402

pytestmark = pytest.mark.ros

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
WAITING = "waiting for odometry on /odom and a course on /course"
PUBLISHING = "odometry and course received: publishing on /controllers/pp/command"


def _log_lines(path: FilePath) -> list[str]:
    return path.read_text().splitlines() if path.exists() else []


def _wait_for(condition, seconds: float, spin=None) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if condition():
            return True
        if spin is not None:
            spin()
        else:
            time.sleep(0.05)
    return condition()


def test_the_follower_says_once_what_it_waits_for_then_publishes(ros_domain_id: int, tmp_path: FilePath) -> None:
    log = tmp_path / "follower.log"
    follower = NodeProcess("path_follower_node", ["-p", "controller_name:=pp"], ros_domain_id, log)
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        assert _wait_for(lambda: any(WAITING in line for line in _log_lines(log)), 20.0), log.read_text()
        waiting = [line for line in _log_lines(log) if WAITING in line]
        assert len(waiting) == 1 and "nothing is published on /controllers/pp/command" in waiting[0], waiting
        node = rclpy.create_node("course_and_odometry", context=context)
        commands: list[TwistStamped] = []
        node.create_subscription(TwistStamped, "controllers/pp/command", commands.append, RELIABLE)
        course = Path()
        course.header.frame_id = "odom"
        for x, y in [(0.0, 0.0), (5.0, 0.0), (10.0, 0.0), (15.0, 0.0)]:
            pose = PoseStamped()
            pose.pose.position.x, pose.pose.position.y = x, y
            course.poses.append(pose)
        node.create_publisher(Path, "course", LATCHED).publish(course)
        odometry = node.create_publisher(Odometry, "odom", RELIABLE)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)

        def spin() -> None:
            odometry.publish(Odometry())  # at the origin, facing along the course
            executor.spin_once(timeout_sec=0.05)

        assert _wait_for(lambda: len(commands) >= 3, 20.0, spin), log.read_text()
        assert commands[-1].twist.linear.x > 0.0  # it drives along the course
        assert _wait_for(lambda: any(PUBLISHING in line for line in _log_lines(log)), 5.0), log.read_text()
        lines = _log_lines(log)
        assert sum(WAITING in line for line in lines) == 1, lines
        assert sum(PUBLISHING in line for line in lines) == 1, lines
        assert follower.alive()
    finally:
        rclpy.try_shutdown(context=context)
        assert follower.stop() == 0, log.read_text()
