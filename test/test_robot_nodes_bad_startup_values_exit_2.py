"""diffdrive_sim and path_follower, started with a bad start-up value, exit with code 2 and print exactly one
`[FATAL]` line naming the parameter, the value and what is allowed (as every executable does:
test_bad_startup_values_exit_2_with_one_fatal_line.py)."""

from __future__ import annotations

import pytest
from requirements import require

require("rclpy")

from fatal_line import bad_startup_failures  # noqa: E402

pytestmark = pytest.mark.ros

CASES = [
    ("diffdrive_sim_node", ["-p", "course:=oval"], ["course", "oval", "rounded_rectangle, chicane"]),
    ("diffdrive_sim_node", ["-p", "real_time_factor:=-1.0"], ["real_time_factor", "-1.0", "[0, 1000]"]),
    ("diffdrive_sim_node", ["-p", "use_stamped:=maybe"], ["use_stamped", "'maybe'", "true or false"]),
    ("path_follower_node", ["-p", "method:=dwa"], ["method", "dwa", "pure_pursuit, stanley"]),
    ("path_follower_node", ["-p", "lookahead:=0.0"], ["lookahead", "0.0", "[0.05, 20]"]),
    ("path_follower_node", ["-p", "rate_hz:=abc"], ["rate_hz", "'abc'", "a number"]),
]


def test_bad_robot_startup_values_are_one_fatal_line_and_exit_2(ros_domain_id: int) -> None:
    failures = bad_startup_failures(CASES, ros_domain_id)
    assert not failures, "\n".join(failures)


def test_bad_course_files_are_one_fatal_line_and_exit_2(ros_domain_id: int, tmp_path) -> None:
    """course_file (envs/course_file.py): malformed, self-crossing, too short, a symlink, missing."""
    good = tmp_path / "square.csv"
    good.write_text("0,0\n5,0\n5,5\n0,5\n0,0\n")
    files = {
        "malformed.yaml": ("waypoints: [[0, 0], [1", "is not YAML"),
        "bow_tie.csv": ("0,0\n4,4\n4,0\n0,4\n0,0\n", "crosses itself"),
        "short.csv": ("0,0\n1,0\n1,1\n0,0\n", "a course needs at least 4 m"),
    }
    for name, (content, _) in files.items():
        (tmp_path / name).write_text(content)
    (tmp_path / "link.csv").symlink_to(good)
    problems = {**{name: problem for name, (_, problem) in files.items()}, "link.csv": "is a symlink",
                "missing.csv": "cannot be opened"}
    cases = [(module, ["-p", f"course_file:={tmp_path / name}"], ["course_file", str(tmp_path / name), problem])
             for module in ("diffdrive_sim_node", "path_follower_node") for name, problem in problems.items()]
    failures = bad_startup_failures(cases, ros_domain_id)
    assert not failures, "\n".join(failures)
