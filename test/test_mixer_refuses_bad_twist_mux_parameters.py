"""A bad twist_mux configuration, or a parameter this package replaced, stops the mixer at start-up
with exit code 2 and one [FATAL] line naming the parameter; nothing is silently ignored."""

from __future__ import annotations

import subprocess
import sys

import pytest
from requirements import require

require("rclpy")
from improper_ros.experiments.demos.ros_processes import ros_environment  # noqa: E402

pytestmark = pytest.mark.ros

JOY = ["-p", "topics.joy.topic:=joy", "-p", "topics.joy.priority:=100", "-p", "topics.joy.timeout:=0.5"]
CASES = [
    (["-p", "locks:=[estop]"], "'locks'"),
    (["-p", "lock_timeout:=0.5"], "'lock_timeout'"),
    (["-p", "fallback_controller:=stop"], "'fallback_controller'"),
    (JOY[:4], "'topics.joy.timeout'"),  # missing field
    ([*JOY[:4], "-p", "topics.joy.timeout:=-1.0"], "'topics.joy.timeout'"),
    ([*JOY[2:], "-p", "topics.joy.topic:=9joy"], "'topics.joy.topic'"),
    ([*JOY[:2], *JOY[4:], "-p", "topics.joy.priority:=1.5"], "'topics.joy.priority'"),
    (["-p", "locks.stop.topic:=stop", "-p", "locks.stop.priority:=255"], "'locks.stop.timeout'"),
    (["-p", "topics.mixture.topic:=x", "-p", "topics.mixture.priority:=1", "-p", "topics.mixture.timeout:=0.0"],
     "'topics.mixture.topic'"),
]


@pytest.mark.parametrize(("args", "named"), CASES)
def test_bad_start_up_value_exits_2_with_one_fatal_line(args: list[str], named: str, ros_domain_id: int) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "improper_ros.nodes.mixer_node", "--ros-args", *args],
        env=ros_environment(ros_domain_id), capture_output=True, text=True, timeout=60,
    )
    output = done.stdout + done.stderr
    fatal = [line for line in output.splitlines() if "[FATAL]" in line]
    assert done.returncode == 2, output
    assert len(fatal) == 1 and named in fatal[0], output
    assert "Traceback" not in output
