"""A pybullet two-wheel differential-drive robot following a closed course (envs/courses.py).

Robot: urdf/diffdrive.urdf, two driven wheels and two frictionless casters (not pybullet_data's Husky:
its four-wheel skid steering turns by tyre slip, so the yaw rate a (v, omega) command gets depends
on the contact solver and not on the track width: bench/husky_skid_steer.py commands (1 m/s, 1 rad/s)
twice from rest and gets 0.41 and then 0.22 rad/s; a differential drive turns as kinematics says,
which is what path followers assume and what makes runs repeatable).

Input: a velocity command (v, omega). Each physics step the applied command moves towards it
within the acceleration limits, clipped to the velocity limits, and becomes wheel speeds
omega_left/right = (v -/+ omega * track_width / 2) / wheel_radius with the URDF's own track width
and wheel radius, held by the wheels' velocity motors. Physics runs at a fixed step (1/240 s).

Tracking state, every physics step: [cross-track error (m, left of the line positive), heading
error (rad, course heading minus yaw), speed (m/s), yaw rate (rad/s), curvature ahead (1/m, at
`curvature_lookahead` metres along the course)].

Reward of a step: -|cross-track error| - heading_weight |heading error|, minus departure_penalty
when the robot leaves the track (|cross-track error| > departure_distance). Leaving the track ends
the episode: the robot is put back at the start at rest, and the step says departed.

Laps: progress along the course is integrated from the projected index; each full course length
completes a lap, whose time (sim seconds since the previous lap or the start) is recorded. On an
open course (a course file whose last waypoint is not its first) reaching the last point completes
the lap and ends the episode: the robot is put back at the start, at rest, and the step says
reached_end (no penalty: the course was driven).

The course is the built-in `course`, or `course_file` when set (envs/course_file.py).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pybullet

from improper_ros.envs.cartpole_urdf import find_urdf
from improper_ros.envs.course_file import load_course
from improper_ros.envs.courses import COURSES, Course

STATE_LABELS = ("cross_track_error", "heading_error", "speed", "yaw_rate", "curvature_ahead")
URDF = "diffdrive.urdf"
LEFT_WHEEL, RIGHT_WHEEL = "left_wheel_joint", "right_wheel_joint"


@dataclass(frozen=True)
class DiffDriveConfig:
    course: str = "chicane"
    course_file: str = ""  # a course file (envs/course_file.py); replaces `course` when set
    physics_dt: float = 1.0 / 240.0
    max_speed: float = 2.0  # m/s
    max_yaw_rate: float = 3.0  # rad/s
    max_acceleration: float = 2.0  # m/s^2
    max_yaw_acceleration: float = 8.0  # rad/s^2
    wheel_torque: float = 20.0  # N m, each wheel motor's limit
    departure_distance: float = 1.0  # m
    departure_penalty: float = 10.0
    heading_weight: float = 0.1
    curvature_lookahead: float = 1.0  # m
    gui: bool = False

    def __post_init__(self) -> None:
        if self.course not in COURSES:
            raise ValueError(f"unknown course {self.course!r}; expected one of {', '.join(COURSES)}")
        positive = ("physics_dt", "max_speed", "max_yaw_rate", "max_acceleration", "max_yaw_acceleration",
                    "wheel_torque", "departure_distance")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be positive and finite, got {value}")
        for name in ("departure_penalty", "heading_weight", "curvature_lookahead"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be non-negative and finite, got {value}")


@dataclass(frozen=True)
class WheelGeometry:
    wheel_radius: float
    track_width: float


def wheel_geometry(urdf: Path) -> WheelGeometry:
    """Wheel radius and track width from the URDF's wheel collision spheres and joint origins."""
    root = ET.parse(urdf).getroot()
    joints = {j.get("name"): j for j in root.iter("joint")}
    y = []
    radius = None
    for name in (LEFT_WHEEL, RIGHT_WHEEL):
        joint = joints[name]
        y.append(float(joint.find("origin").get("xyz").split()[1]))
        child = joint.find("child").get("link")
        link = next(link for link in root.iter("link") if link.get("name") == child)
        radius = float(link.find("collision/geometry/sphere").get("radius"))
    return WheelGeometry(wheel_radius=radius, track_width=abs(y[0] - y[1]))


