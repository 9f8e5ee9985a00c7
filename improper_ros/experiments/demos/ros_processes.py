"""Start package nodes as real processes on a private ROS domain, and stop them cleanly.

Used by the demos and the integration tests, so both run the graph the way
`ros2 run` would: one process per node, talking over DDS.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path


def package_config(name: str) -> Path:
    """config/<name>: from the ament index, this install prefix, or the source tree."""
    candidates = []
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

        candidates.append(Path(get_package_share_directory("improper_ros")) / "config" / name)
    except (ImportError, PackageNotFoundError, OSError):  # OSError: AMENT_PREFIX_PATH unset
        pass
    candidates.append(Path(sys.prefix) / "share" / "improper_ros" / "config" / name)
    candidates.append(Path(__file__).resolve().parents[3] / "config" / name)
    for path in candidates:
        if path.exists():
            return path
    raise FileNotFoundError(f"config/{name} not found in {', '.join(str(c.parent) for c in candidates)}")


def parameter_args(parameters: Mapping[str, object] | None) -> list[str]:
    """`-p name:=value` for each entry, for a node's --ros-args."""
    return [a for name, value in (parameters or {}).items() for a in ("-p", f"{name}:={value}")]


def ros_environment(domain_id: int) -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    env["PYTHONUNBUFFERED"] = "1"
    # the venv is an install prefix too (share/ament_index), as after `colcon build`
    prefixes = [p for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    if sys.prefix not in prefixes:
        env["AMENT_PREFIX_PATH"] = os.pathsep.join([*prefixes, sys.prefix])
    return env


class NodeProcess:
    """One node: python -m improper_ros.nodes.<module> --ros-args ..."""

    def __init__(self, module: str, ros_args: Sequence[str], domain_id: int, log: Path | None = None,
                 name: str | None = None, launcher: Sequence[str] = ()) -> None:
        """`launcher` goes before the command, e.g. ["ip", "netns", "exec", ns] (it must exec the
        command, so that the signals sent to this process reach the node)."""
        self.name = name or module
        self.log_path = log
        args = [*launcher, sys.executable, "-m", f"improper_ros.nodes.{module}", "--ros-args", *ros_args]
        out = open(log, "w") if log is not None else subprocess.DEVNULL  # noqa: SIM115 - closed in stop()
        self._out = out
        self.process = subprocess.Popen(args, env=ros_environment(domain_id), stdout=out, stderr=subprocess.STDOUT)

    def alive(self) -> bool:
        return self.process.poll() is None

    def cpu_seconds(self) -> float | None:
        """User + system CPU the node has used so far (all its threads, DDS's included); None once it is gone."""
        try:
            fields = Path(f"/proc/{self.process.pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            return None
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime, stime

    def stop(self, timeout: float = 10.0) -> int:
        """SIGINT (a clean rclpy shutdown: checkpoints and bags are closed), then SIGKILL."""
        if self.alive():
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self._out is not subprocess.DEVNULL:
            self._out.close()
        return self.process.returncode

    def kill(self) -> None:
        """SIGKILL: what a crash looks like."""
        self.process.kill()
        self.process.wait()


def stop_all(processes: Sequence[NodeProcess]) -> None:
    for process in reversed(processes):
        process.stop()
