"""The shipped robot-side configurations start the mixer (no [FATAL], the inputs and locks declared)
and it stops cleanly: config/mixer.yaml and config/twist_mux_example.yaml (twist_mux's node name), and
the README's twist_mux file, run as the README's ros2 run line says."""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest
from requirements import require

require("rclpy")
from improper_ros.experiments.demos.ros_processes import NodeProcess  # noqa: E402

CONFIG = Path(__file__).resolve().parents[1] / "config"
README = Path(__file__).resolve().parents[1] / "README.md"

pytestmark = pytest.mark.ros


@pytest.mark.parametrize(
    ("config", "node", "expected"),
    [
        ("mixer.yaml", "mixer", ["input 'joystick'", "input 'stop'", "mixing ['planner', 'teleop_assist']"]),
        ("twist_mux_example.yaml", "twist_mux", ["input 'navigation'", "mixing ['dwb', 'regulated_pure_pursuit']"]),
    ],
)
def test_config_starts_and_stops(config: str, node: str, expected: list[str], tmp_path: Path,
                                 ros_domain_id: int) -> None:
    _starts_and_stops(["-r", f"__node:={node}", "--params-file", str(CONFIG / config)], expected, ros_domain_id,
                      tmp_path / "mixer.log")


def test_the_readme_yaml_starts_the_mixer_in_twist_muxs_place(ros_domain_id: int, tmp_path: Path) -> None:
    readme = README.read_text()
    params = tmp_path / "twist_mux_example.yaml"
    params.write_text(re.search(r"```yaml\n(.*?)```", readme, re.S).group(1))
    run_line = re.search(r"ros2 run improper_ros mixer --ros-args (.*?)\n(?!\s)", readme, re.S).group(1)
    arguments = run_line.replace("\\\n", " ").replace("twist_mux_example.yaml", str(params)).split()
    expected = ["input 'joystick'", "input 'navigation'", "mixing ['dwb', 'regulated_pure_pursuit']", "[twist_mux]"]
    _starts_and_stops(arguments, expected, ros_domain_id, tmp_path / "mixer.log")


def _starts_and_stops(arguments: list[str], expected: list[str], domain: int, log: Path) -> None:
    """The mixer started with `arguments` logs every `expected` line within 20 s, no FATAL and no
    traceback, and exits 0 when stopped."""
    mixer = NodeProcess("mixer_node", arguments, domain, log)
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline and not all(e in log.read_text() for e in expected):
        assert mixer.alive(), log.read_text()
        time.sleep(0.2)
    text = log.read_text()
    assert all(e in text for e in expected), text
    assert "FATAL" not in text and "Traceback" not in text
    assert mixer.stop() == 0
