"""Deserialise CDR bytes into messages with rosbags' typestore.

A bag's own stored definitions go first: they describe the bytes as recorded,
and they cover types Jazzy does not know (``test_msgs``, a user's packages).
The ROS 2 Jazzy typestore is the fallback, because some real bags store stub
definitions (rosbag2's v4 talker ``.db3`` stores ``uint8 level`` as the whole
of ``rcl_interfaces/msg/Log``). rosbags rejects a definition whose size does
not match the CDR, which is what makes trying them in turn safe.
"""

from __future__ import annotations

from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from improper_ros.bag.raw import RawMessage

IDL_SEPARATOR = "=" * 80 + "\n"


class DecodeError(Exception):
    """No known or stored definition of a type can deserialise a message."""


def _types_from_definition(msgtype: str, encoding: str, text: str) -> dict:
    if encoding == "ros2idl":
        types: dict = {}
        sections = text.split(IDL_SEPARATOR)[1:] if text.startswith(IDL_SEPARATOR) else [text]
        for section in sections:
            body = section.split("\n", 1)[1] if section.startswith("IDL: ") else section
            types.update(get_types_from_idl(body))
        return types
    return get_types_from_msg(text, msgtype)


class MessageDecoder:
    """Turns :class:`RawMessage` CDR into rosbags message objects (attribute access)."""

    def __init__(self) -> None:
        self._builtin = get_typestore(Stores.ROS2_JAZZY)
        self._candidates: dict[tuple[str, tuple[str, str] | None], list[Typestore]] = {}

    def decode(self, raw: RawMessage) -> object:
        """Deserialise ``raw.data``; raises :class:`DecodeError` if no definition fits."""
        candidates = self._candidates_for(raw.msgtype, raw.definition)
        failure: Exception | None = None
        for index, store in enumerate(candidates):
            try:
                message = store.deserialize_cdr(raw.data, raw.msgtype)
            except Exception as error:  # rosbags raises assorted errors on a wrong layout
                failure = error
                continue
            if index:  # the working definition goes first for the next message
                candidates.insert(0, candidates.pop(index))
            return message
        if not candidates:
            raise DecodeError(f"type {raw.msgtype!r} is unknown and the bag stores no definition")
        raise DecodeError(f"cannot deserialise {raw.msgtype!r} ({failure})")

    def _candidates_for(self, msgtype: str, definition: tuple[str, str] | None) -> list[Typestore]:
        key = (msgtype, definition)
        if key not in self._candidates:
            stored = self._stored_store(msgtype, definition)
            stores = [stored] if stored is not None else []
            if msgtype in self._builtin.fielddefs:
                stores.append(self._builtin)
            self._candidates[key] = stores
        return self._candidates[key]

    def _missing_dependencies(self, parsed: dict) -> dict:
        """Built-in types that ``parsed`` refers to but does not define itself."""
        known = self._builtin.fielddefs
        found: dict = {}
        pending = [parsed[name] for name in parsed]
        while pending:
            item = pending.pop()
            if isinstance(item, str):
                if item in known and item not in parsed and item not in found:
                    found[item] = known[item]
                    pending.append(known[item])
            elif isinstance(item, tuple | list):
                pending.extend(item)
        return found

    def _stored_store(self, msgtype: str, definition: tuple[str, str] | None) -> Typestore | None:
        if definition is None or not definition[1].strip():
            return None
        try:
            parsed = _types_from_definition(msgtype, *definition)
        except Exception:  # an unparsable stored definition just is not a candidate
            return None
        types = {**self._missing_dependencies(parsed), **parsed}
        store = get_typestore(Stores.EMPTY)
        try:
            store.register(types)
        except Exception:
            return None
        return store if msgtype in store.fielddefs else None
