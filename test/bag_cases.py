"""Malformed and hostile bags for the bag tests (imported by test_bag_malformed_*.py).

Every case writes a bag under `root / "bag"` (a folder, or a single storage file in it) and may
put a valid bag outside it, at `root / "outside"`, that a path escaping the bag would reach.
`CASES` maps a name to (writer, what the BagError must say).
"""

from __future__ import annotations

import os
import sqlite3
from collections.abc import Callable
from pathlib import Path

import zstandard
from mcap.data_stream import RecordBuilder
from mcap.records import Chunk, Header

from improper_ros.bag.writer import BagWriter

MCAP_MAGIC = bytes([137, 77, 67, 65, 80, 48, 13, 10])
GOOD_METADATA = """rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  relative_file_paths: [bag_0.mcap]
  topics_with_message_count: [{topic_metadata: {name: /reward, type: std_msgs/msg/Float64}, message_count: 5}]
  message_count: 5
  compression_format: ""
  compression_mode: ""
"""


def write_bag(folder: Path, storage: str = "mcap", count: int = 5) -> Path:
    """A valid bag (metadata.yaml and one storage file) of `count` rewards."""
    bag = BagWriter(folder, storage=storage).open()
    bag.add_topic("/reward", "std_msgs/msg/Float64")
    for step in range(count):
        bag.write_message("/reward", step, bag.typestore.types["std_msgs/msg/Float64"](data=float(step)))
    bag.close()
    return folder


def _storage_file(folder: Path) -> Path:
    return next(f for f in folder.iterdir() if f.suffix in (".mcap", ".db3"))


def _metadata(text: str | bytes, outside: bool = False) -> Callable[[Path], Path]:
    """A valid mcap bag whose metadata.yaml is replaced by `text` ({file}: its storage file's name)."""
    def write(root: Path) -> Path:
        if outside:
            write_bag(root / "outside")
        bag = write_bag(root / "bag")
        content = text if isinstance(text, bytes) else text.replace("{file}", _storage_file(bag).name).encode()
        (bag / "metadata.yaml").write_bytes(content)
        return bag

    return write


def _field(line: str, outside: bool = False) -> Callable[[Path], Path]:
    """GOOD_METADATA with one line replaced (by key)."""
    key = line.split(":", 1)[0].strip()
    lines = [line if entry.strip().startswith(key + ":") else entry for entry in GOOD_METADATA.splitlines()]
    assert lines != GOOD_METADATA.splitlines(), key
    return _metadata("\n".join(lines).replace("bag_0.mcap", "{file}") + "\n", outside)


def _symlink_out(with_metadata: bool) -> Callable[[Path], Path]:
    def write(root: Path) -> Path:
        outside = write_bag(root / "outside")
        bag = root / "bag"
        bag.mkdir()
        (bag / "link.mcap").symlink_to(_storage_file(outside))
        if with_metadata:
            (bag / "metadata.yaml").write_text(GOOD_METADATA.replace("bag_0.mcap", "link.mcap"))
        return bag

    return write


def _single_file(write_bytes: Callable[[Path], None], suffix: str = ".mcap") -> Callable[[Path], Path]:
    def write(root: Path) -> Path:
        (root / "bag").mkdir()
        path = root / "bag" / f"hostile{suffix}"
        write_bytes(path)
        return path

    return write


def zero_chunk_mcap(path: Path, zeros: int, declared: int | None = None) -> None:
    """An MCAP whose one chunk is `zeros` zero bytes, zstd-compressed; `declared` its stated size."""
    builder = RecordBuilder()
    Header(profile="ros2", library="hostile").write(builder)
    data = zstandard.ZstdCompressor(level=19).compress(bytes(zeros))
    Chunk(compression="zstd", data=data, message_start_time=0, message_end_time=0, uncompressed_crc=0,
          uncompressed_size=zeros if declared is None else declared).write(builder)
    path.write_bytes(MCAP_MAGIC + builder.end())


