"""path_follower: a base controller for a differential-drive robot (policies/path_followers.py) as a ROS node.

Reads `odom` (nav_msgs/Odometry: the pose in the course's frame) and `course` (nav_msgs/Path,
transient local), and publishes `controllers/<controller_name>/command` (geometry_msgs/TwistStamped,
Twist with `use_stamped: false`) on its own timer at `rate_hz` on the node's clock (sim time under
use_sim_time), never synchronised with the simulator or the mixer: each command is computed from
the newest odometry. Before both an odometry and a course have arrived it publishes nothing.

`method` picks the follower: pure_pursuit (`speed`, `lookahead`) or stanley (`speed`, `gain`,
`time_constant`). Non-finite odometry and a course of fewer than 3 points are ignored with a
warning.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry, Path
from rcl_interfaces.msg import FloatingPointRange
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from improper_ros.envs.courses import course_from_points
from improper_ros.nodes.checked_parameters import CheckedParameters
from improper_ros.nodes.node_main import run_node
from improper_ros.nodes.parameter_declaration import declare
from improper_ros.policies.path_followers import FOLLOWER_METHODS, FollowerSpec

ODOMETRY = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
COMMANDS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)


def _range(low: float, high: float) -> list[FloatingPointRange]:
    return [FloatingPointRange(from_value=low, to_value=high, step=0.0)]


def _yaw(q: Any) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class PathFollowerNode(CheckedParameters, Node):
    def __init__(self) -> None:
        super().__init__("path_follower")
        d = self._declare
        d("controller_name", "follower", "publishes controllers/<name>/command")
        d("method", "pure_pursuit", "the follower", choices=FOLLOWER_METHODS)
        d("speed", 1.5, "forward speed it drives at (m/s)", _range(0.01, 10.0))
        d("lookahead", 1.0, "pure_pursuit: distance along the course to the goal point (m)", _range(0.05, 20.0))
        d("gain", 1.0, "stanley: cross-track gain k in atan(k cte / (softening + v))", _range(0.0, 100.0))
        d("time_constant", 0.3, "stanley: omega = steering angle / time_constant (s)", _range(0.01, 10.0))
        d("rate_hz", 30.0, "commands per second on the node's clock", _range(0.1, 1000.0))
        d("use_stamped", True, "publish TwistStamped (true) or Twist (false)")
        d("base_frame", "base_link", "frame_id of the TwistStamped commands")

        p = self._value
        name = p("controller_name")
        self.spec = FollowerSpec(name, p("method"), p("speed"), p("lookahead"), p("gain"), p("time_constant"))
        self.stamped = bool(p("use_stamped"))
        self.follower = None
        self.pose: tuple[float, float, float] | None = None
        self.published = 0
        self.command_pub = self.create_publisher(TwistStamped if self.stamped else Twist,
                                                 f"controllers/{name}/command", COMMANDS)
        self.create_subscription(Odometry, "odom", self._on_odom, ODOMETRY)
        self.create_subscription(Path, "course", self._on_course, LATCHED)
        self.create_timer(1.0 / p("rate_hz"), self._on_timer)

    def _declare(self, name: str, default: Any, description: str, *ranges: Any, **options: Any) -> None:
        # the follower is built once: a change needs a restart
        declare(self, name, default, description, *ranges, read_only=True, **options)

    def _value(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _on_course(self, msg: Path) -> None:
        points = np.array([[pose.pose.position.x, pose.pose.position.y] for pose in msg.poses], dtype=float)
        try:
            course = course_from_points(points.reshape(-1, 2), name="received")
        except ValueError as error:
            self.get_logger().warning(f"ignoring the course: {error}")
            return
        if self.follower is None:
            self.follower = self.spec.build(course)
        else:
            self.follower.set_course(course)
        self.get_logger().info(f"course of {len(msg.poses)} poses, {course.length:.1f} m")

    def _on_odom(self, msg: Odometry) -> None:
        pose = (msg.pose.pose.position.x, msg.pose.pose.position.y, _yaw(msg.pose.pose.orientation))
        if not all(math.isfinite(v) for v in pose):
            self.get_logger().warning("ignoring non-finite odometry", throttle_duration_sec=5.0)
            return
        self.pose = pose

    def _on_timer(self) -> None:
        if self.follower is None or self.pose is None:
            return
        v, omega = self.follower.command(*self.pose)
        twist = Twist()
        twist.linear.x, twist.angular.z = float(v), float(omega)
        if self.stamped:
            msg = TwistStamped(twist=twist)
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.header.frame_id = self._value("base_frame")
            self.command_pub.publish(msg)
        else:
            self.command_pub.publish(twist)
        self.published += 1


def main(args: list[str] | None = None) -> None:
    run_node(PathFollowerNode, args)


if __name__ == "__main__":
    main()
