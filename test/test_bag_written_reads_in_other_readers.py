"""Bags written by the package read back identically in other readers: rosbags' own Reader
(both storages), the mcap library, and sqlite3 directly on the .db3 (what `ros2 bag` stores)."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from improper_ros.bag.reader import read_raw
from improper_ros.bag.writer import BagWriter

STORE = get_typestore(Stores.ROS2_JAZZY)


def write_bag(path: Path, storage: str) -> list[tuple[str, int, bytes]]:
    Int32, Float64 = STORE.types["std_msgs/msg/Int32"], STORE.types["std_msgs/msg/Float64"]
    written = []
    with BagWriter(path, storage=storage) as bag:
        bag.add_topic("/mixer/selected", "std_msgs/msg/Int32")
        bag.add_topic("/reward", "std_msgs/msg/Float64")
        for tick in range(50):
            for topic, message in (("/mixer/selected", Int32(data=tick % 3)), ("/reward", Float64(data=-0.5 * tick))):
                stamp = 1_000_000 * tick + (topic == "/reward")
                bag.write_message(topic, stamp, message)
                written.append((topic, stamp, STORE.serialize_cdr(message, message.__msgtype__)))
    return written


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_rosbags_reader_reads_what_we_wrote(tmp_path: Path, storage: str) -> None:
    written = write_bag(tmp_path / "bag", storage)
    with Reader(tmp_path / "bag") as reader:
        read = [(conn.topic, stamp, bytes(data)) for conn, stamp, data in reader.messages()]
        assert {c.topic: c.msgcount for c in reader.connections} == {"/mixer/selected": 50, "/reward": 50}
    assert sorted(read) == sorted(written)
    for topic, _, data in read:
        msgtype = "std_msgs/msg/Int32" if topic == "/mixer/selected" else "std_msgs/msg/Float64"
        STORE.deserialize_cdr(data, msgtype)  # decodes


def test_sqlite3_holds_the_rows(tmp_path: Path) -> None:
    written = write_bag(tmp_path / "bag", "sqlite3")
    (db3,) = (tmp_path / "bag").glob("*.db3")
    with sqlite3.connect(db3) as db:
        rows = db.execute(
            "SELECT topics.name, messages.timestamp, messages.data FROM messages "
            "JOIN topics ON topics.id = messages.topic_id ORDER BY messages.timestamp"
        ).fetchall()
    assert [(name, stamp, bytes(data)) for name, stamp, data in rows] == sorted(written, key=lambda r: r[1])


def test_our_reader_and_rosbags_agree_byte_for_byte(tmp_path: Path) -> None:
    write_bag(tmp_path / "bag", "mcap")
    ours = sorted((m.topic, m.timestamp_ns, bytes(m.data)) for m in read_raw(tmp_path / "bag"))
    with Reader(tmp_path / "bag") as reader:
        theirs = sorted((c.topic, stamp, bytes(data)) for c, stamp, data in reader.messages())
    assert ours == theirs
