"""What BagWriter stores reads back identically, with our reader and with mcap_ros2."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from improper_ros.bag.reader import bag_info, read_messages, read_raw
from improper_ros.bag.writer import BagWriter

RELIABLE_QOS = (
    "- history: 1\n  depth: 10\n  reliability: 1\n  durability: 2\n"
    "  deadline:\n    sec: 0\n    nsec: 0\n  lifespan:\n    sec: 0\n    nsec: 0\n"
    "  liveliness: 1\n  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n"
    "  avoid_ros_namespace_conventions: false"
)


def _write_mixer_bag(path: Path, storage: str, ticks: int = 6) -> list[tuple[str, int, object]]:
    """Write a small mixer-like bag; return what was written as (topic, stamp, message)."""
    written = []
    with BagWriter(path, storage=storage) as bag:
        types = bag.typestore.types
        bag.add_topic("state", "sensor_msgs/msg/JointState", RELIABLE_QOS)
        bag.add_topic("reward", "std_msgs/msg/Float64")
        bag.add_topic("mixer/probabilities", "std_msgs/msg/Float64MultiArray")
        bag.add_topic("mixer/selected", "std_msgs/msg/Int32")
        for tick in range(ticks):
            stamp = 1_000_000_000 + tick * 10_000_000
            header = types["std_msgs/msg/Header"](
                stamp=types["builtin_interfaces/msg/Time"](sec=1, nanosec=tick * 10_000_000),
                frame_id="",
            )
            state = types["sensor_msgs/msg/JointState"](
                header=header,
                name=["q0", "q1"],
                position=np.array([tick, 2.0 * tick]),
                velocity=np.array([], dtype=np.float64),
                effort=np.array([], dtype=np.float64),
            )
            label = types["std_msgs/msg/MultiArrayDimension"](
                label="serve0,serve1", size=2, stride=2
            )
            layout = types["std_msgs/msg/MultiArrayLayout"](dim=[label], data_offset=0)
            probabilities = types["std_msgs/msg/Float64MultiArray"](
                layout=layout, data=np.array([0.5 + tick / 100, 0.5 - tick / 100])
            )
            for topic, message in [
                ("state", state),
                ("reward", types["std_msgs/msg/Float64"](data=-3.0 * tick)),
                ("mixer/probabilities", probabilities),
                ("mixer/selected", types["std_msgs/msg/Int32"](data=tick % 2)),
            ]:
                bag.write_message(topic, stamp, message)
                written.append(("/" + topic, stamp, message))
    return written


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_written_messages_read_back_identical(tmp_path: Path, storage: str) -> None:
    written = _write_mixer_bag(tmp_path / "bag", storage)

    read = list(read_messages(tmp_path / "bag"))

    assert [(m.topic, m.timestamp_ns) for m in read] == [(t, s) for t, s, _ in written]
    for message, (_, _, original) in zip(read, written, strict=True):
        assert repr(message.message) == repr(original)
    probabilities = next(m.message for m in read if m.topic == "/mixer/probabilities")
    assert probabilities.layout.dim[0].label == "serve0,serve1"
    state = next(m.message for m in read if m.topic == "/state")
    assert list(state.name) == ["q0", "q1"]


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_raw_bytes_written_are_the_bytes_stored(tmp_path: Path, storage: str) -> None:
    cdr = bytes([0, 1, 0, 0, 7, 0, 0, 0])  # std_msgs/Int32 data=7, little-endian CDR
    with BagWriter(tmp_path / "bag", storage=storage) as bag:
        bag.add_topic("/command", "std_msgs/msg/Int32")
        bag.write("command", 42, cdr)

    (raw,) = list(read_raw(tmp_path / "bag"))
    (message,) = list(read_messages(tmp_path / "bag"))

    assert (raw.topic, raw.timestamp_ns, raw.data) == ("/command", 42, cdr)
    assert message.message.data == 7


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_metadata_yaml_holds_counts_qos_and_types(tmp_path: Path, storage: str) -> None:
    _write_mixer_bag(tmp_path / "bag", storage, ticks=6)

    info = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"
    ]

    assert info["storage_identifier"] == storage
    assert info["message_count"] == 24
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert {name: t["message_count"] for name, t in topics.items()} == {
        "/state": 6,
        "/reward": 6,
        "/mixer/probabilities": 6,
        "/mixer/selected": 6,
    }
    (state_qos,) = topics["/state"]["topic_metadata"]["offered_qos_profiles"]
    assert state_qos["depth"] == 10
    assert state_qos["reliability"] == "reliable"
    assert state_qos["durability"] == "volatile"
    assert topics["/state"]["topic_metadata"]["type_description_hash"].startswith("RIHS01_")
    assert bag_info(tmp_path / "bag")["duration_s"] == pytest.approx(0.05)


def test_mcap_ros2_library_reads_our_mcap(tmp_path: Path) -> None:
    written = _write_mixer_bag(tmp_path / "bag", "mcap")
    (mcap_file,) = (tmp_path / "bag").glob("*.mcap")

    with mcap_file.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        decoded = [(c.topic, m.log_time, ros) for _, c, m, ros in reader.iter_decoded_messages()]

    assert [(topic, stamp) for topic, stamp, _ in decoded] == [(t, s) for t, s, _ in written]
    rewards = [ros.data for topic, _, ros in decoded if topic == "/reward"]
    assert rewards == [-3.0 * tick for tick in range(6)]
    labels = {
        ros.layout.dim[0].label for topic, _, ros in decoded if topic == "/mixer/probabilities"
    }
    assert labels == {"serve0,serve1"}


def test_split_bag_reads_every_file_in_order(tmp_path: Path) -> None:
    """A rosbag2 split bag: one folder, several storage files, one metadata.yaml."""
    parts = []
    for index in range(2):
        part = tmp_path / f"part{index}"
        with BagWriter(part, storage="mcap") as bag:
            bag.add_topic("/reward", "std_msgs/msg/Float64")
            for step in range(3):
                value = bag.typestore.types["std_msgs/msg/Float64"](data=float(index * 3 + step))
                bag.write_message("/reward", index * 100 + step, value)
        parts.append(part)
    split = tmp_path / "split"
    split.mkdir()
    metadata = yaml.safe_load((parts[0] / "metadata.yaml").read_text())
    names = []
    for index, part in enumerate(parts):
        names.append(f"split_{index}.mcap")
        shutil.copy(next(part.glob("*.mcap")), split / names[-1])
    info = metadata["rosbag2_bagfile_information"]
    info["relative_file_paths"] = names
    info["files"] = [{"path": name} for name in names]
    (split / "metadata.yaml").write_text(yaml.safe_dump(metadata))

    values = [m.message.data for m in read_messages(split)]

    assert values == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    assert bag_info(split)["message_count"] == 6
