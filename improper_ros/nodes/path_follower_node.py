"""path_follower: a base controller for a differential-drive robot (policies/path_followers.py) as a ROS node.

Reads `odom` (nav_msgs/Odometry: the pose in the course's frame) and `course` (nav_msgs/Path,
transient local), and publishes `controllers/<controller_name>/command` (geometry_msgs/TwistStamped,
Twist with `use_stamped: false`) on its own timer at `rate_hz` on the node's clock (sim time under
use_sim_time), never synchronised with the simulator or the mixer: each command is computed from
the newest odometry. Before both an odometry and a course have arrived it publishes nothing, and says
once at start-up that it waits for them (and once when it starts publishing).

`method` picks the follower: pure_pursuit (`speed`, `lookahead`) or stanley (`speed`, `gain`,
`time_constant`). Non-finite odometry and a course of fewer than 3 points are ignored with a
warning. A received path that ends on its first pose is a closed course, else an open one.

`course_file` (a YAML or CSV of x, y waypoints, envs/course_file.py) gives the follower its own
course instead of the `course` topic, as a robot loads its route; a bad file is a start-up error
naming the parameter.
"""

from __future__ import annotations

import math
import pathlib
from typing import Any

import numpy as np
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry, Path
from rcl_interfaces.msg import FloatingPointRange
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from improper_ros.envs.course_file import ALLOWED as COURSE_FILE_ALLOWED
from improper_ros.envs.course_file import course_file_problem, load_course_file
from improper_ros.envs.courses import course_from_points
from improper_ros.nodes.checked_parameters import CheckedParameters
from improper_ros.nodes.hot_path import enable_hot_path
from improper_ros.nodes.node_main import run_node
from improper_ros.nodes.parameter_declaration import declare
from improper_ros.nodes.publication_counts import RECORDED_QOS
from improper_ros.policies.path_followers import FOLLOWER_METHODS, FollowerSpec

# sensor-data QoS, as odometry readers have it: the newest pose is all a follower reads, and a reliable
# reader of a 60 Hz stream costs the simulator an acknowledgement per message (measured: about half its
# wake-ups with three followers)
ODOMETRY = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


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
        d("course_file", "", "a YAML or CSV file of x, y waypoints to follow instead of the `course` topic",
          check=course_file_problem, constraints=f"empty or {COURSE_FILE_ALLOWED}")

        p = self._value
        name = p("controller_name")
        self.spec = FollowerSpec(name, p("method"), p("speed"), p("lookahead"), p("gain"), p("time_constant"))
        self.stamped = bool(p("use_stamped"))
        self.base_frame = p("base_frame")
        self.follower = None
        self.pose: tuple[float, float, float] | None = None
        self.published = 0
        self.command_pub = self.create_publisher(TwistStamped if self.stamped else Twist,
                                                 f"controllers/{name}/command", RECORDED_QOS)
        # the command timer and (under use_sim_time) /clock on node_main's lean loop (hot_path); odometry is
        # taken when the timer fires (the newest, depth 1), not on each message
        self.hot_path = enable_hot_path(self)
        self.odometry = odometry = self.hot_path.poll(
            self.create_subscription(Odometry, "odom", self._on_odom, ODOMETRY, callback_group=self.hot_path))
        if p("course_file"):
            course = load_course_file(pathlib.Path(p("course_file")))
            self.follower = self.spec.build(course)
            self.get_logger().info(f"course {course.name} from {p('course_file')}: {course.length:.1f} m, "
                                   f"{'closed' if course.closed else 'open'}")
            waiting_for = f"odometry on {odometry.topic_name}: nothing is published on {{}} until it has arrived"
        else:
            course_topic = self.create_subscription(Path, "course", self._on_course, LATCHED).topic_name
            waiting_for = (f"odometry on {odometry.topic_name} and a course on {course_topic}: nothing is published "
                           "on {} until both have arrived")
        self.create_timer(1.0 / p("rate_hz"), self._on_timer, callback_group=self.hot_path)
        # said once: a follower that publishes nothing would otherwise look hung
        self.get_logger().info("waiting for " + waiting_for.format(self.command_pub.topic_name))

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
        self.hot_path.take_polled(self.odometry)
        if self.follower is None or self.pose is None:
            return
        v, omega = self.follower.command(*self.pose)
        twist = Twist()
        twist.linear.x, twist.angular.z = float(v), float(omega)
        if self.stamped:
            msg = TwistStamped(twist=twist)
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.header.frame_id = self.base_frame
            self.command_pub.publish(msg)
        else:
            self.command_pub.publish(twist)
        if self.published == 0:
            self.get_logger().info(f"odometry and course received: publishing on {self.command_pub.topic_name}")
        self.published += 1


def main(args: list[str] | None = None) -> None:
    run_node(PathFollowerNode, args)


if __name__ == "__main__":
    main()
