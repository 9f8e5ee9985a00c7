"""diffdrive_sim: the pybullet differential-drive robot on a course (envs/diffdrive.py) as a ROS simulator.

Input: `cmd_vel`, geometry_msgs/TwistStamped (Twist with `use_stamped: false`): linear.x and
angular.z, followed within the velocity and acceleration limits. A command older than
`cmd_vel_timeout` sim seconds is dropped and the robot brakes to rest, as a robot's base driver does.

Time: physics runs at the env's fixed step (1/240 s). The simulator owns sim time and paces it
against the wall clock at `real_time_factor` (sim seconds per wall second; 0 runs as fast as it
can). Every 1 / `state_rate_hz` sim seconds it publishes, in this order:

- `reward` (std_msgs/Float64): the mean of the physics steps' rewards since the last publication;
- `done` (std_msgs/Bool), only when it is true: the robot left the track, or reached the end of an
  open course, since the last publication (it has been put back at the start, at rest). An event,
  not a stream: a false said nothing to the mixer's tick window, and cost a message to every reader
  each period;
- `odom` (nav_msgs/Odometry), frame `odom_frame` -> `base_frame`: the pose and the body-frame twist,
  with a planar robot's covariances (x, y, yaw small; z, roll, pitch 1e6: not measured);
- `state` (std_msgs/Float64MultiArray, labelled cross_track_error, heading_error, speed, yaw_rate,
  curvature_ahead);
- `/clock` (rosgraph_msgs/Clock) with the new sim time, last: a sim-time timer that fires at that
  time (a follower's command, the mixer's tick) then finds the state of that time already
  delivered, and the mixer's tick window holds the rewards of the periods its tick decided, as the
  in-process twin (envs/diffdrive_mixing.py) has them. With the clock first, every timer computed
  from the state one period old and every tick was paired with the previous period's reward.

The simulator's own ROS clock stays on steady time: a `use_sim_time: true` given to every node of a
launch is turned off here (the simulator would subscribe to its own /clock, a callback per period for
nothing).

The course is the built-in `course`, or a team's own from `course_file` (a YAML or CSV of x, y
waypoints, envs/course_file.py; a bad file is a start-up error naming the parameter). It goes out
once as `course` (nav_msgs/Path in `odom_frame`, transient local, so a follower started later still
gets it); a closed course's path ends with its first pose again, an open one's does not.
`stop_after` > 0 ends the run after that many sim seconds (with
`exit_when_done` the process exits); the run's |cte|, departures, laps, sim seconds per wall
second and the messages published per topic are logged then, or at shutdown.

Start: the first publication (the state at 0 s) waits for `paused` to be false and for the
publishers to match the graph's subscriptions (nodes/start_gate.py), so a recorder started beside
the simulator holds the run from its start. Every second, and once more when the run is finished,
`/diagnostics` carries the simulator's status (nodes/publication_counts.py): messages published per
topic, sim seconds run and wall seconds taken since the first publication.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry, Path
from rcl_interfaces.msg import FloatingPointRange
from rclpy.clock import Clock as SteadyClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Bool, Float64, Float64MultiArray

from improper_ros.envs.course_file import ALLOWED as COURSE_FILE_ALLOWED
from improper_ros.envs.course_file import course_file_problem
from improper_ros.envs.courses import COURSES
from improper_ros.nodes.checked_parameters import CheckedParameters
from improper_ros.nodes.hot_path import enable_hot_path
from improper_ros.nodes.message_adapters import LabelledArray
from improper_ros.nodes.node_main import run_node
from improper_ros.nodes.parameter_declaration import declare
from improper_ros.nodes.publication_counts import RECORDED_QOS, CountedPublisher, simulator_status
from improper_ros.nodes.start_gate import StartGate

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
# a late subscriber (a follower, the recorder) still gets the course
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
COMMANDS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
UNMEASURED = 1e6  # covariance of what a planar odometry does not measure


def _range(low: float, high: float) -> list[FloatingPointRange]:
    return [FloatingPointRange(from_value=low, to_value=high, step=0.0)]


def _quaternion_z(yaw: float) -> tuple[float, float]:
    return math.sin(yaw / 2.0), math.cos(yaw / 2.0)


class DiffDriveSimNode(CheckedParameters, Node):
    def __init__(self) -> None:
        super().__init__("diffdrive_sim")
        d = self._declare
        d("course", "chicane", "the built-in course to follow (course_file replaces it)", choices=COURSES)
        d("course_file", "", "a YAML or CSV file of x, y waypoints: a course of one's own; empty: `course`",
          check=course_file_problem, constraints=f"empty or {COURSE_FILE_ALLOWED}")
        d("real_time_factor", 1.0, "sim seconds per wall second; 0: as fast as possible", _range(0.0, 1000.0))
        d("state_rate_hz", 60.0, "clock, odom, state, reward and done publications per sim second",
          _range(1.0, 240.0))
        d("use_stamped", True, "cmd_vel is TwistStamped (true) or Twist (false)")
        d("cmd_vel_timeout", 0.5, "brake to rest when the newest cmd_vel is older than this (sim s)",
          _range(0.01, 60.0))
        d("max_speed", 2.0, "|v| limit (m/s)", _range(0.01, 10.0))
        d("max_yaw_rate", 3.0, "|omega| limit (rad/s)", _range(0.01, 20.0))
        d("max_acceleration", 2.0, "|dv/dt| limit (m/s^2)", _range(0.01, 100.0))
        d("max_yaw_acceleration", 8.0, "|domega/dt| limit (rad/s^2)", _range(0.01, 1000.0))
        d("departure_distance", 1.0, "|cross-track error| that counts as leaving the track (m)", _range(0.01, 100.0))
        d("departure_penalty", 10.0, "subtracted from the reward of the step that leaves the track",
          _range(0.0, 1e6))
        d("heading_weight", 0.1, "reward = -|cte| - heading_weight |heading error|", _range(0.0, 100.0))
        d("odom_frame", "odom", "frame of odom's pose and of the course")
        d("base_frame", "base_link", "odom's child frame")
        d("stop_after", 0.0, "end the run after this many sim seconds; 0 runs forever", _range(0.0, 1e9))
        d("exit_when_done", True, "exit the process once stop_after is reached")
        d("gui", False, "open the pybullet GUI")

        # imported once the parameters passed: pybullet prints its build banner on import
        from improper_ros.envs.diffdrive import STATE_LABELS, DiffDriveConfig, DiffDriveEnv

        p = self._value
        self.env = DiffDriveEnv(DiffDriveConfig(
            course=p("course"), course_file=p("course_file"), max_speed=p("max_speed"), max_yaw_rate=p("max_yaw_rate"),
            max_acceleration=p("max_acceleration"), max_yaw_acceleration=p("max_yaw_acceleration"),
            departure_distance=p("departure_distance"), departure_penalty=p("departure_penalty"),
            heading_weight=p("heading_weight"), gui=p("gui"),
        ))
        self.labels = STATE_LABELS
        dt = self.env.config.physics_dt
        self.steps_per_state = max(1, int(round(1.0 / (p("state_rate_hz") * dt))))
        self.rtf = float(p("real_time_factor"))
        self.stop_after = float(p("stop_after"))
        self.cmd_vel_timeout = float(p("cmd_vel_timeout"))
        self.odom_frame, self.base_frame = p("odom_frame"), p("base_frame")
        self.last_command_time = -math.inf
        self.finished = False
        self.finished_at = 0.0
        self.rejected_commands = 0

        counted = CountedPublisher.create
        self.clock_pub = counted(self, Clock, "/clock", RELIABLE)
        self.reward_pub = counted(self, Float64, "reward", RECORDED_QOS)
        self.done_pub = counted(self, Bool, "done", RECORDED_QOS)
        self.odom_pub = counted(self, Odometry, "odom", RECORDED_QOS)
        self.state_pub = counted(self, Float64MultiArray, "state", RECORDED_QOS)
        self.course_pub = counted(self, Path, "course", LATCHED)
        self.status_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.published = [self.clock_pub, self.odom_pub, self.state_pub, self.reward_pub, self.done_pub,
                          self.course_pub]
        command_type = TwistStamped if p("use_stamped") else Twist
        # cmd_vel and the stepping timer on node_main's lean loop (hot_path): one wait set of two entities
        hot_path = enable_hot_path(self)
        self.create_subscription(command_type, "cmd_vel", self._on_cmd_vel, COMMANDS, callback_group=hot_path)
        self.state_msg = LabelledArray()
        self.clock_msg, self.reward_msg, self.done_msg, self.odom_msg = Clock(), Float64(), Bool(), Odometry()
        self.odom_msg.header.frame_id, self.odom_msg.child_frame_id = self.odom_frame, self.base_frame
        self.odom_msg.pose.covariance = _planar_covariance(1e-4, 1e-4, 1e-3)
        self.odom_msg.twist.covariance = _planar_covariance(1e-3, 1e-3, 1e-3)
        # latched: a follower gets it whenever it joins, so it need not wait for the start
        self.course_pub.publish(self._course_message())
        self.gate = StartGate(self, self.published[:-1], self._start)
        self.wall_start = self.sim_start = self.run_wall_start = 0.0
        # the simulator makes /clock: under use_sim_time its own ROS clock would wait for itself, and a
        # subscription to its own clock would cost a callback per state period for nothing
        self.steady = SteadyClock(clock_type=ClockType.STEADY_TIME)
        if self.get_parameter("use_sim_time").value:
            self.set_parameters([Parameter("use_sim_time", value=False)])
        # polled at twice the state rate in wall time; flat out (real_time_factor 0) as often as it can
        period = 0.5 / p("state_rate_hz") / self.rtf if self.rtf > 0.0 else 0.0
        self.create_timer(period, self._advance, clock=self.steady, callback_group=hot_path)
        self.create_timer(1.0, self._publish_status, clock=self.steady)

    def _start(self) -> None:
        self._publish()  # the state at 0 s
        self.wall_start, self.sim_start = time.monotonic(), self.env.time
        self.run_wall_start = self.wall_start
        self.get_logger().info("publishers matched: the clock starts")

    def _declare(self, name: str, default: Any, description: str, *ranges: Any, **options: Any) -> None:
        # every simulator parameter needs a restart to take effect
        declare(self, name, default, description, *ranges, read_only=True, **options)

    def _value(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _course_message(self) -> Path:
        path = Path()
        path.header.frame_id = self.odom_frame
        course = self.env.course
        points, headings = course.points, course.headings
        if course.closed:  # the path closes on its first pose: a follower reads it as a loop
            points, headings = np.vstack([points, points[:1]]), np.r_[headings, headings[:1]]
        for (x, y), heading in zip(points, headings, strict=True):
            pose = PoseStamped()
            pose.header.frame_id = self.odom_frame
            pose.pose.position.x, pose.pose.position.y = float(x), float(y)
            pose.pose.orientation.z, pose.pose.orientation.w = _quaternion_z(float(heading))
            path.poses.append(pose)
        return path

    def _on_cmd_vel(self, msg: Twist | TwistStamped) -> None:
        twist = msg.twist if isinstance(msg, TwistStamped) else msg
        v, omega = twist.linear.x, twist.angular.z
        if not (math.isfinite(v) and math.isfinite(omega)):
            self.rejected_commands += 1
            self.get_logger().warning(f"ignoring non-finite cmd_vel ({v}, {omega})", throttle_duration_sec=5.0)
            return
        self.env.set_command(v, omega)
        self.last_command_time = self.env.time

    def _advance(self) -> None:
        # one state period per callback: the executor delivers cmd_vel between periods, so a simulator
        # that falls behind runs slower than real_time_factor rather than in bursts on stale commands
        if self.finished or not self.gate.open():
            return
        period = self.steps_per_state * self.env.config.physics_dt
        if self.rtf > 0.0:
            behind = self.sim_start + self.rtf * (time.monotonic() - self.wall_start) - self.env.time
            if behind < period - 1e-12:
                return
            if behind > 1.0:
                # more than a sim second behind: rebase rather than run flat out to catch up
                self.wall_start, self.sim_start = time.monotonic(), self.env.time
        self._state_period()
        if self.stop_after and self.env.time >= self.stop_after - 1e-9:
            self.finished = True
            self.finished_at = time.monotonic()
            self._log_stats()
            self._publish_status()

    def _state_period(self) -> None:
        total, departed = 0.0, False
        for _ in range(self.steps_per_state):
            if self.env.time - self.last_command_time > self.cmd_vel_timeout:
                self.env.set_command(0.0, 0.0)
            result = self.env.step()
            total += result.reward
            departed |= result.departed or result.reached_end
            if result.departed or result.reached_end:
                self.last_command_time = -math.inf
        self.reward_msg.data = total / self.steps_per_state
        self.done_msg.data = departed
        self._publish(with_reward=True)

    def _publish(self, with_reward: bool = False) -> None:
        nanoseconds = round(self.env.time * 1e9)
        stamp = self.clock_msg.clock
        stamp.sec, stamp.nanosec = divmod(nanoseconds, 1_000_000_000)
        if with_reward:
            self.reward_pub.publish(self.reward_msg)
            if self.done_msg.data:
                self.done_pub.publish(self.done_msg)
        x, y, yaw = self.env.pose()
        speed, yaw_rate = self.env.velocity()
        odom = self.odom_msg
        odom.header.stamp = stamp
        odom.pose.pose.position.x, odom.pose.pose.position.y = x, y
        odom.pose.pose.orientation.z, odom.pose.pose.orientation.w = _quaternion_z(yaw)
        odom.twist.twist.linear.x, odom.twist.twist.angular.z = speed, yaw_rate
        self.odom_pub.publish(odom)
        self.state_pub.publish(self.state_msg.fill([float(v) for v in self.env.tracking_state()], self.labels))
        self.clock_pub.publish(self.clock_msg)  # last: see the module docstring

    def _wall_seconds(self) -> float:
        if not self.gate.started:
            return 0.0
        return (self.finished_at if self.finished else time.monotonic()) - self.run_wall_start

    def _publish_status(self) -> None:
        wall = self._wall_seconds()
        phase = "finished" if self.finished else self.gate.phase()
        status = simulator_status(self.get_fully_qualified_name(), self.published, phase, {
            "sim_seconds": repr(self.env.time), "wall_seconds": repr(wall)})
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.clock_msg.clock
        self.status_pub.publish(array)

    def _log_stats(self) -> None:
        stats = self.env.stats
        wall = self._wall_seconds()
        counts = ", ".join(f"{p.topic} {p.count}" for p in self.published)
        self.get_logger().info(
            f"{'finished' if self.finished else 'stopped'} at {self.env.time:.1f} sim s: "
            f"mean |cte| {stats.mean_abs_cte:.4f} m, "
            f"max {stats.max_abs_cte:.3f} m, "
            f"{stats.departures} departures, {len(stats.lap_times)} laps; {self.env.time / max(wall, 1e-9):.2f} sim s "
            f"per wall s; published {counts}"
        )

    def done(self) -> bool:
        return self.finished and self._value("exit_when_done") and time.monotonic() - self.finished_at > 0.5

    def destroy_node(self) -> None:
        if not self.finished:
            self._log_stats()
        self.env.close()
        super().destroy_node()


def _planar_covariance(x: float, y: float, yaw: float) -> list[float]:
    """6 x 6 row-major diagonal covariance of x, y, z, roll, pitch, yaw; a planar robot measures x, y, yaw."""
    diagonal = [x, y, UNMEASURED, UNMEASURED, UNMEASURED, yaw]
    return [diagonal[i] if i == j else 0.0 for i in range(6) for j in range(6)]


def main(args: list[str] | None = None) -> None:
    run_node(DiffDriveSimNode, args, done=DiffDriveSimNode.done)


if __name__ == "__main__":
    main()
