"""Work out what a bag path points at: storage plugin, storage files, topics.

rosbag2 bags come in several shapes: a folder with ``metadata.yaml``
(versions 4..9, one or more split files), a folder whose recorder died before
writing ``metadata.yaml``, or a bare ``.mcap`` / ``.db3`` file. Everything
after this module only sees a :class:`BagLayout`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import yaml

from improper_ros.bag.errors import BagError
from improper_ros.bag.metadata import inside, read_metadata

STORAGE_BY_SUFFIX = {".mcap": "mcap", ".db3": "sqlite3"}


@dataclass(frozen=True)
class TopicInfo:
    """A topic as declared by the bag (metadata.yaml or the storage file)."""

    name: str
    msgtype: str
    offered_qos_profiles: str = ""


@dataclass(frozen=True)
class BagLayout:
    """Where a bag's data lives and what metadata.yaml says about it, if present."""

    path: Path
    storage: str
    files: tuple[Path, ...]
    topics: tuple[TopicInfo, ...] = field(default_factory=tuple)
    metadata_version: int | None = None
    declared_message_count: int | None = None
    custom_data: dict[str, str] = field(default_factory=dict)  # metadata.yaml's, checked


def _split_order(file: Path) -> tuple[str, int]:
    """rosbag2 splits as ``name_0``, ``name_1``, ... ``name_10``: sort by number, not text."""
    stem, _, number = file.stem.rpartition("_")
    return (stem, int(number)) if number.isdigit() else (file.stem, -1)


def _storage_of(files: list[Path], declared: str | None, path: Path) -> str:
    if declared in ("mcap", "sqlite3"):
        return declared
    kinds = {STORAGE_BY_SUFFIX.get(f.suffix) for f in files}
    if len(kinds) == 1 and None not in kinds:
        return kinds.pop()
    raise BagError(path, f"unknown storage plugin {declared!r}")


def _qos_text(value: object) -> str:
    """v4..8 store QoS as a YAML string, v9 as a list; keep the string form."""
    if isinstance(value, str):
        return value
    if not value:
        return ""
    return yaml.safe_dump(value, default_flow_style=False).strip()


def _from_metadata(folder: Path) -> BagLayout:
    metadata = read_metadata(folder)
    missing = [f for f in metadata.files if not f.exists()]
    if missing:
        raise BagError(missing[0], "storage file listed in metadata.yaml is missing")
    if metadata.compression_mode:
        raise BagError(folder, f"compressed bags ({metadata.compression_format}) are not supported")
    topics = tuple(TopicInfo(t.name, t.msgtype, _qos_text(t.qos)) for t in metadata.topics)
    return BagLayout(
        path=folder,
        storage=_storage_of(list(metadata.files), metadata.storage, folder),
        files=metadata.files,
        topics=topics,
        metadata_version=metadata.version,
        declared_message_count=metadata.message_count,
        custom_data=metadata.custom_data,
    )


def resolve_bag(path: Path | str) -> BagLayout:
    """Describe the bag at ``path`` (a bag folder, or a single .mcap/.db3 file)."""
    path = Path(path)
    if path.is_file():
        if path.name == "metadata.yaml":
            return _from_metadata(path.parent)
        return BagLayout(path, _storage_of([path], None, path), (path,))
    if not path.is_dir():
        raise BagError(path, "no such bag file or folder")
    if (path / "metadata.yaml").exists():
        return _from_metadata(path)
    # A recorder killed before closing leaves its storage files but no metadata.yaml.
    # a symlink among them may lead out of the folder: inside() refuses it
    files = sorted((inside(path, f.name, path) for f in path.iterdir() if f.suffix in STORAGE_BY_SUFFIX),
                   key=_split_order)
    if not files:
        raise BagError(path, "folder holds neither metadata.yaml nor .mcap/.db3 files")
    return BagLayout(path, _storage_of(files, None, path), tuple(files))
