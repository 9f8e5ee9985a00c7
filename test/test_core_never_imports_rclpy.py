"""The numpy core, simulators, policies and in-process experiments run without ROS: importing them loads no rclpy."""

from __future__ import annotations

import pkgutil
import subprocess
import sys
from pathlib import Path

import improper_ros

PURE_PACKAGES = ("core", "envs", "policies", "experiments.paper", "api", "gym")


def test_pure_packages_load_no_ros_module() -> None:
    root = Path(improper_ros.__file__).parent
    modules = [
        f"improper_ros.{package}.{info.name}"
        for package in PURE_PACKAGES
        for info in pkgutil.iter_modules([str(root / package.replace(".", "/"))])
    ]
    assert len(modules) > 10
    code = (
        "import importlib, sys\n"
        f"for name in {modules!r}: importlib.import_module(name)\n"
        "loaded = sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'std_msgs', 'sensor_msgs'))\n"
        "print(','.join(loaded))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                            cwd=root.parent)
    assert result.stdout.strip() == "", f"ROS modules loaded by the core: {result.stdout}"
