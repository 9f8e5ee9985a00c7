"""Truncated or corrupt bags raise BagError naming the file and what was salvaged."""

from __future__ import annotations

from pathlib import Path

import pytest

from improper_ros.bag.errors import BagError
from improper_ros.bag.reader import bag_info, read_messages
from improper_ros.bag.writer import BagWriter


def _write_rewards(
    path: Path, storage: str, count: int, flush_every: int | None = None
) -> BagWriter:
    bag = BagWriter(path, storage=storage).open()
    bag.add_topic("/reward", "std_msgs/msg/Float64")
    for step in range(count):
        bag.write_message("/reward", step, bag.typestore.types["std_msgs/msg/Float64"](data=step))
        if flush_every and (step + 1) % flush_every == 0:
            bag.flush()
    return bag


def _salvage(path: Path) -> tuple[list[float], BagError]:
    values = []
    with pytest.raises(BagError) as caught:
        for message in read_messages(path):
            values.append(message.message.data)
    return values, caught.value


def test_truncated_mcap_salvages_complete_chunks(tmp_path: Path) -> None:
    _write_rewards(tmp_path / "bag", "mcap", 100, flush_every=10).close()
    (file,) = (tmp_path / "bag").glob("*.mcap")
    data = file.read_bytes()
    file.write_bytes(data[: len(data) * 2 // 3])

    values, error = _salvage(tmp_path / "bag")

    assert 0 < len(values) < 100
    assert values == [float(v) for v in range(len(values))]
    assert error.salvaged == len(values)
    assert error.path == file
    assert file.name in str(error) and f"salvaged {len(values)} messages" in str(error)


def test_unclosed_mcap_without_metadata_or_footer_keeps_flushed_messages(tmp_path: Path) -> None:
    bag = _write_rewards(tmp_path / "bag", "mcap", 25, flush_every=10)  # never closed: as if killed
    bag._writer.storage.bio.flush()  # what the OS holds after a SIGKILL: only flushed bytes count
    assert not (tmp_path / "bag" / "metadata.yaml").exists()

    values, error = _salvage(tmp_path / "bag")

    assert values == [float(v) for v in range(20)]
    assert "footer" in error.problem


def test_unclosed_sqlite3_keeps_committed_messages(tmp_path: Path) -> None:
    _write_rewards(tmp_path / "bag", "sqlite3", 25, flush_every=10)  # never closed

    values = [m.message.data for m in read_messages(tmp_path / "bag")]

    assert values == [float(v) for v in range(20)]


def test_garbage_file_is_a_bag_error_not_a_traceback(tmp_path: Path) -> None:
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file at all")
    (tmp_path / "junk.db3").write_bytes(b"not a database either" * 100)

    for name in ("junk.mcap", "junk.db3"):
        with pytest.raises(BagError) as caught:
            bag_info(tmp_path / name)
        assert name in str(caught.value)
        assert caught.value.salvaged == 0


def test_missing_path_is_a_bag_error(tmp_path: Path) -> None:
    with pytest.raises(BagError, match="no such bag"):
        list(read_messages(tmp_path / "absent"))


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_any_cut_or_flipped_byte_gives_only_bag_error(tmp_path: Path, storage: str) -> None:
    _write_rewards(tmp_path / "bag", storage, 40, flush_every=10).close()
    (file,) = (tmp_path / "bag").glob("*.mcap" if storage == "mcap" else "*.db3")
    original = file.read_bytes()
    damaged = tmp_path / f"damaged{file.suffix}"
    variants = [original[:cut] for cut in range(0, len(original), max(1, len(original) // 25))]
    for position in range(0, len(original), max(1, len(original) // 25)):
        flipped = bytearray(original)
        flipped[position] ^= 0xFF
        variants.append(bytes(flipped))

    for variant in variants:
        damaged.write_bytes(variant)
        try:
            values = [m.message.data for m in read_messages(damaged)]
        except BagError as error:
            assert error.salvaged <= 40
            continue
        assert len(values) <= 40
