"""An independent listener of the robot graph's track, and one run of the graph measured by it.

TrackingListener takes the course (nav_msgs/Path, transient local), odom and done on its own context,
and measures the cross-track error of every odom message stamped in [t0 + warmup, t0 + warmup + window)
sim seconds by projecting its position onto the received course, where t0 is the stamp of the first odom
message moving faster than MOVING: the robot's start, so that every run measures the same stretch of
course whatever its start-up took. Departures are the `done` messages that were true in the window.
run_graph starts diffdrive_sim, the followers and (unless the follower drives alone) the mixer as
processes on a private ROS domain, on sim time, and returns the listener's numbers: what
bench/robot_transparency.py and bench/robot_learning_ros.py measure.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from improper_ros.envs.courses import course_from_points
from improper_ros.experiments.demos.ros_processes import NodeProcess, package_config, stop_all

FOLLOWERS = ("short_lookahead", "long_lookahead", "careful")
MOVING = 0.1  # m/s: the robot has started
START_GRACE = 30.0  # sim seconds the simulator runs past warmup + window, for a late start
JUMP = 0.5  # m between two odom messages (at most 2 m/s at 60 Hz: 0.03 m): the robot was reset


@dataclass
class Tracking:
    mean_abs_cte: float
    max_abs_cte: float
    departures: int
    odom_messages: int
    sim_seconds: float  # from the first to the last odom stamp in the window
    moved_at: float  # t0, sim seconds: the window starts --warmup after it
    wall_seconds: float  # the whole run, start-up included


class TrackingListener:
    """course and odom (and done) in this process, on its own context and executor thread."""

    def __init__(self, domain_id: int, warmup: float, window: float) -> None:
        import rclpy
        from nav_msgs.msg import Odometry
        from nav_msgs.msg import Path as PathMsg
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Bool

        reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.warmup, self.window = warmup, window
        self.moved_at: float | None = None  # t0: the first odom stamp moving faster than MOVING
        self.lock = threading.Lock()
        self.course_points: np.ndarray | None = None
        self.odom: list[tuple[float, float, float]] = []  # (sim stamp, x, y)
        self.done: list[float] = []  # sim time (latest odom stamp) of each true done
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("transparency_listener", context=self.context)
        self.node.create_subscription(PathMsg, "course", self._on_course, latched)
        self.node.create_subscription(Odometry, "odom", self._on_odom, reliable)
        self.node.create_subscription(Bool, "done", self._on_done, reliable)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _on_course(self, msg: Any) -> None:
        with self.lock:
            self.course_points = np.array([[p.pose.position.x, p.pose.position.y] for p in msg.poses])

    def _on_odom(self, msg: Any) -> None:
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        with self.lock:
            self.odom.append((stamp, msg.pose.pose.position.x, msg.pose.pose.position.y))
            if self.moved_at is None and msg.twist.twist.linear.x > MOVING:
                self.moved_at = stamp

    @property
    def start(self) -> float:
        return math.inf if self.moved_at is None else self.moved_at + self.warmup

    @property
    def end(self) -> float:
        return self.start + self.window

    def _on_done(self, msg: Any) -> None:
        if msg.data:
            with self.lock:
                self.done.append(self.odom[-1][0] if self.odom else 0.0)

    def latest_stamp(self) -> float:
        with self.lock:
            return self.odom[-1][0] if self.odom else -math.inf

    def tracking(self, wall_seconds: float) -> Tracking:
        with self.lock:
            points, odom, done = self.course_points, np.array(self.odom), list(self.done)
        if points is None or odom.size == 0:
            raise RuntimeError("the listener received no course or no odom")
        course = course_from_points(points)
        inside = odom[(odom[:, 0] >= self.start) & (odom[:, 0] < self.end)]
        if len(inside) == 0:
            raise RuntimeError(f"no odom stamped in [{self.start}, {self.end}) sim s")
        index, errors, previous = None, [], None
        for _, x, y in odom[odom[:, 0] < self.end]:  # projected from the start: the index follows the robot
            position = np.array([x, y])
            if previous is not None and np.linalg.norm(position - previous) > JUMP:
                index = None  # a departure put the robot back at the start: search the whole course
            index, cte = course.project(position, index)
            errors.append(cte)
            previous = position
        errors = np.abs(np.array(errors)[odom[:, 0][odom[:, 0] < self.end] >= self.start])
        departures = sum(self.start <= t < self.end for t in done)
        return Tracking(float(errors.mean()), float(errors.max()), int(departures), len(inside),
                        float(inside[-1, 0] - inside[0, 0]), float(self.moved_at), wall_seconds)

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self.thread.join(timeout=5)


def run_graph(course: str, follower: str | None, mixer_args: Sequence[str] | None, domain_id: int, logs: Path,
              warmup: float, window: float, real_time_factor: float, config: str = "robot_demo.yaml") -> Tracking:
    """One run of `config`'s graph on `course`: `follower` alone, its command straight onto cmd_vel
    (mixer_args None), or every follower and the mixer with `config`'s parameters and `mixer_args` over them."""
    logs.mkdir(parents=True, exist_ok=True)
    params = ["--params-file", str(package_config(config)), "-p", "use_sim_time:=true"]
    processes: list[NodeProcess] = []
    listener = TrackingListener(domain_id, warmup, window)
    started = time.monotonic()
    try:
        if mixer_args is None:
            if follower is None:
                raise ValueError("a run without the mixer needs the follower that drives alone")
            processes.append(NodeProcess("path_follower_node", [
                *params, "-r", f"__node:={follower}", "-r", f"controllers/{follower}/command:=cmd_vel"],
                domain_id, logs / f"{follower}.log", follower))
        else:
            for name in FOLLOWERS:
                processes.append(NodeProcess("path_follower_node", [*params, "-r", f"__node:={name}"], domain_id,
                                             logs / f"{name}.log", name))
            processes.append(NodeProcess("mixer_node", [*params, "-r", "__node:=mixer", "-r", "command:=cmd_vel",
                                                        *mixer_args], domain_id, logs / "mixer.log", "mixer"))
        time.sleep(2.0)  # the followers (and the mixer) discover the topics before the clock starts
        end = warmup + window + START_GRACE
        sim = NodeProcess("diffdrive_sim_node", [
            *params, "-p", f"course:={course}", "-p", f"stop_after:={end}",
            "-p", f"real_time_factor:={real_time_factor}"], domain_id, logs / "diffdrive_sim.log", "diffdrive_sim")
        processes.append(sim)
        deadline = time.monotonic() + 60.0 + 3.0 * end
        while listener.latest_stamp() < listener.end and time.monotonic() < deadline:
            if not all(p.alive() for p in processes if p is not sim):
                dead = [p.name for p in processes if p is not sim and not p.alive()]
                raise RuntimeError(f"{dead} exited; see {logs}")
            time.sleep(0.2)
            if not sim.alive() and listener.latest_stamp() < listener.end:
                raise RuntimeError(f"diffdrive_sim stopped before the window ended (the robot started at "
                                   f"{listener.moved_at} sim s); see {logs}")
        if listener.latest_stamp() < listener.end:
            raise TimeoutError(f"odom did not reach {listener.end} sim s; see {logs}")
        return listener.tracking(time.monotonic() - started)
    finally:
        stop_all(processes)
        listener.close()