def wheel_speeds(v: float, omega: float, geometry: WheelGeometry) -> tuple[float, float]:
    """(left, right) wheel angular velocities (rad/s) for body velocities (v, omega)."""
    half = omega * geometry.track_width / 2.0
    return (v - half) / geometry.wheel_radius, (v + half) / geometry.wheel_radius


def _approach(current: float, target: float, step: float) -> float:
    return current + min(max(target - current, -step), step)


@dataclass
class StepResult:
    reward: float
    departed: bool
    lap_completed: bool
    reached_end: bool = False  # of an open course: the episode ended, the robot is back at the start


@dataclass
class TrackStats:
    """What a run is judged by, from every physics step since the last clear()."""

    abs_cte_sum: float = 0.0
    max_abs_cte: float = 0.0
    steps: int = 0
    departures: int = 0
    lap_times: list[float] = field(default_factory=list)

    @property
    def mean_abs_cte(self) -> float:
        return self.abs_cte_sum / self.steps if self.steps else float("nan")


class DiffDriveEnv:
    """One robot on one course in its own pybullet client."""

    def __init__(self, config: DiffDriveConfig | None = None) -> None:
        self.config = config or DiffDriveConfig()
        self.course: Course = load_course(self.config.course, self.config.course_file)
        urdf = find_urdf(URDF)
        self.geometry = wheel_geometry(urdf)
        self.client = pybullet.connect(pybullet.GUI if self.config.gui else pybullet.DIRECT)
        if self.client < 0:
            raise RuntimeError("could not connect to pybullet")
        kw = {"physicsClientId": self.client}
        pybullet.setGravity(0.0, 0.0, -9.81, **kw)
        pybullet.setTimeStep(self.config.physics_dt, **kw)
        ground = pybullet.createCollisionShape(pybullet.GEOM_PLANE, **kw)
        pybullet.createMultiBody(0.0, ground, **kw)
        self.body = pybullet.loadURDF(str(urdf), [0.0, 0.0, 0.0], flags=pybullet.URDF_USE_INERTIA_FROM_FILE, **kw)
        names = {pybullet.getJointInfo(self.body, j, **kw)[1].decode(): j
                 for j in range(pybullet.getNumJoints(self.body, **kw))}
        self.wheels = (names[LEFT_WHEEL], names[RIGHT_WHEEL])
        # pybullet places and reports a base by its centre of mass; base_link's origin is the wheel axle's centre
        self._com_offset = np.asarray(pybullet.getDynamicsInfo(self.body, -1, **kw)[3])
        for caster in ("rear_caster_joint", "front_caster_joint"):
            pybullet.changeDynamics(self.body, names[caster], lateralFriction=0.0, rollingFriction=0.0,
                                    spinningFriction=0.0, **kw)
        for wheel in self.wheels:
            pybullet.changeDynamics(self.body, wheel, lateralFriction=1.0, **kw)
        self.time = 0.0
        self.stats = TrackStats()
        self.reset()

    # --- episode --------------------------------------------------------------
    def reset(self) -> np.ndarray:
        """Put the robot at the course's start, at rest; returns the tracking state."""
        kw = {"physicsClientId": self.client}
        heading = float(self.course.headings[0])
        x, y = self.course.points[0]
        c, s = math.cos(heading), math.sin(heading)
        ox, oy, oz = self._com_offset
        pybullet.resetBasePositionAndOrientation(
            self.body, [x + c * ox - s * oy, y + s * ox + c * oy, oz],
            pybullet.getQuaternionFromEuler([0.0, 0.0, heading]), **kw)
        pybullet.resetBaseVelocity(self.body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], **kw)
        for wheel in self.wheels:
            pybullet.resetJointState(self.body, wheel, 0.0, 0.0, **kw)
        self.target = (0.0, 0.0)
        self.applied = (0.0, 0.0)
        self.index = 0
        self.progress = 0.0
        self.lap_start = self.time
        self._measure()
        return self.tracking_state()

    def set_command(self, v: float, omega: float) -> None:
        """The velocity command (m/s, rad/s) to follow from now on; ValueError if not finite."""
        if not (math.isfinite(v) and math.isfinite(omega)):
            raise ValueError(f"command must be finite, got ({v}, {omega})")
        self.target = (min(max(v, -self.config.max_speed), self.config.max_speed),
                       min(max(omega, -self.config.max_yaw_rate), self.config.max_yaw_rate))

    def step(self) -> StepResult:
        """One physics step under the current command."""
        c, kw = self.config, {"physicsClientId": self.client}
        v = _approach(self.applied[0], self.target[0], c.max_acceleration * c.physics_dt)
        omega = _approach(self.applied[1], self.target[1], c.max_yaw_acceleration * c.physics_dt)
        self.applied = (v, omega)
        left, right = wheel_speeds(v, omega, self.geometry)
        pybullet.setJointMotorControlArray(self.body, self.wheels, pybullet.VELOCITY_CONTROL,
                                           targetVelocities=[left, right], forces=[c.wheel_torque] * 2, **kw)
        pybullet.stepSimulation(**kw)
        self.time += c.physics_dt
        previous = self.index
        self._measure()
        n = len(self.course.points)
        if self.course.closed:
            self.progress += (self.index - previous + n // 2) % n - n // 2
            lap = self.progress >= n
        else:
            self.progress += self.index - previous
            lap = self.index == n - 1 and self.progress > n // 2  # the end, driven to (not a start behind it)
        if lap:
            self.progress -= n
            self.stats.lap_times.append(self.time - self.lap_start)
            self.lap_start = self.time
        cte = abs(self.cte)
        self.stats.abs_cte_sum += cte
        self.stats.max_abs_cte = max(self.stats.max_abs_cte, cte)
        self.stats.steps += 1
        reward = -cte - c.heading_weight * abs(self.heading_error)
        departed = cte > c.departure_distance
        if departed:
            reward -= c.departure_penalty
            self.stats.departures += 1
        reached_end = lap and not self.course.closed and not departed
        if departed or reached_end:
            self.reset()
        return StepResult(reward, departed, lap, reached_end)

    # --- readings -------------------------------------------------------------
    def pose(self) -> tuple[float, float, float]:
        """(x, y, yaw) of base_link in the world (= odom) frame."""
        return self._x, self._y, self._yaw

    def velocity(self) -> tuple[float, float]:
        """(forward speed, yaw rate) in the body frame."""
        return self._speed, self._yaw_rate

    def tracking_state(self) -> np.ndarray:
        return np.array([self.cte, self.heading_error, self._speed, self._yaw_rate,
                         self.course.curvature_ahead(self.index, self.config.curvature_lookahead)])

    def close(self) -> None:
        if self.client >= 0:
            pybullet.disconnect(physicsClientId=self.client)
            self.client = -1

    def __enter__(self) -> DiffDriveEnv:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _measure(self) -> None:
        kw = {"physicsClientId": self.client}
        (cx, cy, _), orientation = pybullet.getBasePositionAndOrientation(self.body, **kw)
        (vx, vy, _), (_, _, wz) = pybullet.getBaseVelocity(self.body, **kw)
        yaw = pybullet.getEulerFromQuaternion(orientation)[2]
        c, s = math.cos(yaw), math.sin(yaw)
        ox, oy, _ = self._com_offset
        x, y = float(cx - (c * ox - s * oy)), float(cy - (s * ox + c * oy))
        self._x, self._y, self._yaw = x, y, yaw
        self._speed = vx * math.cos(yaw) + vy * math.sin(yaw)
        self._yaw_rate = wz
        self.index, self.cte = self.course.project(np.array([x, y]), self.index)
        self.heading_error = math.remainder(float(self.course.headings[self.index]) - yaw, 2 * math.pi)
