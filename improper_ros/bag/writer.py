"""Write rosbag2 bags (MCAP or sqlite3) through the rosbags Writer.

The recorder hands over CDR exactly as an rclpy ``raw=True`` subscription
gives it, which is also exactly what rosbag2 stores, so recording never
deserialises. ``flush`` exists because the rosbags writer otherwise keeps up
to 1 MiB of MCAP chunk (and, for sqlite3, the whole open transaction) in
memory until ``close``: a recorder that calls it every second loses at most
about a second when it is killed.
"""

from __future__ import annotations

from pathlib import Path
from types import TracebackType
from typing import Any, Literal

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.errors import WriterError
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import Stores, get_typestore

from improper_ros.bag.errors import BagError

Storage = Literal["mcap", "sqlite3"]
STORAGE_PLUGINS = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
# rosbag2 needs a type hash; types unknown to the typestore get this all-zero one.
UNKNOWN_TYPE_HASH = "RIHS01_" + "0" * 64


def absolute_topic(name: str) -> str:
    """rosbag2 stores fully qualified names: 'state' is recorded as '/state'."""
    return "/" + name.lstrip("/")


class BagWriter:
    """A rosbag2 bag being written; use as a context manager.

    >>> with BagWriter(path, storage="mcap") as bag:
    ...     bag.add_topic("reward", "std_msgs/msg/Float64")
    ...     bag.write("reward", stamp_ns, cdr_bytes)

    ``typestore`` (ROS 2 Jazzy) builds messages for :meth:`write_message`:
    ``bag.typestore.types["std_msgs/msg/Int32"](data=1)``.
    """

    def __init__(self, path: Path | str, storage: Storage = "mcap") -> None:
        if storage not in STORAGE_PLUGINS:
            raise ValueError(f"storage must be 'mcap' or 'sqlite3', not {storage!r}")
        self.path = Path(path)
        self.storage: Storage = storage
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self._writer: Writer | None = None
        self._connections: dict[str, Any] = {}
        self.counts: dict[str, int] = {}

    def open(self) -> BagWriter:
        """Create the bag folder; fails if ``path`` already exists (bags are never overwritten)."""
        writer = Writer(
            self.path, version=Writer.VERSION_LATEST, storage_plugin=STORAGE_PLUGINS[self.storage]
        )
        try:
            writer.open()
        except WriterError as error:
            raise BagError(self.path, f"cannot create bag ({error})") from None
        self._writer = writer
        return self

    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def topics(self) -> dict[str, str]:
        """Topic name -> message type of every topic added so far."""
        return {name: connection.msgtype for name, connection in self._connections.items()}

    def add_topic(
        self,
        name: str,
        msgtype: str,
        qos_profiles: str = "",
        *,
        msgdef: str | None = None,
        type_hash: str | None = None,
    ) -> None:
        """Declare a topic before writing to it (stored as '/name' like rosbag2 does).

        ``qos_profiles`` is the offered QoS as rosbag2 stores it (a YAML list of
        profiles; "" when unknown). The message definition comes from the
        Jazzy typestore; for other types pass ``msgdef`` (ros2msg text) and
        ``type_hash``, or the bag stores an empty definition.
        """
        writer = self._require_open()
        name = absolute_topic(name)
        if name in self._connections:
            raise BagError(self.path, f"topic {name!r} added twice")
        qos = parse_qos(qos_profiles) if qos_profiles else []
        if msgdef is None and msgtype in self.typestore.fielddefs:
            connection = writer.add_connection(
                name, msgtype, typestore=self.typestore, offered_qos_profiles=qos
            )
        else:
            connection = writer.add_connection(
                name,
                msgtype,
                msgdef=msgdef or "",
                rihs01=type_hash or UNKNOWN_TYPE_HASH,
                offered_qos_profiles=qos,
            )
        self._connections[name] = connection
        self.counts[name] = 0

    def write(self, topic: str, timestamp_ns: int, cdr_bytes: bytes | memoryview) -> None:
        """Store one serialised (CDR) message received at ``timestamp_ns``."""
        writer = self._require_open()
        try:
            connection = self._connections[absolute_topic(topic)]
        except KeyError:
            raise BagError(self.path, f"write to topic {topic!r} before add_topic") from None
        writer.write(connection, int(timestamp_ns), bytes(cdr_bytes))
        self.counts[connection.topic] += 1

    def write_message(self, topic: str, timestamp_ns: int, message: Any) -> None:
        """Serialise a rosbags-typestore message with the topic's type and store it."""
        msgtype = self.topics.get(absolute_topic(topic))
        if msgtype is None:
            raise BagError(self.path, f"write to topic {topic!r} before add_topic")
        self.write(topic, timestamp_ns, self.typestore.serialize_cdr(message, msgtype))

    def set_custom_data(self, key: str, value: str) -> None:
        """A key of metadata.yaml's custom_data (rosbag2 version 6 on), written at close."""
        try:
            self._require_open().set_custom_data(key, value)
        except WriterError as error:
            raise BagError(self.path, f"custom_data {key!r}: {error}") from None

    def flush(self) -> None:
        """Make everything written so far survive a crash (closes the pending MCAP chunk)."""
        writer = self._require_open()
        storage: Any = writer.storage
        if self.storage == "mcap":
            if storage.chunk.bio.tell():
                storage.close_chunk()
            storage.bio.flush()
        else:
            storage.conn.commit()

    def close(self) -> None:
        """Write the index, footer and metadata.yaml; safe to call twice."""
        writer, self._writer = self._writer, None
        if writer is not None:
            writer.close()

    def _require_open(self) -> Writer:
        if self._writer is None:
            raise BagError(self.path, "bag is not open for writing")
        return self._writer
