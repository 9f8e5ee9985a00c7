"""The diff-drive robot (envs/diffdrive.py) on its courses (envs/courses.py), with the path followers.

Numbers measured on the bundled URDF with physics at 1/240 s are in each test's docstring.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from improper_ros.envs.cartpole_urdf import find_urdf
from improper_ros.envs.courses import COURSES, build_course, course_from_points
from improper_ros.envs.diffdrive import (
    DiffDriveConfig,
    DiffDriveEnv,
    WheelGeometry,
    wheel_geometry,
    wheel_speeds,
)
from improper_ros.envs.diffdrive_mixing import MixedFollowersEnv
from improper_ros.policies.path_followers import FollowerSpec

STEPS_PER_SECOND = 240


@pytest.fixture
def robot():
    env = DiffDriveEnv(DiffDriveConfig(course="rounded_rectangle"))
    yield env
    env.close()


def _drive(env: DiffDriveEnv, v: float, omega: float, seconds: float) -> None:
    env.set_command(v, omega)
    for _ in range(int(seconds * STEPS_PER_SECOND)):
        env.step()


@pytest.mark.parametrize("name", COURSES)
def test_courses_close_and_the_chicane_curvatures_differ_by_4x(name: str) -> None:
    course = build_course(name)
    gaps = np.linalg.norm(np.diff(np.vstack([course.points, course.points[:1]]), axis=0), axis=1)
    assert gaps.max() < 1.01 * course.spacing
    curvatures = np.abs(course.curvatures[course.curvatures != 0.0])
    if name == "chicane":
        assert curvatures.max() / curvatures.min() >= 4.0
    else:
        assert np.allclose(curvatures, 0.4)


def test_a_received_path_is_resampled_into_the_same_course() -> None:
    course = build_course("chicane")
    # diffdrive_sim's path of a closed course ends on its first pose again
    received = course_from_points(np.vstack([course.points[::3], course.points[:1]]))
    assert received.closed and not course_from_points(course.points[::3]).closed
    index, cte = received.project(course.points[100] + np.array([0.0, 0.2]))
    assert math.isclose(received.length, course.length, rel_tol=0.01)
    assert abs(cte - 0.2 * math.cos(course.headings[100])) < 0.01
    with pytest.raises(ValueError, match="3 distinct"):
        course_from_points(np.zeros((5, 2)))
    with pytest.raises(ValueError, match="finite"):
        course_from_points(np.array([[0.0, 0.0], [1.0, np.nan], [2.0, 0.0]]))


def test_wheel_speeds_come_from_the_urdfs_track_width_and_radius() -> None:
    geometry = wheel_geometry(find_urdf("diffdrive.urdf"))
    assert geometry == WheelGeometry(wheel_radius=0.1, track_width=0.4)
    assert wheel_speeds(1.0, 2.0, geometry) == pytest.approx((6.0, 14.0))


def test_commands_are_followed_within_the_limits(robot: DiffDriveEnv) -> None:
    """Measured: 1.000 m/s and 1.7456 m (1.75 with the 2 m/s^2 ramp) after 2 s of (1, 0), 5e-5 m sideways;
    1.000 rad/s turning in place, the axle 3 mm from where it started; 0.5 m/s after 0.25 s of 2 m/s."""
    _drive(robot, 2.0, 0.0, 0.25)
    assert robot.velocity()[0] == pytest.approx(0.5, abs=0.03)
    robot.reset()
    _drive(robot, 1.0, 0.0, 2.0)
    speed, _ = robot.velocity()
    assert speed == pytest.approx(1.0, abs=0.01)
    assert robot.pose()[0] == pytest.approx(1.75, abs=0.01)
    assert abs(robot.pose()[1]) < 2e-4
    robot.reset()
    _drive(robot, 0.0, 1.0, 2.0)
    assert robot.velocity()[1] == pytest.approx(1.0, abs=0.01)
    assert math.hypot(*robot.pose()[:2]) < 0.006
    robot.set_command(10.0, -10.0)
    assert robot.target == (robot.config.max_speed, -robot.config.max_yaw_rate)
    with pytest.raises(ValueError, match="finite"):
        robot.set_command(math.nan, 0.0)


def test_leaving_the_track_resets_to_the_start(robot: DiffDriveEnv) -> None:
    """Measured: turning left at (1 m/s, 1 rad/s) from the start leaves the 1 m band after 1.73 s."""
    robot.set_command(1.0, 1.0)
    result, steps = robot.step(), 1
    while not result.departed and steps < 10 * STEPS_PER_SECOND:
        result, steps = robot.step(), steps + 1
    assert result.departed and 1.5 < steps / STEPS_PER_SECOND < 2.0
    assert robot.stats.departures == 1
    assert robot.pose() == pytest.approx((0.0, 0.0, 0.0), abs=1e-6)
    assert robot.applied == (0.0, 0.0) and robot.target == (0.0, 0.0)
    assert result.reward < -robot.config.departure_penalty


def test_a_pure_pursuit_lap_is_detected_and_timed() -> None:
    """Measured: pure pursuit (0.8 m, 1.5 m/s) on the rounded rectangle: first lap 29.50 sim s,
    mean |cte| 0.006 m, max 0.026 m (0.005 and 0.024 when the twin sampled and held per tick)."""
    env = MixedFollowersEnv([FollowerSpec("pp", "pure_pursuit", 1.5, lookahead=0.8)],
                            DiffDriveConfig(course="rounded_rectangle"))
    try:
        for _ in range(31 * 20):
            env.step(0)
        stats = env.robot.stats
    finally:
        env.close()
    assert len(stats.lap_times) == 1 and 29.0 < stats.lap_times[0] < 30.0
    assert stats.departures == 0
    assert stats.mean_abs_cte < 0.01 and stats.max_abs_cte < 0.05


def test_stanley_follows_the_course() -> None:
    """Measured: Stanley (gain 2, 1.5 m/s) over the first 10 sim s: 14.25 m along the course, mean |cte|
    0.028 m, max 0.177 m."""
    env = MixedFollowersEnv([FollowerSpec("st", "stanley", 1.5, gain=2.0)], DiffDriveConfig(course="rounded_rectangle"))
    try:
        for _ in range(10 * 20):
            env.step(0)
        stats, travelled = env.robot.stats, env.robot.progress * env.robot.course.spacing
    finally:
        env.close()
    assert stats.departures == 0 and 13.5 < travelled < 15.0
    assert stats.mean_abs_cte < 0.06 and stats.max_abs_cte < 0.35


def test_bad_configurations_are_refused() -> None:
    with pytest.raises(ValueError, match="unknown course"):
        DiffDriveConfig(course="oval")
    with pytest.raises(ValueError, match="max_speed"):
        DiffDriveConfig(max_speed=0.0)
    with pytest.raises(ValueError, match="lookahead"):
        FollowerSpec("x", "pure_pursuit", 1.0, lookahead=-1.0).build(build_course("chicane"))
    with pytest.raises(ValueError, match="unknown method"):
        FollowerSpec("x", "dwa", 1.0).build(build_course("chicane"))