def _truncated_mcap(root: Path) -> Path:
    bag = write_bag(root / "bag", count=200)
    file = _storage_file(bag)
    os.truncate(file, file.stat().st_size // 2)
    return bag


def _sqlite(statements: str) -> Callable[[Path], None]:
    def write(path: Path) -> None:
        connection = sqlite3.connect(path)
        connection.executescript(statements)
        connection.commit()
        connection.close()

    return write


TABLES = ("CREATE TABLE topics (id INTEGER PRIMARY KEY, name TEXT, type TEXT, serialization_format TEXT, "
          "offered_qos_profiles TEXT);")
ENDLESS_VIEW = ("CREATE VIEW messages AS WITH RECURSIVE n(id, topic_id, timestamp, data) AS "
                "(SELECT 1, 1, 1, x'00' UNION ALL SELECT id + 1, 1, id + 1, x'00' FROM n) SELECT * FROM n;")


def _truncated_db3(root: Path) -> Path:
    bag = write_bag(root / "bag", storage="sqlite3", count=200)
    file = _storage_file(bag)
    os.truncate(file, file.stat().st_size // 3)
    return file


def _wal_symlinked_out(root: Path) -> Path:
    bag = write_bag(root / "bag", storage="sqlite3")
    (root / "elsewhere").write_bytes(b"")
    (bag / f"{_storage_file(bag).name}-wal").symlink_to(root / "elsewhere")
    return bag


# name -> (writer returning the path given to the reader, a phrase the BagError must hold)
CASES: dict[str, tuple[Callable[[Path], Path], str]] = {
    "metadata a list": (_metadata("- a\n- b\n"), "no rosbag2_bagfile_information"),
    "metadata an integer": (_metadata("42\n"), "no rosbag2_bagfile_information"),
    "bagfile information a string": (_metadata("rosbag2_bagfile_information: hello\n"),
                                     "no rosbag2_bagfile_information"),
    "relative_file_paths an integer": (_field("  relative_file_paths: 5"), "relative_file_paths is 5"),
    "an integer path": (_field("  relative_file_paths: [5]"), "storage file name 5"),
    "a null path": (_field("  relative_file_paths: [null]"), "storage file name None"),
    "an absolute path": (_field("  relative_file_paths: [/etc/hostname]"), "not a path inside"),
    "a path climbing out": (_field("  relative_file_paths: [../outside/bag_0.mcap]", outside=True),
                            "not a path inside"),
    "a symlink leading out": (_symlink_out(with_metadata=True), "leads out of the bag's folder"),
    "a symlink leading out, no metadata": (_symlink_out(with_metadata=False), "leads out of the bag's folder"),
    "files with an integer path": (_metadata(
        "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  files: [{path: 3}]\n"), "storage file name 3"),
    "files a string": (_metadata("rosbag2_bagfile_information:\n  files: x\n"), "files is 'x'"),
    "topics an integer": (_field("  topics_with_message_count: 5"), "topics_with_message_count is 5"),
    "a topic without topic_metadata": (_field("  topics_with_message_count: [{message_count: 1}]"),
                                       "topics_with_message_count[0]"),
    "a topic name an integer": (_field("  topics_with_message_count: [{topic_metadata: {name: 3, type: x}}]"),
                                "string name and type"),
    "version a string": (_field("  version: seven"), "version is 'seven'"),
    "message_count a list": (_field("  message_count: [1]"), "message_count is [1]"),
    "storage_identifier an integer": (_field("  storage_identifier: 7"), "storage_identifier is 7"),
    "compression_mode an integer": (_field("  compression_mode: 5"), "compression_mode is 5"),
    "metadata not UTF-8": (_metadata(b"rosbag2_bagfile_information:\n  version: \xff\xfe\n"), "UnicodeDecodeError"),
    "metadata not YAML": (_metadata("rosbag2_bagfile_information: [unclosed\n"), "unreadable metadata.yaml"),
    "metadata nested 100000 deep": (_metadata("[" * 100_000 + "]" * 100_000 + "\n"), "unreadable metadata.yaml"),
    "metadata an alias bomb": (_metadata(
        "a: &a [x, x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
        "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c, *c]\n"
        "rosbag2_bagfile_information: {relative_file_paths: [*d, *d, *d, *d, *d, *d, *d, *d]}\n"),
        "storage file name"),
    "metadata larger than 4 MiB": (_metadata(b"#" * (4 * 2**20 + 1)), "larger than"),
    "an MCAP chunk of 1 MB of zeros": (_single_file(lambda p: zero_chunk_mcap(p, 10**6)), "no valid record at byte 0"),
    "an MCAP chunk declaring 1 GB": (_single_file(lambda p: zero_chunk_mcap(p, 1000, declared=10**9)),
                                     "more than the cap"),
    "an MCAP chunk larger than declared": (_single_file(lambda p: zero_chunk_mcap(p, 10**6, declared=1000)),
                                           "decompresses to more than 1000 bytes"),
    "a truncated MCAP": (_truncated_mcap, "file ends before the MCAP footer"),
    "MCAP garbage": (_single_file(lambda p: p.write_bytes(MCAP_MAGIC + bytes(range(256)) * 8)), "corrupt MCAP"),
    "a truncated sqlite3 file": (_truncated_db3, "sqlite3"),
    "sqlite3 messages an endless view": (_single_file(_sqlite(TABLES + ENDLESS_VIEW), ".db3"),
                                         "no topics and messages tables"),
    "sqlite3 data an integer of a terabyte": (_single_file(_sqlite(
        TABLES + "CREATE TABLE messages (id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);"
        "INSERT INTO topics VALUES (1, '/r', 'std_msgs/msg/Float64', 'cdr', '');"
        "INSERT INTO messages VALUES (1, 1, 5, 1000000000000);"), ".db3"), "not integer and blob"),
    "sqlite3 a topic name a blob": (_single_file(_sqlite(
        TABLES + "CREATE TABLE messages (id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);"
        "INSERT INTO topics VALUES (1, x'07', 'std_msgs/msg/Float64', 'cdr', '');"), ".db3"), "not text"),
    "a sqlite3 WAL symlinked out": (_wal_symlinked_out, "leads out of the bag's folder"),
    "sqlite3 garbage": (_single_file(lambda p: p.write_bytes(b"SQLite format 3\0" + bytes(range(256)) * 16), ".db3"),
                        "sqlite3"),
}
