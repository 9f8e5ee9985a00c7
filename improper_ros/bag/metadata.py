"""Read and check a bag's metadata.yaml before any of it is used, and keep storage files inside the bag.

metadata.yaml is a user's file: it may be a list, name an integer as a path, lack a key, hold
the wrong type anywhere, or list `relative_file_paths` that are absolute, climb out with `..`, or
are symlinks leading out of the bag's folder. Each of these is one BagError naming the field;
a storage file outside the folder is never opened (`inside`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

import yaml

from improper_ros.bag.errors import BagError

# rosbag2's metadata is a few kB; the cap bounds what a hostile file makes the YAML parser read
MAX_METADATA_BYTES = 4 * 2**20
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@dataclass(frozen=True)
class TopicEntry:
    name: str
    msgtype: str
    qos: object  # a YAML string (v4..8) or a list (v9)


@dataclass(frozen=True)
class Metadata:
    """What the bag layer uses of metadata.yaml, every field checked."""

    files: tuple[Path, ...]
    storage: str | None
    topics: tuple[TopicEntry, ...]
    version: int | None
    message_count: int | None
    compression_mode: str
    compression_format: str
    custom_data: dict[str, str]


def inside(folder: Path, name: object, where: Path) -> Path:
    """folder / name, or BagError when name is not a relative path that stays inside folder."""
    if not isinstance(name, str) or not name or "\0" in name:
        raise BagError(where, f"storage file name {_shown(name)} is not a file name")
    if PurePosixPath(name).is_absolute() or ".." in PurePosixPath(name).parts:
        raise BagError(where, f"storage file {name!r} is not a path inside the bag's folder")
    file = folder / name
    try:
        target, root = file.resolve(), folder.resolve()
    except (OSError, RuntimeError) as error:  # RuntimeError: a symlink loop
        raise BagError(where, f"storage file {name!r} cannot be resolved ({error})") from None
    if not target.is_relative_to(root):
        raise BagError(where, f"storage file {name!r} leads out of the bag's folder (to {target})")
    return file


_KIND_WORDS = {int: "an integer", str: "a string", list: "a list"}


def _shown(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:37]}..."


def _field(info: dict, key: str, kind: type, where: Path, default: Any = None) -> Any:
    """info[key] if it is of `kind` (true/false is no integer), default if absent or null."""
    value = info.get(key)
    if value is None:
        return default
    if not isinstance(value, kind) or isinstance(value, bool):
        raise BagError(where, f"metadata.yaml: {key} is {_shown(value)}, not {_KIND_WORDS[kind]}")
    return value


def _topic(entry: object, index: int, where: Path) -> TopicEntry:
    at = f"topics_with_message_count[{index}]"
    metadata = entry.get("topic_metadata") if isinstance(entry, dict) else None
    if not isinstance(metadata, dict):
        raise BagError(where, f"metadata.yaml: {at} is not a mapping with topic_metadata")
    name, msgtype = metadata.get("name"), metadata.get("type")
    if not isinstance(name, str) or not isinstance(msgtype, str):
        raise BagError(where, f"metadata.yaml: {at}.topic_metadata needs string name and type, got "
                              f"{_shown(name)} and {_shown(msgtype)}")
    qos = metadata.get("offered_qos_profiles")
    if qos is not None and not isinstance(qos, str | list):
        raise BagError(where, f"metadata.yaml: {at} offered_qos_profiles is {_shown(qos)}, not a string or list")
    return TopicEntry(name, msgtype, qos)


def _file_names(info: dict, where: Path) -> list[object]:
    names = _field(info, "relative_file_paths", list, where, [])
    if names:
        return names
    entries = _field(info, "files", list, where, [])
    if not all(isinstance(entry, dict) and "path" in entry for entry in entries):
        raise BagError(where, "metadata.yaml: every entry of files needs a path")
    return [entry["path"] for entry in entries]


def _custom_data(info: dict, where: Path) -> dict[str, str]:
    """custom_data (rosbag2 version 6 on): a mapping of strings to strings, or absent/null."""
    value = info.get("custom_data")
    if value is None:
        return {}
    if not isinstance(value, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in value.items()):
        raise BagError(where, f"metadata.yaml: custom_data is {_shown(value)}, not a mapping of strings to strings")
    return dict(value)


def read_metadata(folder: Path) -> Metadata:
    """metadata.yaml of the bag folder, checked whole; BagError naming what is wrong."""
    where = folder / "metadata.yaml"
    try:
        with open(where, "rb") as f:
            text = f.read(MAX_METADATA_BYTES + 1)
    except OSError as error:
        raise BagError(where, f"unreadable metadata.yaml ({error.strerror})") from None
    if len(text) > MAX_METADATA_BYTES:
        raise BagError(where, f"metadata.yaml is larger than {MAX_METADATA_BYTES} bytes")
    try:
        document = yaml.load(text.decode("utf-8"), Loader=_LOADER)  # noqa: S506 - a safe loader
    except (UnicodeDecodeError, yaml.YAMLError, RecursionError, ValueError) as error:
        reason = " ".join(str(error).split())[:200]
        raise BagError(where, f"unreadable metadata.yaml ({type(error).__name__}: {reason})") from None
    info = document.get("rosbag2_bagfile_information") if isinstance(document, dict) else None
    if not isinstance(info, dict):
        raise BagError(where, "metadata.yaml holds no rosbag2_bagfile_information mapping")
    files = tuple(inside(folder, name, where) for name in _file_names(info, where))
    topics = tuple(_topic(entry, i, where) for i, entry in enumerate(_field(info, "topics_with_message_count",
                                                                            list, where, [])))
    return Metadata(
        files=files,
        storage=_field(info, "storage_identifier", str, where),
        topics=topics,
        version=_field(info, "version", int, where),
        message_count=_field(info, "message_count", int, where),
        compression_mode=_field(info, "compression_mode", str, where, ""),
        compression_format=_field(info, "compression_format", str, where, ""),
        custom_data=_custom_data(info, where),
    )
