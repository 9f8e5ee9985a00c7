"""The robot demo's graph through ROS on a course of one's own: diffdrive_sim, three path_followers and the
mixer as processes over DDS, all on config/courses/l_track.yaml (neither built-in course: an L-shaped closed
track with one right-hand corner), the twin's table on the same file; and the bag holds every message each
publisher sent, from the simulator's first (its state at 0 s) to its last."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from requirements import require
from strict_json_file import assert_nothing_lost, read_strict_json

require("rclpy")

from improper_ros.bag.reader import read_messages  # noqa: E402
from improper_ros.envs.course_file import load_course_file  # noqa: E402
from improper_ros.experiments.demos.robot_demo import recorded_topics, run_robot_demo  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]

EXAMPLE = Path(__file__).resolve().parents[1] / "config" / "courses" / "l_track.yaml"
SIM_SECONDS = 60.0
STATE_RATE_HZ = 60


def _progress(points: np.ndarray, course) -> float:
    """Metres driven along the course (a departure puts the robot back at the start: that jump is not driven)."""
    n, index, driven = len(course.points), None, 0
    for xy in points:
        previous = index
        index, _ = course.project(xy, index)
        if previous is not None:
            step = (index - previous + n // 2) % n - n // 2
            if abs(step) * course.spacing < 2.0:
                driven += step
        else:
            index, _ = course.project(xy)
    return driven * course.spacing


def test_the_robot_graph_drives_the_l_track_and_the_bag_holds_every_message(tmp_path: Path,
                                                                            ros_domain_id: int) -> None:
    summary = run_robot_demo(SIM_SECONDS, "chicane", 5.0, tmp_path / "runs", ros_domain_id, grid_step=1.0,
                             eval_seconds=10.0, course_file=EXAMPLE)
    run = Path(summary["run_dir"])
    on_disk = read_strict_json(run / "summary.json")
    assert on_disk["course"] == "l_track" and on_disk["course_file"] == str(EXAMPLE)

    # nothing lost: every topic's count is its writer's, the simulator's topics also the simulator's
    recording = on_disk["recording"]
    assert_nothing_lost(recording, ("/odom", "/state", "/reward", "/done"))
    assert set(recording["topics"]) == set(recorded_topics())
    assert recording["topics"]["/odom"]["recorded"] == SIM_SECONDS * STATE_RATE_HZ + 1  # and the state at 0 s
    assert on_disk["sim_seconds"] == pytest.approx(SIM_SECONDS)  # the simulator's own clock
    odometry = [(m.message.header.stamp.sec + m.message.header.stamp.nanosec * 1e-9,
                 m.message.pose.pose.position.x, m.message.pose.pose.position.y)
                for m in read_messages(run / "bag", ["/odom"])]
    assert odometry[0][0] == 0.0 and odometry[-1][0] == pytest.approx(SIM_SECONDS)

    # the L track, from the file: driven along, its right-hand corner in the simulator's state
    course = load_course_file(EXAMPLE)
    driven = _progress(np.array(odometry)[:, 1:], course)
    states = np.array([list(m.message.data) for m in read_messages(run / "bag", ["/state"])])
    print(f"driven {driven:.1f} m of a {course.length:.1f} m lap; {on_disk['ros']}")
    assert driven > 0.75 * course.length  # measured 80.8 m in 60 sim s (1.5 laps), no departure
    assert states[:, 4].max() == pytest.approx(0.4, abs=0.03) and states[:, 4].min() == pytest.approx(-0.4, abs=0.03)
    # the twin's table ran on the same file
    assert all(row["mean_abs_cte"] is not None for row in on_disk["policies"].values())
    assert (run / "trajectory.png").stat().st_size > 5000
