"""Read rosbag2 sqlite3 (``.db3``) files with the standard library's sqlite3.

rosbags 0.11.9 matches the ``topics`` table against metadata.yaml and yields
nothing for rosbag2's own v4 talker bag, whose topic ids differ from the
metadata order. Reading the tables directly needs no such matching.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from pathlib import Path

from improper_ros.bag.errors import BagError
from improper_ros.bag.layout import TopicInfo
from improper_ros.bag.metadata import inside
from improper_ros.bag.raw import RawMessage

SIDECARS = ("-wal", "-shm", "-journal")


def _connect(file: Path) -> sqlite3.Connection:
    """Open read-only; ``immutable`` as a fallback for read-only folders."""
    if not file.exists():
        raise BagError(file, "storage file is missing")
    for suffix in SIDECARS:
        # sqlite opens these beside the database by name: a symlink among them must not lead out
        if file.with_name(file.name + suffix).is_symlink():
            inside(file.parent, file.name + suffix, file)
    uri = file.resolve().as_uri()
    try:
        connection = sqlite3.connect(f"{uri}?mode=ro", uri=True)
        connection.execute("SELECT count(*) FROM sqlite_master").fetchone()
        return connection
    except sqlite3.OperationalError:
        return sqlite3.connect(f"{uri}?immutable=1", uri=True)


class Sqlite3File:
    """One sqlite3 storage file; ``topics`` is filled when :meth:`messages` starts."""

    def __init__(self, file: Path) -> None:
        self.file = file
        self.topics: dict[str, TopicInfo] = {}

    def messages(self) -> Iterator[RawMessage]:
        """Yield every message ordered by timestamp, as rosbag2 plays them."""
        count = 0
        connection = None
        try:
            connection = _connect(self.file)
            topic_by_id = self._read_topics(connection)
            definitions = self._read_definitions(connection)
            rows = connection.execute(
                "SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id"
            )
            for topic_id, timestamp, data in rows:
                topic = topic_by_id.get(topic_id)
                if topic is None:
                    raise BagError(self.file, f"corrupt: message on unknown topic id {topic_id!r}")
                # sqlite keeps any type in any column: bytes(10**12) of an integer `data` would be a terabyte
                if type(timestamp) is not int or not isinstance(data, bytes):
                    raise BagError(self.file, f"corrupt: message {count} has timestamp {type(timestamp).__name__} "
                                              f"and data {type(data).__name__}, not integer and blob")
                count += 1
                definition = definitions.get(topic.msgtype)
                yield RawMessage(topic.name, topic.msgtype, timestamp, data, definition)
        except BagError as error:
            raise BagError(error.path, error.problem, count) from None
        except Exception as error:  # sqlite3 raises database and decoding errors on damage
            raise BagError(
                self.file, f"corrupt sqlite3 bag ({type(error).__name__}: {error})", count
            ) from None
        finally:
            if connection is not None:
                connection.close()

    def _read_topics(self, connection: sqlite3.Connection) -> dict[int, TopicInfo]:
        # tables, not views: a view of a hostile file can be a query that never ends
        tables = {name for (name,) in connection.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if not {"topics", "messages"} <= tables:
            raise BagError(self.file, "not a rosbag2 sqlite3 file (no topics and messages tables)")
        columns = {row[1] for row in connection.execute("PRAGMA table_info(topics)")}
        qos = "offered_qos_profiles" if "offered_qos_profiles" in columns else "''"
        topic_by_id = {}
        for topic_id, name, msgtype, qos_text in connection.execute(
            f"SELECT id, name, type, {qos} FROM topics ORDER BY id"
        ):
            if not (isinstance(name, str) and isinstance(msgtype, str) and isinstance(qos_text, str | None)):
                raise BagError(self.file, f"corrupt: topic {topic_id!r} has a name, type or QoS that is not text")
            topic_by_id[topic_id] = TopicInfo(name, msgtype, qos_text or "")
        for topic in topic_by_id.values():
            self.topics.setdefault(topic.name, topic)
        return topic_by_id

    @staticmethod
    def _read_definitions(connection: sqlite3.Connection) -> dict[str, tuple[str, str]]:
        has_table = connection.execute(
            "SELECT count(*) FROM sqlite_master WHERE type='table' AND name='message_definitions'"
        ).fetchone()[0]
        if not has_table:
            return {}
        return {
            msgtype: (encoding, text)
            for msgtype, encoding, text in connection.execute(
                "SELECT topic_type, encoding, encoded_message_definition FROM message_definitions"
            )
            if text and all(isinstance(value, str) for value in (msgtype, encoding, text))
        }
