"""Every installed executable answers `--help` and `-h` with its parameters and exits 0, creating no node.

Each of the 9 executables runs through its installed shim (<prefix>/lib/improper_ros/<exe>, what `ros2
run` starts) with `--help`, and as `python -m improper_ros.nodes.<exe>_node` with `-h`. "No node" is
read from rcl's logging: rclpy.init opens a log file in ROS_LOG_DIR before any node can exist, so an
empty ROS_LOG_DIR means ROS was never initialised. The same executable started with a bad value (exit
2, after rclpy.init) first shows that file appear.

Measured on a quiet 2-core machine: each --help run takes 1.0-1.4 s (importing the node module). The
5 s timeout is what "a few seconds" allows on a loaded machine; a run that started a node instead
would spin until killed.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest
from requirements import require

from improper_ros.nodes.executable_help import asks_for_help
from improper_ros.nodes.parameter_text import EXECUTABLES, load

require("rclpy")  # the nodes (and their modules, which --help imports) need it
REPO = Path(__file__).resolve().parents[1]
DATA = load()
SECONDS = 5.0


def _setup_executables() -> tuple[str, ...]:
    tree = ast.parse((REPO / "setup.py").read_text())
    assignment = next(node for node in tree.body if isinstance(node, ast.Assign)
                      and any(getattr(target, "id", "") == "EXECUTABLES" for target in node.targets))
    return tuple(ast.literal_eval(assignment.value))


def _environment(log_dir: Path) -> dict[str, str]:
    env = dict(os.environ, ROS_LOG_DIR=str(log_dir), PYTHONUNBUFFERED="1")
    env["AMENT_PREFIX_PATH"] = os.pathsep.join(p for p in (env.get("AMENT_PREFIX_PATH", ""), sys.prefix) if p)
    return env


def _run(command: list[str], log_dir: Path) -> subprocess.CompletedProcess:
    log_dir.mkdir()
    return subprocess.run(command, env=_environment(log_dir), capture_output=True, text=True, timeout=SECONDS,
                          cwd=log_dir)


def _shim(executable: str) -> str:
    return str(Path(sys.prefix) / "lib" / "improper_ros" / executable)


def _wrong_type(entry: dict) -> str:
    """A value of the wrong type for the parameter: the node refuses it at start-up, after rclpy.init."""
    return "5" if entry["type"] == "string" else "'not a value'"


def test_the_help_data_covers_every_installed_executable() -> None:
    assert _setup_executables() == EXECUTABLES
    assert set(DATA["executables"]) == set(EXECUTABLES)


@pytest.mark.parametrize("argv, asked", [
    (["mixer", "--help"], True),
    (["mixer", "-h", "--ros-args", "-p", "seed:=1"], True),
    (["mixer"], False),
    (["mixer", "--ros-args", "-p", "checkpoint_path:=--help"], False),  # a ROS argument's value, not a flag
    (["mixer", "--ros-args", "-r", "-h:=x"], False),
])
def test_only_the_executables_own_arguments_ask_for_help(argv: list[str], asked: bool) -> None:
    assert asks_for_help(argv) is asked


@pytest.mark.parametrize("executable", EXECUTABLES)
def test_help_prints_every_parameter_and_starts_no_node(executable: str, tmp_path: Path) -> None:
    parameters = DATA["executables"][executable]["parameters"]
    started = _run([_shim(executable), "--ros-args", "-p", f"{parameters[0]['name']}:={_wrong_type(parameters[0])}"],
                   tmp_path / "started")
    assert started.returncode == 2, started.stderr
    assert list((tmp_path / "started").glob("*.log")), "rclpy.init left no log file: the check below means nothing"

    for way, command in (("shim --help", [_shim(executable), "--help"]),
                         ("python -m -h", [sys.executable, "-m", f"improper_ros.nodes.{executable}_node", "-h"])):
        log_dir = tmp_path / way.replace(" ", "_")
        done = _run(command, log_dir)
        assert done.returncode == 0, (way, done.stderr)
        assert done.stdout.startswith(f"usage: ros2 run improper_ros {executable} "), (way, done.stdout[:200])
        listed = {line.split()[0] for line in done.stdout.splitlines() if line.startswith("  ") and line[2] != " "}
        missing = [entry["name"] for entry in parameters + DATA["common"] if entry["name"] not in listed]
        assert not missing, (way, missing)
        assert not list(log_dir.iterdir()), f"{way}: rclpy.init ran (ROS_LOG_DIR has {list(log_dir.iterdir())})"
        assert "pybullet build time" not in done.stdout + done.stderr, way
