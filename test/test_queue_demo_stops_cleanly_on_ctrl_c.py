"""Ctrl-C (SIGINT to the whole foreground process group, as a terminal sends it) and SIGTERM stop
the queue demo: exit code 130, no node process left behind, and the bag recorded so far is readable."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from improper_ros.bag.reader import bag_info

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def processes_in_group(group: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == group and fields[0] != "Z":
                found.append(int(entry.name))
    return found


def started(runs: Path) -> bool:
    """queue_sim logs 'starting' once every node is up and the first state goes out."""
    return any("starting" in log.read_text() for log in runs.glob("2*/logs/queue_sim.log"))


@pytest.mark.parametrize("how", ["ctrl-c", "sigterm"])
def test_demo_stops_every_node(tmp_path: Path, ros_domain_id: int, how: str) -> None:
    runs = tmp_path / "runs"
    demo = subprocess.Popen(
        [sys.executable, "-m", "improper_ros.cli", "demo", "queue", "--steps", "1000000", "--runs", str(runs),
         "--domain-id", str(ros_domain_id)],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True,
        # a test runner may have started us with SIGINT ignored; a terminal's child would not be
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    group = demo.pid
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and not started(runs):
            time.sleep(0.5)
        assert started(runs), "the demo's simulator never started"
        time.sleep(3.0)  # the loop is running
        assert demo.poll() is None, demo.stderr.read().decode()
        if how == "ctrl-c":
            os.killpg(group, signal.SIGINT)
        else:
            demo.send_signal(signal.SIGTERM)
        demo.wait(timeout=40)
    finally:
        if demo.poll() is None:
            os.killpg(group, signal.SIGKILL)
    assert demo.returncode == 130, demo.stderr.read().decode()[-2000:]
    deadline = time.monotonic() + 10
    while processes_in_group(group) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert processes_in_group(group) == [], "node processes outlived the demo"
    info = bag_info(next(runs.glob("2*/bag")))
    assert info["topics"]["/mixer/selected"]["count"] > 100
