"""One serialised message as stored in a bag, before deserialisation.

Both storage plugins produce these, so the replay node (which republishes the
CDR bytes untouched) and the deserialising reader share one code path.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class RawMessage:
    """A stored message: ``data`` is the CDR exactly as rosbag2 wrote it.

    ``definition`` is the stored ``(encoding, text)`` message definition of
    ``msgtype`` (``encoding`` is ``ros2msg`` or ``ros2idl``), or ``None`` when
    the bag holds none.
    """

    topic: str
    msgtype: str
    timestamp_ns: int
    data: bytes
    definition: tuple[str, str] | None = None
