"""`ros2 run improper_ros <exe>` works from this venv as from a colcon install:
the ament index marks the package, lib/improper_ros holds one executable shim per
node, and a shim starts its node (visible on the graph) which exits cleanly on SIGINT.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
EXECUTABLES = ("mixer", "queue_sim", "queue_controller", "cartpole_sim", "lqr_controller", "recorder", "replay",
               "diffdrive_sim", "path_follower")


def package_prefix() -> Path:
    from ament_index_python.packages import get_package_prefix

    os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    return Path(get_package_prefix("improper_ros"))


def test_package_xml_is_format_3_ament_python() -> None:
    root = ET.parse(REPO / "package.xml").getroot()
    assert root.get("format") == "3"
    assert root.findtext("name") == "improper_ros"
    assert root.find("export/build_type").text == "ament_python"
    depends = {e.text for e in root.findall("exec_depend")}
    assert {"rclpy", "std_msgs", "sensor_msgs", "diagnostic_msgs", "rosgraph_msgs", "python3-numpy"} <= depends
    assert (REPO / "resource" / "improper_ros").exists()


def test_ament_index_and_shims_are_installed() -> None:
    prefix = package_prefix()
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / "improper_ros").exists()
    assert (prefix / "share" / "improper_ros" / "package.xml").exists()
    assert (prefix / "share" / "improper_ros" / "config" / "queue_demo.yaml").exists()
    for exe in EXECUTABLES:
        shim = prefix / "lib" / "improper_ros" / exe
        assert shim.exists() and os.access(shim, os.X_OK), exe
        module = shim.read_text().split("-m ")[1].split()[0]
        __import__(module)  # the module each shim names exists


@pytest.mark.ros
def test_mixer_shim_starts_a_node_that_exits_cleanly(ros_domain_id: int, tmp_path: Path) -> None:
    import rclpy

    shim = package_prefix() / "lib" / "improper_ros" / "mixer"
    process = subprocess.Popen([str(shim), "--ros-args", "-r", "__node:=shim_mixer"], cwd=tmp_path,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    rclpy.init()
    node = rclpy.create_node("shim_probe")
    try:
        deadline = time.monotonic() + 20
        while "shim_mixer" not in node.get_node_names() and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.2)
        assert "shim_mixer" in node.get_node_names()
    finally:
        node.destroy_node()
        rclpy.shutdown()
        process.send_signal(signal.SIGINT)
        output = process.communicate(timeout=20)[0].decode()
    assert process.returncode == 0, output
