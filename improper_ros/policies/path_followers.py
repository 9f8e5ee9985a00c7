"""Path followers for a differential-drive robot: plain classes from a pose and a course to (v, omega).

Each reads the robot's pose (x, y, yaw) in the course's frame and keeps the index of the nearest
course point between calls (a local search, courses.Course.project), so it follows a closed course
lap after lap. A pose farther than REFIND_DISTANCE from the course near that index (the robot was
put back at the start: a departure, the end of an open course) is looked for on the whole course.
They know nothing of the simulator; the path_follower node feeds them odometry and a course (a
received nav_msgs/Path or a course file).

- PurePursuit (Coulter 1992): steer onto the arc through the course point `lookahead` metres
  ahead: curvature kappa = 2 sin(alpha) / d, omega = v kappa. A short lookahead is a high gain
  that oscillates at speed; a long one cuts corners.
- Stanley (Thrun et al. 2006), for a differential drive: the steering angle
  delta = heading error + atan(-gain cte / (softening + v)) is turned at omega = delta / time_constant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from improper_ros.envs.courses import Course

FOLLOWER_METHODS = ("pure_pursuit", "stanley")
REFIND_DISTANCE = 2.0  # m: beyond the simulator's departure distance (1 m), so only a reset gets here


class _Follower:
    def __init__(self, course: Course, speed: float) -> None:
        if not (math.isfinite(speed) and speed > 0.0):
            raise ValueError(f"speed must be positive, got {speed}")
        self.course = course
        self.speed = speed
        self.index: int | None = None

    def set_course(self, course: Course) -> None:
        self.course = course
        self.index = None

    def _locate(self, x: float, y: float) -> tuple[int, float]:
        self.index, cte = self.course.project(np.array([x, y]), self.index)
        if abs(cte) > REFIND_DISTANCE:
            self.index, cte = self.course.project(np.array([x, y]))
        return self.index, cte


class PurePursuit(_Follower):
    def __init__(self, course: Course, speed: float, lookahead: float) -> None:
        super().__init__(course, speed)
        if not (math.isfinite(lookahead) and lookahead > 0.0):
            raise ValueError(f"lookahead must be positive, got {lookahead}")
        self.lookahead = lookahead

    def command(self, x: float, y: float, yaw: float) -> tuple[float, float]:
        index, _ = self._locate(x, y)
        gx, gy = self.course.point_ahead(index, self.lookahead) - np.array([x, y])
        distance = math.hypot(gx, gy)
        if distance < 1e-9:
            return self.speed, 0.0
        alpha = math.atan2(gy, gx) - yaw
        return self.speed, self.speed * 2.0 * math.sin(alpha) / distance


class Stanley(_Follower):
    def __init__(self, course: Course, speed: float, gain: float, time_constant: float = 0.3,
                 softening: float = 0.5) -> None:
        super().__init__(course, speed)
        for name, value in (("gain", gain), ("time_constant", time_constant), ("softening", softening)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be positive, got {value}")
        self.gain, self.time_constant, self.softening = gain, time_constant, softening

    def command(self, x: float, y: float, yaw: float) -> tuple[float, float]:
        index, cte = self._locate(x, y)
        heading_error = math.remainder(float(self.course.headings[index]) - yaw, 2 * math.pi)
        delta = heading_error + math.atan2(-self.gain * cte, self.softening + self.speed)
        return self.speed, delta / self.time_constant


@dataclass(frozen=True)
class FollowerSpec:
    """One base controller: a method and its parameters (as the path_follower node takes them)."""

    name: str
    method: str
    speed: float
    lookahead: float = 1.0  # pure_pursuit
    gain: float = 1.0  # stanley
    time_constant: float = 0.3  # stanley

    def build(self, course: Course) -> PurePursuit | Stanley:
        if self.method == "pure_pursuit":
            return PurePursuit(course, self.speed, self.lookahead)
        if self.method == "stanley":
            return Stanley(course, self.speed, self.gain, self.time_constant)
        raise ValueError(f"unknown method {self.method!r}; expected one of {', '.join(FOLLOWER_METHODS)}")

    def as_dict(self) -> dict:
        return {"name": self.name, "method": self.method, "speed": float(self.speed),
                "lookahead": float(self.lookahead), "gain": float(self.gain),
                "time_constant": float(self.time_constant)}
