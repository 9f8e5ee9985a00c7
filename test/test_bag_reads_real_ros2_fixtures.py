"""Bags written by real `ros2 bag record` (rosbag2 test resources) read completely.

The fixtures live in ../shared/fixtures/rosbag2 next to the clone (IMPROPER_ROS_FIXTURES overrides
the path). Missing, these tests fail under CI=true, where the fixtures must be there, and are
skipped elsewhere with the reason.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from improper_ros.bag.reader import bag_info, read_messages

FIXTURES = Path(os.environ.get("IMPROPER_ROS_FIXTURES")
                or Path(__file__).resolve().parents[1].parent / "shared" / "fixtures" / "rosbag2")


@pytest.fixture(autouse=True)
def _fixtures_present() -> None:
    if FIXTURES.is_dir():
        return
    reason = f"rosbag2 fixtures not found at {FIXTURES} (shared/ next to the clone)"
    if os.environ.get("CI", "").strip().lower() in ("true", "1", "yes"):
        pytest.fail(f"{reason}; CI=true, so they must be there")
    pytest.skip(reason)


@pytest.mark.parametrize("bag", ["mcap_talker", "sqlite3_talker"])
def test_talker_bag_yields_all_twenty_messages(bag: str) -> None:
    messages = list(read_messages(FIXTURES / bag))

    assert len(messages) == 20
    hello = [m.message.data for m in messages if m.topic == "/topic"]
    assert hello == [f"Hello, world! {n}" for n in range(10)]
    logs = [m for m in messages if m.topic == "/rosout"]
    assert len(logs) == 10
    assert all(m.msgtype == "rcl_interfaces/msg/Log" for m in logs)
    assert [m.message.msg for m in logs] == [f"Publishing: 'Hello, world! {n}'" for n in range(10)]
    assert all(m.message.name == "minimal_publisher" for m in logs)
    timestamps = [m.timestamp_ns for m in messages]
    assert timestamps == sorted(timestamps)


@pytest.mark.parametrize("bag", ["mcap_cdr_test", "sqlite3_cdr_test"])
def test_test_msgs_types_deserialise_from_stored_definitions(bag: str) -> None:
    messages = list(read_messages(FIXTURES / bag))

    assert len(messages) == 7
    basic = [m.message for m in messages if m.msgtype == "test_msgs/msg/BasicTypes"]
    arrays = [m.message for m in messages if m.msgtype == "test_msgs/msg/Arrays"]
    assert (len(basic), len(arrays)) == (3, 4)
    for array in arrays:
        assert list(array.string_values_default) == ["", "max value", "min value"]
        assert len(array.basic_types_values) == 3
        assert array.basic_types_values[0].__msgtype__ == "test_msgs/msg/BasicTypes"


def _comparable(value: object) -> object:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if hasattr(value, "__dataclass_fields__"):
        return {k: _comparable(getattr(value, k)) for k in value.__dataclass_fields__}
    if isinstance(value, list):
        return [_comparable(v) for v in value]
    return value


@pytest.mark.parametrize("name", ["talker", "cdr_test"])
def test_both_storage_plugins_give_identical_messages(name: str) -> None:
    from_mcap = [
        (m.topic, m.timestamp_ns, _comparable(m.message))
        for m in read_messages(FIXTURES / f"mcap_{name}")
    ]
    from_sqlite = [
        (m.topic, m.timestamp_ns, _comparable(m.message))
        for m in read_messages(FIXTURES / f"sqlite3_{name}")
    ]

    assert sorted(from_mcap, key=lambda m: m[1]) == sorted(from_sqlite, key=lambda m: m[1])


def test_topic_filter_accepts_names_without_leading_slash() -> None:
    topics = {m.topic for m in read_messages(FIXTURES / "mcap_talker", topics=["topic"])}

    assert topics == {"/topic"}


@pytest.mark.parametrize("bag", ["mcap_talker", "sqlite3_talker"])
def test_bag_info_counts_topics_and_duration(bag: str) -> None:
    info = bag_info(FIXTURES / bag)

    assert info["message_count"] == 20
    assert info["duration_s"] == pytest.approx(4.531096768)
    assert info["topics"]["/topic"] == {"type": "std_msgs/msg/String", "count": 10}
    assert info["topics"]["/rosout"] == {"type": "rcl_interfaces/msg/Log", "count": 10}
    assert info["topics"]["/parameter_events"]["count"] == 0


def test_bare_mcap_file_reads_without_metadata() -> None:
    hello = [
        m.message.data for m in read_messages(FIXTURES / "mcap_talker" / "talker.mcap", ["/topic"])
    ]

    assert hello == [f"Hello, world! {n}" for n in range(10)]
