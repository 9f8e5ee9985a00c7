"""`improper-ros bag info` prints a bag's content, and a damaged bag without a traceback."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from improper_ros.bag.writer import BagWriter

REPO = Path(__file__).resolve().parents[1]


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "improper_ros.cli", "bag", *args],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=60,
    )


def _write_selected(path: Path, count: int) -> None:
    with BagWriter(path) as bag:
        bag.add_topic("mixer/selected", "std_msgs/msg/Int32")
        for step in range(count):
            message = bag.typestore.types["std_msgs/msg/Int32"](data=step % 2)
            bag.write_message("mixer/selected", step * 1_000_000, message)
            if step % 10 == 9:
                bag.flush()


def test_info_json_reports_topics_counts_and_duration(tmp_path: Path) -> None:
    _write_selected(tmp_path / "bag", 30)

    result = _cli("info", str(tmp_path / "bag"), "--json")

    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout)
    assert info["message_count"] == 30
    assert info["topics"] == {"/mixer/selected": {"type": "std_msgs/msg/Int32", "count": 30}}
    assert info["duration_s"] == 0.029


def test_info_on_truncated_bag_names_file_and_salvaged_count(tmp_path: Path) -> None:
    _write_selected(tmp_path / "bag", 30)
    (file,) = (tmp_path / "bag").glob("*.mcap")
    file.write_bytes(file.read_bytes()[:-200])

    result = _cli("info", str(tmp_path / "bag"))

    assert result.returncode == 1
    assert "Traceback" not in result.stderr
    assert str(file) in result.stderr
    assert "salvaged 30 messages" in result.stderr
