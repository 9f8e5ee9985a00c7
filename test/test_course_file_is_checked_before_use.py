"""A course of one's own from a file (envs/course_file.py): the example loads with the curvature of its arcs,
open courses have two ends, and every malformed file is one CourseFileError line naming the file."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest

from improper_ros.envs.course_file import MAX_BYTES, CourseFileError, first_crossing, load_course, load_course_file
from improper_ros.envs.courses import course_from_points

EXAMPLE = Path(__file__).resolve().parents[1] / "config" / "courses" / "l_track.yaml"


def _oval(a: float = 6.0, b: float = 3.0, count: int = 72) -> np.ndarray:
    angles = np.linspace(0.0, 2 * math.pi, count + 1)  # the last repeats the first: closed
    return np.column_stack([a * np.cos(angles), b * np.sin(angles)])


def _csv(path: Path, points: np.ndarray, header: bool = True) -> Path:
    rows = (["x,y"] if header else []) + [f"{x:.6f},{y:.6f}" for x, y in points]
    path.write_text("# an oval\n" + "\n".join(rows) + "\n")
    return path


def test_the_example_l_track_is_closed_with_the_curvature_of_its_corners() -> None:
    """The outline of a 16 m x 14 m L with 2.5 m corner radii: five left corners and one right one."""
    course = load_course_file(EXAMPLE)
    assert course.closed and course.name == "l_track"
    corners_saved = 6 * (2 * 2.5 - math.pi * 2.5 / 2)  # each rounded corner is shorter than its square one
    assert course.length == pytest.approx(60.0 - corners_saved, rel=0.005)
    left, right = course.curvatures[course.curvatures > 0.2], course.curvatures[course.curvatures < -0.2]
    # measured: 0.376-0.401 /m on the arcs, waypoints every 10 degrees
    assert np.median(left) == pytest.approx(0.4, rel=0.03) and np.median(-right) == pytest.approx(0.4, rel=0.03)
    assert len(left) == pytest.approx(5 * len(right), rel=0.1)
    assert np.all(np.abs(course.curvatures) < 0.45)


def test_csv_and_yaml_of_the_same_waypoints_give_the_same_course(tmp_path: Path) -> None:
    points = _oval()
    yaml_file = tmp_path / "oval.yaml"
    yaml_file.write_text("waypoints:\n" + "".join(f"  - [{float(x)!r}, {float(y)!r}]\n" for x, y in points))
    from_csv, from_yaml = load_course_file(_csv(tmp_path / "oval.csv", points)), load_course_file(yaml_file)
    assert from_csv.closed and np.allclose(from_csv.points, from_yaml.points, atol=1e-5)  # CSV: 6 decimals
    assert load_course_file(_csv(tmp_path / "bare.csv", points, header=False)).length == pytest.approx(from_csv.length)
    # the ellipse's curvature a b / (a^2 sin^2 + b^2 cos^2)^1.5: 6 / 9 at the ends of its long axis
    assert from_csv.curvatures.max() == pytest.approx(6.0 / 9.0, rel=0.05)
    assert load_course("chicane", tmp_path / "oval.csv").name == "oval"
    assert load_course("chicane").name == "chicane"


def test_an_open_course_has_two_ends(tmp_path: Path) -> None:
    points = np.column_stack([np.linspace(0.0, 12.0, 25), 2.0 * np.sin(np.linspace(0.0, math.pi, 25))])
    course = load_course_file(_csv(tmp_path / "s_bend.csv", points))
    n = len(course.points)
    assert not course.closed
    assert np.allclose(course.points[[0, -1]], points[[0, -1]])
    assert course.point_ahead(n - 3, 5.0) == pytest.approx(course.points[-1])  # no wrap to the start
    index, _ = course.project(course.points[-1] + [0.5, 0.0], hint=n - 2)
    assert index == n - 1


def test_the_robot_is_put_back_at_the_start_at_the_end_of_an_open_course(tmp_path: Path) -> None:
    from improper_ros.envs.diffdrive import DiffDriveConfig
    from improper_ros.envs.diffdrive_mixing import MixedFollowersEnv
    from improper_ros.policies.path_followers import FollowerSpec

    points = np.column_stack([np.linspace(0.0, 8.0, 17), np.zeros(17)])
    file = _csv(tmp_path / "straight.csv", points)
    env = MixedFollowersEnv([FollowerSpec("pp", "pure_pursuit", 1.5, 0.8)], DiffDriveConfig(course_file=str(file)))
    try:
        ends, before = [], 0.0
        for _ in range(200):  # 10 sim s at 20 Hz: 8 m at up to 1.5 m/s, then on again from the start
            terminal = env.step(0)[2]
            x, _, _ = env.robot.pose()
            if terminal:
                ends.append((before, x))
            before = x
        stats = env.robot.stats
        assert ends and stats.departures == 0 and len(stats.lap_times) == len(ends)
        assert 5.3 < stats.lap_times[0] < 8.0
        assert all(x_before > 7.0 and abs(x_after) < 0.1 for x_before, x_after in ends)  # the end, then the start
    finally:
        env.close()


def test_the_twin_drives_laps_of_a_course_file() -> None:
    from improper_ros.experiments.robot.follower_rule import run_alone
    from improper_ros.policies.path_followers import FollowerSpec

    run = run_alone(FollowerSpec("pp", "pure_pursuit", 1.5, 1.0), "chicane", seconds=60.0, course_file=str(EXAMPLE))
    assert run.departures == 0 and len(run.lap_times) >= 1
    assert run.max_abs_cte < 0.5  # measured 0.26 m, cutting the 2.5 m corners at 1.5 m/s


def test_crossings_are_found_and_neighbours_are_not_crossings() -> None:
    square = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
    assert first_crossing(square, closed=True) is None
    bow_tie = np.array([[0.0, 0.0], [4.0, 4.0], [4.0, 0.0], [0.0, 4.0]])
    assert first_crossing(bow_tie, closed=True) == (0, 2)
    touching = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [2.0, 0.0], [1.0, -3.0]])  # meets at (2, 0)
    assert first_crossing(touching, closed=False) == (0, 2)
    assert first_crossing(touching[:3], closed=False) is None


def _write(tmp_path: Path, name: str, content: str | bytes) -> Path:
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return path


BAD_FILES = {
    "malformed.yaml": ("waypoints: [[0, 0], [1", "is not YAML"),
    "no_waypoints.yaml": ("points: [[0, 0], [5, 0], [5, 5]]", "holds no 'waypoints:' list"),
    "extra_key.yaml": ("waypoints: [[0, 0], [5, 0], [5, 5]]\nclosed: true", "unknown keys closed"),
    "not_a_pair.yaml": ("waypoints: [[0, 0], [5, 0, 1], [5, 5]]", "waypoint 2 is"),
    "not_a_number.csv": ("x,y\n0,0\n5,zero\n5,5\n", "waypoint 2 is"),
    "not_finite.csv": ("0,0\n5,inf\n5,5\n", "waypoint 2 is not finite"),
    "two_points.csv": ("0,0\n5,0\n", "has 2 distinct waypoints; a course needs at least 3"),
    "too_short.csv": ("0,0\n1,0\n1,1\n0,0\n", "is 3.41 m long; a course needs at least 4 m"),
    "bow_tie.csv": ("0,0\n4,4\n4,0\n0,4\n0,0\n", "crosses itself: the segment from waypoint 1 meets the one from"),
    "course.txt": ("0,0\n5,0\n5,5\n", "has suffix '.txt'; expected .yaml, .yml or .csv"),
    "latin1.csv": (b"# caf\xe9\n0,0\n5,0\n5,5\n", "is not UTF-8 text"),
    "huge.csv": ("0,0\n" * (MAX_BYTES // 4 + 1), f"is larger than {MAX_BYTES} bytes"),
}


@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_a_bad_course_file_is_one_line_naming_it(tmp_path: Path, name: str) -> None:
    content, problem = BAD_FILES[name]
    path = _write(tmp_path, name, content)
    with pytest.raises(CourseFileError) as raised:
        load_course_file(path)
    assert problem in str(raised.value) and str(path) in str(raised.value)
    assert "\n" not in str(raised.value)


def test_a_symlink_a_folder_a_fifo_and_a_missing_file_are_refused(tmp_path: Path) -> None:
    real = _write(tmp_path, "real.csv", "0,0\n5,0\n5,5\n0,5\n0,0\n")
    assert load_course_file(real).closed
    (tmp_path / "link.csv").symlink_to(real)
    (tmp_path / "folder.csv").mkdir()
    os.mkfifo(tmp_path / "fifo.csv")
    for name, problem in (("link.csv", "is a symlink; give the file itself"), ("folder.csv", "is not a regular file"),
                          ("fifo.csv", "is not a regular file"), ("missing.csv", "cannot be opened (No such file")):
        with pytest.raises(CourseFileError, match=problem.replace("(", r"\(")):
            load_course_file(tmp_path / name)


def test_a_received_path_that_does_not_end_on_its_start_is_open() -> None:
    points = np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 5.0]])
    assert not course_from_points(points).closed
    assert course_from_points(np.vstack([points, points[:1]])).closed
