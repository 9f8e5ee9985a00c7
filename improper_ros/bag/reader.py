"""The one bag reader used everywhere: any rosbag2 bag in, messages out.

``read_messages`` opens both storage plugins (MCAP, sqlite3), split bags,
metadata versions 4..9, bags with or without stored message definitions, and
bare ``.mcap``/``.db3`` files or folders without ``metadata.yaml``. Damage
never surfaces as a storage library's traceback: the reader yields everything
it can salvage, then raises one :class:`BagError` naming the damaged file and
the number of messages salvaged.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from improper_ros.bag.decode import DecodeError, MessageDecoder
from improper_ros.bag.errors import BagError
from improper_ros.bag.layout import BagLayout, TopicInfo, resolve_bag
from improper_ros.bag.raw import RawMessage
from improper_ros.bag.storage_mcap import McapFile
from improper_ros.bag.storage_sqlite3 import Sqlite3File

__all__ = ["BagError", "BagMessage", "RawMessage", "bag_info", "read_messages", "read_raw"]


@dataclass(frozen=True, slots=True)
class BagMessage:
    """A deserialised message; ``message`` has attribute access (``msg.data``)."""

    topic: str
    msgtype: str
    timestamp_ns: int
    message: Any


def _normalise(topic: str) -> str:
    return topic.lstrip("/")


def _open_storage(layout: BagLayout, file: Path) -> McapFile | Sqlite3File:
    return McapFile(file) if layout.storage == "mcap" else Sqlite3File(file)


class _Scan:
    """Reads every storage file of a bag in order, remembering damage and topics."""

    def __init__(self, path: Path | str, topics: Iterable[str] | None) -> None:
        self.layout = resolve_bag(path)
        self.wanted = None if topics is None else {_normalise(t) for t in topics}
        self.topics: dict[str, TopicInfo] = {t.name: t for t in self.layout.topics}
        self.damage: list[BagError] = []
        self.yielded = 0

    def raw(self) -> Iterator[RawMessage]:
        for file in self.layout.files:
            storage = _open_storage(self.layout, file)
            try:
                for raw in storage.messages():
                    if self.wanted is None or _normalise(raw.topic) in self.wanted:
                        self.yielded += 1
                        yield raw
            except BagError as error:
                self.damage.append(error)  # later split files may still be intact
            finally:
                for name, info in storage.topics.items():
                    if name not in self.topics or not self.topics[name].msgtype:
                        self.topics[name] = info

    def raise_damage(self, undecodable: dict[str, tuple[int, str]] | None = None) -> None:
        at_fault = self.damage[0].path if self.damage else self.layout.path
        # the error starts with at_fault's path: its own problem need not name it again
        problems = [e.problem if e.path == at_fault else f"{e.path}: {e.problem}" for e in self.damage]
        for topic, (count, reason) in (undecodable or {}).items():
            problems.append(f"{count} messages on {topic} not deserialised: {reason}")
        if problems:
            raise BagError(at_fault, "; ".join(problems), self.yielded)


def read_raw(path: Path | str, topics: Iterable[str] | None = None) -> Iterator[RawMessage]:
    """Yield the stored CDR of every message (optionally only ``topics``), in bag order.

    Topic names match with or without the leading '/'. Raises :class:`BagError`
    after the last salvageable message if any file is damaged.
    """
    scan = _Scan(path, topics)
    yield from scan.raw()
    scan.raise_damage()


def read_messages(path: Path | str, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """Yield every message deserialised (optionally only ``topics``), in bag order.

    Messages that no definition fits are skipped and reported, together with
    any storage damage, in one :class:`BagError` raised after the last message.
    """
    scan = _Scan(path, topics)
    decoder = MessageDecoder()
    undecodable: dict[str, tuple[int, str]] = {}
    for raw in scan.raw():
        try:
            message = decoder.decode(raw)
        except DecodeError as error:
            count, _ = undecodable.get(raw.topic, (0, ""))
            undecodable[raw.topic] = (count + 1, str(error))
            scan.yielded -= 1
            continue
        yield BagMessage(raw.topic, raw.msgtype, raw.timestamp_ns, message)
    scan.raise_damage(undecodable)


def bag_info(path: Path | str) -> dict[str, Any]:
    """Summarise a bag from its actual content (not from metadata.yaml's claims).

    Returns ``{"message_count", "duration_s", "topics": {name: {"type", "count"}}}``
    plus ``storage``, ``files``, ``start_ns`` and ``end_ns``. Raises
    :class:`BagError` for a damaged bag; its ``salvaged`` says how much is readable.
    """
    scan = _Scan(path, None)
    counts: dict[str, int] = {}
    start, end = None, None
    for raw in scan.raw():
        counts[raw.topic] = counts.get(raw.topic, 0) + 1
        start = raw.timestamp_ns if start is None else min(start, raw.timestamp_ns)
        end = raw.timestamp_ns if end is None else max(end, raw.timestamp_ns)
    scan.raise_damage()
    return {
        "path": str(scan.layout.path),
        "storage": scan.layout.storage,
        "files": [str(f) for f in scan.layout.files],
        "message_count": sum(counts.values()),
        "duration_s": (end - start) / 1e9 if start is not None else 0.0,
        "start_ns": start,
        "end_ns": end,
        "topics": {
            name: {"type": info.msgtype, "count": counts.get(name, 0)}
            for name, info in sorted(scan.topics.items())
        },
    }
