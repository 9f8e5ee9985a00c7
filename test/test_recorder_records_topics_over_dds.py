"""The recorder node records real DDS traffic; SIGTERM or a double Ctrl-C closes the bag, SIGKILL loses <= ~1 s."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from improper_ros.bag.accounting import read_accounting
from improper_ros.bag.errors import BagError
from improper_ros.bag.reader import read_messages, read_raw

REPO = Path(__file__).resolve().parents[1]

PUBLISHER = """
import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Int32

rclpy.init()
node = Node("counter_publisher")
counter = node.create_publisher(Int32, "counter", 10)
state = node.create_publisher(JointState, "state", 10)
count = 0

def tick():
    global count
    counter.publish(Int32(data=count))
    if count % 5 == 0:
        state.publish(JointState(name=["q0", "q1"], position=[float(count), 1.0]))
    count += 1

node.create_timer(0.02, tick)
try:
    rclpy.spin(node)
except Exception:
    pass
"""

pytestmark = [pytest.mark.ros, pytest.mark.slow]


@pytest.fixture
def ros_env(monkeypatch: pytest.MonkeyPatch) -> dict[str, str]:
    domain = str(os.getpid() % 20 + 60)
    monkeypatch.setenv("ROS_DOMAIN_ID", domain)
    return {**os.environ, "ROS_DOMAIN_ID": domain}


def _start_recorder(env: dict[str, str], output: Path, storage: str) -> subprocess.Popen:
    command = [
        sys.executable, "-m", "improper_ros.nodes.recorder_node", "--ros-args",
        "-p", "topics:=[counter, /state]", "-p", f"output:={output}",
        "-p", f"storage:={storage}", "-p", "discovery_period:=0.2",
    ]  # fmt: skip
    return subprocess.Popen(command, cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _salvaged(path: Path) -> int:
    try:
        return sum(1 for _ in read_raw(path, ["counter"]))
    except BagError as error:
        return error.salvaged


def _written_rows(bag: Path) -> int:
    """Messages the in-process recorder has flushed to its sqlite3 bag so far (0 before the file exists)."""
    import sqlite3

    try:
        with sqlite3.connect(f"file:{next(bag.glob('*.db3'))}?mode=ro", uri=True, timeout=0.1) as db:
            return db.execute("SELECT COUNT(*) FROM messages").fetchone()[0]
    except (StopIteration, sqlite3.Error):
        return 0


def _assert_consecutive(counts: list[int]) -> None:
    assert counts, "no counter messages recorded"
    assert counts == list(range(counts[0], counts[0] + len(counts)))


def test_recorder_processes_and_in_process_record(tmp_path: Path, ros_env: dict) -> None:
    from improper_ros.nodes.recorder_node import record

    publisher = subprocess.Popen([sys.executable, "-c", PUBLISHER], env=ros_env)
    closed = _start_recorder(ros_env, tmp_path / "closed", "mcap")
    killed = _start_recorder(ros_env, tmp_path / "killed", "mcap")
    # Ctrl-C reaches a whole process group, then a supervisor forwards its own SIGINT: this used to
    # raise KeyboardInterrupt inside the bag's close and leave it without a footer
    interrupted = _start_recorder(ros_env, tmp_path / "interrupted", "mcap")
    stop = threading.Event()
    result: dict = {}
    in_process = threading.Thread(
        target=lambda: result.update(record(["counter", "state"], tmp_path / "inproc", "sqlite3", stop))
    )
    in_process.start()
    try:
        deadline = time.monotonic() + 30
        # messages on disk from `interrupted` too: its stop handler is installed (it is, before the bag opens);
        # and from the in-process recorder, whose discovery in this busy test process may come later
        while time.monotonic() < deadline and (
            _salvaged(tmp_path / "killed") < 60 or _salvaged(tmp_path / "interrupted") == 0
            or _written_rows(tmp_path / "inproc") == 0
        ):
            time.sleep(0.3)
        time.sleep(0.5)
        killed_at_ns = time.time_ns()
        killed.send_signal(signal.SIGKILL)
        closed.send_signal(signal.SIGTERM)
        for _ in range(100):  # a burst that spans the whole shutdown
            interrupted.send_signal(signal.SIGINT)
            time.sleep(0.003)
        stop.set()
        assert closed.wait(timeout=15) == 0, closed.stderr.read()
        assert interrupted.wait(timeout=15) == 0, interrupted.stderr.read()
        killed.wait(timeout=15)
        in_process.join(timeout=15)
    finally:
        for process in (publisher, closed, killed, interrupted):
            if process.poll() is None:
                process.kill()
                process.wait()
        stop.set()

    # SIGTERM: a complete bag with metadata.yaml, every message in sequence, offered QoS kept.
    assert (tmp_path / "closed" / "metadata.yaml").exists()
    messages = list(read_messages(tmp_path / "closed"))
    _assert_consecutive([m.message.data for m in messages if m.topic == "/counter"])
    states = [m.message for m in messages if m.topic == "/state"]
    assert states and list(states[0].name) == ["q0", "q1"]
    # written in batches, but across topics in the order received: the bag's time never runs backwards
    stamps = [m.timestamp_ns for m in messages]
    assert stamps == sorted(stamps)
    assert (tmp_path / "closed" / "metadata.yaml").read_text().count("reliability: reliable") == 2
    # its accounting (metadata.yaml's custom_data): the publisher ran before the recorder matched, so
    # what it sent before the first recorded message (counter 0 .. first - 1) is missing by the writer's
    # sequence numbers (which start at 1, the counter at 0), and nothing else is
    counter = [m.message.data for m in messages if m.topic == "/counter"]
    assert counter[0] > 0
    assert read_accounting(tmp_path / "closed")["/counter"] == {
        "recorded": len(counter), "published": counter[-1] + 1, "writers": 1, "numbered": True, "missing": counter[0]}

    # a burst of SIGINTs: the same complete bag (read_messages raises on a missing footer)
    assert (tmp_path / "interrupted" / "metadata.yaml").exists()
    _assert_consecutive([m.message.data for m in read_messages(tmp_path / "interrupted", ["counter"])])

    # SIGKILL: no footer, no metadata.yaml; salvaged messages end at most ~1 s before the kill.
    salvaged = []
    with pytest.raises(BagError, match="footer"):
        for message in read_messages(tmp_path / "killed", ["counter"]):
            salvaged.append(message)
    _assert_consecutive([m.message.data for m in salvaged])
    lost_s = (killed_at_ns - salvaged[-1].timestamp_ns) / 1e9
    print(f"SIGKILLed recorder lost the last {lost_s:.2f} s")
    assert lost_s < 1.5

    # In-process record(): returns counts that match the closed sqlite3 bag.
    inproc = [m.message.data for m in read_messages(tmp_path / "inproc") if m.topic == "/counter"]
    _assert_consecutive(inproc)
    assert result["/counter"] == len(inproc)
